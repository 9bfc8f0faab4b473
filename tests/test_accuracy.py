"""The MuJoCo trial against the independent reference (Radau with exact mode switches).

Bounds (issue 14 §2): each case at about twice the figures the README publishes for it
(``rammer_mj.validation.case_bounds``: max |Δv_shell|, |Δv_rammer| as a share of the peak
shell velocity, max |Δp| of the peak pressure, |Δt_ram| (at most 10 µs), |Δv_shell_end|),
so a regression of a few times fails here; the README table and ``PUBLISHED`` are one
set of figures (checked below).

These compare the paper's ram (``control.mode = "ram"``, MODEL.md §1), which
the accuracy tables of issues 2 and 3 are about.
"""

from pathlib import Path

import numpy as np
import pytest

from rammer_mj import load_config, run_trial
from rammer_mj.validation import (
    ACCURACY_MARGIN,
    BOUNDS,
    CASES,
    CYCLE_CASES,
    PUBLISHED,
    PUBLISHED_CYCLE,
    T_RAM_MAX,
    case_bounds,
    cycle_case_bounds,
    engine_errors,
)

RAM = {"control.mode": "ram"}
ROOT = Path(__file__).resolve().parent.parent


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
    for key, bound in case_bounds(name).items():
        assert e[key] <= bound, (key, e[key], bound)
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


def _readme_rows(header: str) -> dict[str, list[str]]:
    """The README table whose header starts with ``header``: case → its cells."""
    lines = (ROOT / "README.md").read_text(encoding="utf-8").splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith(header))
    rows = {}
    for line in lines[start + 2:]:
        if not line.startswith("|"):
            break
        cells = [c.strip() for c in line.strip("|").split("|")]
        rows[cells[0]] = cells[1:]
    return rows


def _number(cell: str) -> float:
    return float(cell.replace("%", "").replace("ms", "").strip())


def test_the_bounds_are_the_readme_figures_with_the_stated_margin():
    """The README's accuracy tables and validation.PUBLISHED(_CYCLE) are the same figures,
    and each bound is ACCURACY_MARGIN × its figure (or the floor)."""
    ram = _readme_rows("| case | Δv_shell | Δv_rammer | Δp | Δt_ram | Δv_end |")
    # a case added without its row is held to the general bounds until the row is added
    # to both (the README table and PUBLISHED); a row without its case is a stale one
    assert set(ram) == set(PUBLISHED) and set(PUBLISHED) <= set(CASES)
    for name, row in PUBLISHED.items():
        assert [_number(c) for c in ram[name][:5]] == list(row), name
        b = case_bounds(name)
        assert b["v_shell"] == pytest.approx(ACCURACY_MARGIN * max(row[0], 0.001) / 100)
        assert b["t_ram"] <= T_RAM_MAX
    cyc = _readme_rows("| case | Δv_shell | Δv_rammer | Δp | Δs_max | Δcycle |")
    assert set(cyc) == set(PUBLISHED_CYCLE) and set(PUBLISHED_CYCLE) <= set(CYCLE_CASES)
    for name, row in PUBLISHED_CYCLE.items():
        assert [_number(c) for c in cyc[name][:5]] == list(row), name
        assert cycle_case_bounds(name)["outcome"] == 0.0
    # a case without published figures (being added) is held to the general bounds
    assert case_bounds("a-new-case") == BOUNDS


@pytest.mark.parametrize("name", list(CASES))
def test_time_to_ram_is_interpolated_inside_the_step(pairs, name):
    """t_ram within 10 µs of the reference's exact event, a tenth of the 0.1 ms step: the
    step's end (n·Δt) would be off by up to a whole step, half of one on average."""
    a, b = pairs[name]
    assert abs(a.summary["t_ram"] - b.summary["t_ram"]) <= T_RAM_MAX
