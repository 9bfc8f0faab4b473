"""The time-step checks: eq. 16, RK4 stability of the linearised system, resolution."""

import math

import numpy as np
import pytest

import rammer_mj.simulation as sim_mod
from rammer_mj import ConfigError, check_timestep, load_config, run_trial, step_limits
from rammer_mj.stability import linearised_system


def test_eq16_f_max_is_the_two_mass_system_with_hydraulic_springs():
    cfg = load_config()
    D, d = cfg["linear.piston_diameter"], cfg["linear.rod_diameter"]
    S1, S2 = math.pi * D * D / 4, math.pi * (D * D - d * d) / 4
    k_h = S1**2 / cfg["linear.C01"] + S2**2 / cfg["linear.C02"]
    k, m1, m2 = cfg["mechanics.linkage_stiffness"], 15.0, 43.5
    # det(K − ω² M) = 0 for K = [[k_h + k, −k], [−k, k]], M = diag(m1, m2)
    a, b, c = m1 * m2, -((k_h + k) * m2 + k * m1), k_h * k
    w2 = (-b + math.sqrt(b * b - 4 * a * c)) / (2 * a)
    lim = step_limits(cfg)
    assert lim.f_max == pytest.approx(math.sqrt(w2) / (2 * math.pi), rel=1e-9)
    assert lim.dt_eq16 == pytest.approx(1 / (math.pi * lim.f_max))
    assert lim.warnings == ()


def test_the_linearised_system_is_the_rhs_jacobian_at_the_laminar_core():
    """A's pressure rows are the circuit equations' derivatives at Δp = 0 (stiffest)."""
    from hydraulics import LinearCircuit

    cfg = load_config(overrides={"source.pressure_amplitude": 0.0,
                                 "hydraulics.loss_Z1": 1e-11, "hydraulics.loss_Z2": 2e-11})
    A = linearised_system(cfg)
    c = LinearCircuit.from_config(cfg)
    p0 = cfg["source.pressure_mean"]     # p1 = p2 = p_G: every orifice at Δp = 0
    # each chamber at its smallest capacity: the cap side at x = 0, the rod side at x = h
    for row, x in ((0, 0.0), (1, cfg["linear.stroke"])):
        base = c.rates(0.0, x, 0.0, p0, p0)[row]
        for col, (dp1, dp2) in enumerate(((1.0, 0.0), (0.0, 1.0))):
            fd = c.rates(0.0, x, 0.0, p0 + dp1, p0 + dp2)[row] - base
            assert fd == pytest.approx(A[4 + row, 4 + col], rel=1e-4)
        fd_v = (c.rates(0.0, x, 1e-6, p0, p0)[row] - base) / 1e-6
        assert fd_v == pytest.approx(A[4 + row, 1], rel=1e-6)


@pytest.mark.parametrize("over", [
    {"linear.damping": 5e5},
    {"mechanics.linkage_damping": 4e5},
    {"motor": "rotary", "rotary.damping": 300.0},
    {"hydraulics.loss_Z2": 1e-7},
    {"motor": "rotary", "hydraulics.loss_Z1": 1e-6},
    {"source.pulsation_frequency": 2000.0},
    {"mechanics.linkage_stiffness": 1e9},
    {"solver.timestep": 5e-4},
])
def test_steps_that_cannot_work_are_refused_naming_the_key(over):
    with pytest.raises(ConfigError) as err:
        check_timestep(load_config(overrides=over))
    assert err.value.key == "solver.timestep"
    assert "use solver.timestep ≤" in str(err.value)
    assert "\n" not in str(err.value)


def test_a_barely_resolved_linkage_runs_with_a_warning():
    r = run_trial(load_config(overrides={"mechanics.linkage_stiffness": 1e8}))
    assert r.rammed
    assert len(r.summary["warnings"]) == 1 and "linkage" in r.summary["warnings"][0]


@pytest.mark.parametrize("factor,stable", [(0.9, True), (1.6, False)])
def test_the_rk4_limit_is_where_the_simulation_really_blows_up(monkeypatch, tmp_path, factor,
                                                              stable):
    """Stiff motor damping b_D: below the computed limit the ram is right, above it diverges."""
    cfg = load_config(overrides={"linear.damping": 3e5})
    dt = factor * step_limits(cfg).dt_rk4
    cfg = cfg.replace({"solver.timestep": dt, "solver.duration": 0.3})
    monkeypatch.setattr(sim_mod, "check_timestep", step_limits)  # let it try
    monkeypatch.chdir(tmp_path)  # MuJoCo logs its instability warning to MUJOCO_LOG.TXT
    r = sim_mod.Simulation(cfg).run()
    finite = np.all(np.isfinite(r["v_rammer"]))
    tame = finite and np.abs(r["v_rammer"]).max() < 10.0
    if stable:
        ref = run_trial(cfg, engine="reference")
        n = min(len(r["t"]), len(ref["t"]))
        assert tame
        assert np.abs(r["v_rammer"][:n] - ref["v_rammer"][:n]).max() < 1e-3
    else:
        assert not tame
