"""MuJoCo against the reference with the pump supply on (MODEL.md §8, issue 13):
both circuits, both motors, ram and cycle, within the existing accuracy bounds."""

import functools

import pytest

from rammer_mj import load_config, run_trial
from rammer_mj.validation import (
    BOUNDS,
    CYCLE_BOUNDS,
    SUPPLY_CASES,
    SUPPLY_CYCLE_CASES,
    cycle_errors,
    engine_errors,
    supply_error,
)


@functools.cache
def _pair(name):
    over = {**SUPPLY_CASES, **SUPPLY_CYCLE_CASES}[name]
    cfg = load_config(overrides=over)
    return run_trial(cfg), run_trial(cfg, engine="reference")


@pytest.mark.parametrize("name", list(SUPPLY_CASES))
def test_mujoco_matches_the_reference_with_the_supply(name):
    a, b = _pair(name)
    errors = engine_errors(a, b)
    assert a.rammed and b.rammed
    bad = {k: v for k, v in errors.items() if v > BOUNDS[k]}
    assert not bad, f"{name}: {bad}"
    if "p_s" in b.series:
        assert "p_s" in a.series and "q_pump" in a.series and "q_pump" in b.series
        assert supply_error(a, b) <= BOUNDS["p"]
        assert a.summary["p_s_mean_steady"] == pytest.approx(b.summary["p_s_mean_steady"],
                                                              rel=BOUNDS["p"])
    else:   # eq. 15's source: no supply columns
        assert "p_s" not in a.series


@pytest.mark.parametrize("name", list(SUPPLY_CYCLE_CASES))
def test_mujoco_cycle_matches_the_reference_with_the_supply(name):
    a, b = _pair(name)
    errors = cycle_errors(a, b)
    bad = {k: v for k, v in errors.items() if v > CYCLE_BOUNDS[k]}
    assert not bad, f"{name}: {bad}"
    assert b.summary["outcome"] == "seated"
    assert supply_error(a, b) <= CYCLE_BOUNDS["p"]
    # the return stroke is fed by the node too (§7c Q_2in): the oil drawn agrees
    assert a.summary["oil_cycle"] == pytest.approx(b.summary["oil_cycle"], rel=0.01)


def test_the_flow_limited_case_drives_the_node_through_its_modes():
    """The case that empties the accumulator: the reference logs the node's kinks as events."""
    _, b = _pair("pump-linear-flow-limited")
    words = " ".join(text for _, text in b.extra["events"])
    assert "supply: pump band → full" in words and "supply: acc gas → empty" in words
