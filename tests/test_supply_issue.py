"""Issue 13's physics tests of the pump supply in the whole ram (MODEL.md §8)."""

import math

import numpy as np
import pytest

from rammer_mj import load_config, run_trial

STIFF_BIG = {"source.kind": "pump", "supply.pump_flow": 1.0, "supply.pump_ripple": 0.0,
             "supply.accumulator_volume": 5.0, "supply.compensator_pressure": 3.8e6,
             "supply.compensator_band": 1e5, "supply.relief_pressure": 4.5e6}


def _areas(cfg):
    D, d = cfg["linear.piston_diameter"], cfg["linear.rod_diameter"]
    return math.pi * D * D / 4, math.pi * (D * D - d * d) / 4


@pytest.mark.parametrize("motor, circuit", [("linear", "regenerative"),
                                            ("linear", "differential"),
                                            ("rotary", "regenerative")])
def test_a_huge_accumulator_and_unlimited_pump_is_the_pressure_source(motor, circuit):
    """5 m³ of gas and 1 m³/s at a 3.9 MPa cut-off hold p_s at eq. 15's mean; the ram is
    the pressure source's (ripple off on both sides: an accumulator that large has none)."""
    base = {"control.mode": "ram", "motor": motor, "linear.circuit": circuit,
            "source.pressure_amplitude": 0.0}
    a = run_trial(load_config(overrides=base)).summary
    b = run_trial(load_config(overrides={**base, **STIFF_BIG})).summary
    assert a["rammed"] and b["rammed"]
    for key in ("v_shell_end", "v_rammer_end", "p1_mean_steady", "p2_mean_steady",
                "q_supply_mean"):
        assert b[key] == pytest.approx(a[key], rel=5e-3), key
    assert b["p_s_min"] == pytest.approx(3.9e6, rel=5e-3)


@pytest.mark.parametrize("circuit", ["regenerative", "differential"])
def test_a_pump_below_the_demand_sets_the_steady_speed(circuit):
    """Q_max = 1.5 L/s, below both circuits' demand: once the accumulator has emptied the
    steady rammer speed is Q_max/(S1 − S2) (regenerative) or Q_max/S1 (differential)."""
    q_max = 1.5e-3
    cfg = load_config(overrides={"control.mode": "ram", "source.kind": "pump",
                                 "supply.pump_flow": q_max, "linear.circuit": circuit})
    r = run_trial(cfg)
    S1, S2 = _areas(cfg)
    v_limit = q_max / (S1 - S2 if circuit == "regenerative" else S1)
    t, ps = r["t"], r["p_s"]
    t0 = t[np.argmax(ps < cfg["supply.accumulator_precharge"])] + 0.1   # accumulator empty
    periods = math.floor((r.summary["t_ram"] - t0) * 15.0)              # whole ripple periods
    assert periods >= 5
    w = (t >= t0) & (t < t0 + periods / 15.0)
    assert r["v_rammer"][w].mean() == pytest.approx(v_limit, rel=0.01)
    assert r["q_pump"][w].mean() == pytest.approx(q_max, rel=0.01)
    # the same cylinder on eq. 15's unlimited source is faster
    free = run_trial(cfg.replace({"source.kind": "pressure"}))
    assert free.summary["v_rammer_end"] > 1.2 * v_limit


def test_the_default_pump_gives_eq15s_mean_and_ripple_in_the_coupled_ram():
    """MODEL.md §8: the default linear ram's p_s within 5 % of eq. 15's mean and ±0.2 MPa."""
    cfg = load_config(overrides={"control.mode": "ram", "source.kind": "pump"})
    r = run_trial(cfg)
    t, ps = r["t"], r["p_s"]
    w = t >= 0.3 * r.summary["t_ram"]
    tw = t[w]
    X = np.column_stack([np.ones(tw.size), tw, np.sin(2 * np.pi * 15 * tw),
                         np.cos(2 * np.pi * 15 * tw)])
    c = np.linalg.lstsq(X, ps[w], rcond=None)[0]
    mean, amp = ps[w].mean(), math.hypot(c[2], c[3])
    assert mean == pytest.approx(3.9e6, rel=0.05)
    assert amp == pytest.approx(0.2e6, rel=0.05)
    assert r.summary["p_s_mean_steady"] == pytest.approx(mean, rel=1e-3)
    # the relief never opens and the pump stays above the ram's demand
    assert ps.max() < cfg["supply.relief_pressure"]
