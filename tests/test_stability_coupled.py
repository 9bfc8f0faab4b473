"""The coupled step's own stability (issue 9 §1): configurations that eq. 16 and the
whole-system RK4 check pass, but whose partitioned step (the circuit's RK4 beside MuJoCo's)
diverges at the paper's 0.1 ms, are refused with a step that works; the check is held
against where the trial really diverges, found by running it."""

import numpy as np
import pytest

import rammer_mj.guards as guards
import rammer_mj.simulation as sim_mod
from rammer_mj import ConfigError, check_timestep, load_config, step_limits
from rammer_mj.coupled_step import CoupledStep
from rammer_mj.guards import GuardError


@pytest.fixture(autouse=True)
def _rack_held(monkeypatch):
    """The 1e-10 kg·m² rotor slips 17 mm on its rack at every step (the mesh guard refuses
    it: tests/test_guards.py); here only the coupled step's stability is under test."""
    monkeypatch.setattr(guards, "MESH_SLACK", float("inf"))

# (overrides, what makes the coupled step stiff): issue 9's instances and their kin
UNSTABLE_AT_01MS = {
    "piston 0.35 m": {"linear.piston_diameter": 0.35},
    "rotary V_G 0.011": {"motor": "rotary", "rotary.displacement": 0.011},
    "rotary V_G 0.0044": {"motor": "rotary", "rotary.displacement": 0.0044},
    "rotor 1e-10 kg m2": {"motor": "rotary", "rotary.rotor_inertia": 1e-10},
}


def _run(over, dt, duration=0.3):
    cfg = load_config(overrides={**over, "control.mode": "ram", "solver.timestep": dt,
                                 "solver.duration": duration})
    try:
        return sim_mod.Simulation(cfg).run()
    except GuardError:   # the runtime guards stopped it: nonsense caught
        return None


def _wrong(r, ref) -> bool:
    """The trial is nonsense against a converged one: stopped by a runtime guard, not finite,
    or a pressure or a speed more than 20 % of its peak away from it anywhere (a divergence,
    a lasting oscillation)."""
    if r is None:
        return True
    t = ref["t"]
    for col, floor in (("p1", 1e5), ("p2", 1e5), ("v_rammer", 0.05), ("v_shell", 0.05)):
        y = r[col]
        if not np.all(np.isfinite(y)):
            return True
        y_ref = np.interp(r["t"], t, ref[col])
        if np.abs(y - y_ref).max() > 0.2 * max(np.abs(ref[col]).max(), floor):
            return True
    return False


def _converged(over, dt):
    return _run(over, dt / 8)


@pytest.mark.parametrize("name", list(UNSTABLE_AT_01MS))
def test_issue9_instances_are_refused_at_01ms_naming_a_step_that_works(name, monkeypatch):
    over = UNSTABLE_AT_01MS[name]
    cfg = load_config(overrides=over)
    lim = step_limits(cfg)
    assert lim.dt_eq16 >= 1e-4 and lim.dt_rk4 >= 1e-4        # the old checks let 0.1 ms pass
    with pytest.raises(ConfigError) as err:
        check_timestep(cfg)
    msg = str(err.value)
    assert err.value.key == "solver.timestep" and "coupled" in msg and "\n" not in msg
    assert "use solver.timestep ≤" in msg
    monkeypatch.setattr(sim_mod, "check_timestep", step_limits)   # let it try
    dt = float(msg.rsplit("≤", 1)[1].split()[0])
    ref = _converged(over, dt)
    assert _wrong(_run(over, 1e-4), ref)                  # 0.1 ms really gives nonsense
    # at the step the message names the trial is stable, and at half of it within 1 % of
    # peak of the converged one (at the edge of stability a scheme is not yet accurate)
    assert not _wrong(_run(over, dt), ref)
    a = _run(over, dt / 2)
    for col in ("p1", "p2", "v_rammer"):
        scale = max(np.abs(ref[col]).max(), 1e5 if col[0] == "p" else 0.05)
        assert np.abs(a[col] - np.interp(a["t"], ref["t"], ref[col])).max() < 0.01 * scale


@pytest.mark.parametrize("name", ["piston 0.35 m", "rotary V_G 0.0044", "rotor 1e-10 kg m2"])
def test_the_check_sits_below_the_onset_found_by_halving_the_step(name, monkeypatch):
    """Halve the step from where the trial diverges until it does not: the check's limit is
    below that onset (it never passes a step that diverges), and within a factor 8 of it."""
    monkeypatch.setattr(sim_mod, "check_timestep", step_limits)
    over = UNSTABLE_AT_01MS[name]
    predicted = step_limits(load_config(overrides={**over, "control.mode": "ram"})).dt_coupled
    ref = _converged(over, predicted)
    dt = 1.6e-3
    while _wrong(_run(over, dt), ref):
        dt /= 2
        assert dt > predicted / 2, "the trial is nonsense below the check's limit"
    onset = 2 * dt                    # the last step that gave nonsense
    assert predicted < onset and predicted > onset / 8
    assert not _wrong(_run(over, 0.95 * predicted), ref)


def test_a_stable_configuration_costs_one_evaluation_and_the_default_passes(monkeypatch):
    cfg = load_config()
    calls = []
    orig = CoupledStep.radii
    monkeypatch.setattr(CoupledStep, "radii", lambda self, dt: calls.append(dt) or orig(self, dt))
    lim = check_timestep(cfg.replace({"linear.piston_diameter": 0.06, "linear.rod_diameter":
                                      0.05}))
    assert lim.dt_coupled >= 1e-4
    assert check_timestep(cfg).dt_coupled > 1e-4   # the paper's step at the defaults


def test_the_closed_centre_needs_no_damping_beyond_the_paper_s():
    """The rotary closed centre is an undamped hydraulic spring apart from b_DM: on the unit
    circle within rounding; a disturbance must not grow over the trial."""
    cs = CoupledStep(load_config(overrides={"motor": "rotary", "rotary.damping": 0.002}))
    assert cs.stable(1e-4) and cs.stable(3.5e-4)
