"""MuJoCo's whole cycle against the reference (issue 8; rammer_mj.validation.CYCLE_CASES).

Bounds (CYCLE_BOUNDS): shell and rammer velocity within 1 % of their peak
pointwise, pressures within 2 % of the peak pressure, s_max within 2 %, the
same outcome, the cycle time within 5 ms; and the same reason and reverse
cause.  The pointwise measures leave out the reference's inelastic impacts
(one step before to IMPACT_WINDOW after; see rammer_mj.validation).

These tests need the MuJoCo engine's cycle (CYCLE.md).  Where it has none
(a cycle configuration that ends at the end position), every test here fails
with one message saying so: nothing is skipped, so a branch without the cycle
engine cannot pass them.
"""

from __future__ import annotations

import pytest

from rammer_mj import load_config, run_trial
from rammer_mj.validation import CYCLE_BOUNDS, CYCLE_CASES, cycle_case_bounds, cycle_errors

_CHECKED: dict[str, str] = {}
NO_CYCLE = ("the MuJoCo engine has no cycle yet: run_trial of a cycle configuration "
            "(control.mode = \"cycle\") {why}; these tests compare the MuJoCo cycle of CYCLE.md "
            "with the reference and run once the cycle engine is merged")


def require_mujoco_cycle() -> None:
    """Fail (not skip) unless the MuJoCo engine runs past the end position in cycle mode."""
    if "why" not in _CHECKED:
        s = run_trial(load_config(overrides={"solver.duration": 1.3})).summary
        if s["reason"] == "end position reached":
            _CHECKED["why"] = "ended at the end position"
        elif "outcome" not in s:
            _CHECKED["why"] = "gave no outcome"
        else:
            _CHECKED["why"] = ""
    if _CHECKED["why"]:
        pytest.fail(NO_CYCLE.format(why=_CHECKED["why"]), pytrace=False)


@pytest.fixture(scope="module")
def pairs():
    require_mujoco_cycle()
    out = {}
    for name, over in CYCLE_CASES.items():
        cfg = load_config(overrides=over)
        out[name] = (run_trial(cfg), run_trial(cfg, engine="reference"))
    return out


def test_the_mujoco_engine_runs_the_cycle():
    require_mujoco_cycle()


@pytest.mark.parametrize("name", list(CYCLE_CASES))
def test_mujoco_cycle_matches_the_reference(pairs, name):
    a, b = pairs[name]
    sa, sb = a.summary, b.summary
    assert sa["reason"] == sb["reason"]
    assert sa["outcome"] == sb["outcome"]
    assert sa["reverse_cause"] == sb["reverse_cause"]
    e = cycle_errors(a, b)
    assert set(e) == set(CYCLE_BOUNDS)
    bounds = cycle_case_bounds(name)     # about twice the README's figures (issue 14 §2)
    over = {k: v for k, v in e.items() if not v <= bounds[k]}
    assert not over, (over, e)


def test_the_cycle_cases_cover_what_issue_8_asks(pairs):
    """Both motors, 0–75°, flick and pressure switch, one that falls back, one soft
    linkage, one rough tray (and a timeout) — as the reference runs them."""
    refs = {name: b for name, (_, b) in pairs.items()}
    motors = {b.config["motor"] for b in refs.values()}
    elevations = [b.config["mechanics.elevation_deg"] for b in refs.values()]
    causes = {b.summary["reverse_cause"] for b in refs.values()}
    outcomes = {b.summary["outcome"] for b in refs.values()}
    assert motors == {"linear", "rotary"} and min(elevations) == 0.0 and max(elevations) == 75.0
    assert causes == {"pressure switch", "position switch", "timeout"}
    assert {"seated", "fell back"} <= outcomes
    assert any(b.config["mechanics.linkage_stiffness"] < 2e5 for b in refs.values())
    assert any(b.config["mechanics.tray_friction"] > 0.15 for b in refs.values())
    assert len(refs) >= 8
