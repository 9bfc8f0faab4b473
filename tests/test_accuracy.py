"""The MuJoCo trial against the independent reference (Radau with exact mode switches).

Bounds (issues 2 and 3), over the whole ram: max |Δv_shell| ≤ 1 % and max
|Δv_rammer| ≤ 2 % of the peak shell velocity, max |Δp| ≤ 2 % of the peak
pressure, t_ram within 2 ms, v_shell_end within 1 %.

These compare the paper's ram (``control.mode = "ram"``, MODEL.md §1), which
the accuracy tables of issues 2 and 3 are about.
"""

import numpy as np
import pytest

from rammer_mj import load_config, run_trial
from rammer_mj.validation import BOUNDS, CASES, engine_errors

RAM = {"control.mode": "ram"}


class _Pairs(dict):
    """(MuJoCo, reference) per case, run the first time a test asks for it (``-k`` one case
    and only that case runs)."""

    def __missing__(self, name):
        cfg = load_config(overrides={**RAM, **CASES[name]})
        self[name] = pair = (run_trial(cfg), run_trial(cfg, engine="reference"))
        return pair


@pytest.fixture(scope="module")
def pairs():
    return _Pairs()


@pytest.mark.parametrize("name", list(CASES))
def test_mujoco_matches_the_reference(pairs, name):
    a, b = pairs[name]
    assert a.rammed and b.rammed
    assert a.summary["verdict"] == b.summary["verdict"]
    e = engine_errors(a, b)
    assert set(e) == set(BOUNDS)
    for key, bound in BOUNDS.items():
        assert e[key] <= bound, (key, e)
    assert a.summary["t_engage"] == pytest.approx(b.summary["t_engage"], abs=2e-4)


def _openings(r):
    """How often the linkage lets go after pushing: the rammer bouncing off the shell."""
    pushing = r["force_link"] > 0
    return int(np.sum(pushing[:-1] & ~pushing[1:]))


def _events(r):
    return [d for _, d in r.extra["events"]]


def test_the_cases_cover_the_hard_modes(pairs):
    """The comparison is only as good as what the cases exercise."""
    assert _openings(pairs["rotary-soft"][1]) >= 3            # bounces several times
    assert _openings(pairs["linear-default"][1]) >= 1         # the flick
    # the damped linkage lets go while still compressed (F = max(0, k c + c ċ))
    assert "linkage releases (damper would pull)" in _events(pairs["linear-damped-2000"][1])
    # the shell stops, slides back, sticks and slides on again as the source surges
    surge = _events(pairs["linear-surging-source-30deg"][1])
    assert surge.count("shell stops") >= 3 and "shell starts sliding backward" in surge
    assert surge.count("shell starts sliding forward") >= 3
    # the rammer leaves its back stop against its weight
    assert "rammer leaves its back stop" in _events(pairs["rotary-60deg"][1])


@pytest.mark.parametrize("motor", ["linear", "rotary"])
def test_halving_the_step_changes_the_result_less_than_the_error_bound(motor):
    base = load_config(overrides={**RAM, "motor": motor})
    half = base.replace({"solver.timestep": base["solver.timestep"] / 2})
    a, b = run_trial(base), run_trial(half)
    assert abs(a.summary["v_shell_end"] / b.summary["v_shell_end"] - 1) < 0.01
    assert abs(a.summary["t_ram"] - b.summary["t_ram"]) < 2e-3


NOT_RAMMED = {
    "fell-back": ({"motor": "rotary", "mechanics.elevation_deg": 75.0,
                   "source.pressure_mean": 1.5e6, "source.pressure_amplitude": 1.5e6,
                   "source.pulsation_frequency": 1.0}, "fell back"),
    "stroke-stop-75deg": ({"mechanics.linkage_stiffness": 200.0,
                           "mechanics.elevation_deg": 75.0}, "stroke stop"),
    "stroke-stop-rough": ({"mechanics.linkage_stiffness": 300.0, "mechanics.elevation_deg": 60.0,
                           "mechanics.tray_friction": 0.5}, "stroke stop"),
}


@pytest.mark.parametrize("name", list(NOT_RAMMED))
def test_both_engines_agree_why_a_ram_fails(name):
    over, reason = NOT_RAMMED[name]
    cfg = load_config(overrides={**RAM, **over})
    a, b = run_trial(cfg), run_trial(cfg, engine="reference")
    assert not a.rammed and not b.rammed
    assert a.summary["reason"] == b.summary["reason"] == reason
    assert a.summary["verdict"] == "not rammed"
    assert a.summary["t_end"] == pytest.approx(b.summary["t_end"], abs=5e-3)
