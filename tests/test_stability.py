"""The time-step checks: eq. 16, RK4 stability of the linearised system, resolution."""

import math

import numpy as np
import pytest

import rammer_mj.simulation as sim_mod
from rammer_mj import ConfigError, GuardError, check_timestep, load_config, run_trial, step_limits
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
    """Stiff motor damping b_D: below the computed limit the ram is right, above it diverges
    (and the runtime guards, issue 9 §1b, stop it rather than report it)."""
    cfg = load_config(overrides={"linear.damping": 3e5})
    dt = factor * step_limits(cfg).dt_rk4
    cfg = cfg.replace({"solver.timestep": dt, "solver.duration": 0.3})
    monkeypatch.setattr(sim_mod, "check_timestep", step_limits)  # let it try
    monkeypatch.chdir(tmp_path)  # MuJoCo logs its instability warning to MUJOCO_LOG.TXT
    if not stable:
        with pytest.raises(GuardError) as err:
            sim_mod.Simulation(cfg).run()
        assert err.value.retry and err.value.t < 0.3
        assert not list(tmp_path.iterdir())   # and MuJoCo's warning leaves no MUJOCO_LOG.TXT
        return
    r = sim_mod.Simulation(cfg).run()
    finite = np.all(np.isfinite(r["v_rammer"]))
    tame = finite and np.abs(r["v_rammer"]).max() < 10.0
    ref = run_trial(cfg, engine="reference")
    n = min(len(r["t"]), len(ref["t"]))
    assert tame
    assert np.abs(r["v_rammer"][:n] - ref["v_rammer"][:n]).max() < 1e-3


# ---------------------------------------------------------------------------------------------
# solver.timestep = "auto" (issue 10 §3)

from rammer_mj.stability import (  # noqa: E402
    AUTO_MARGIN,
    AUTO_STEP_MAX,
    AUTO_STEPS_PER_CONTACT,
    AUTO_STEPS_PER_DAMPING,
    auto_timestep,
    resolve_timestep,
)
from rammer_mj.validation import BOUNDS, engine_errors  # noqa: E402

AUTO_CASES = [{}, {"motor": "rotary"}, {"mechanics.linkage_stiffness": 1e7},
              {"linear.damping": 3e5}, {"source.pulsation_frequency": 400.0},
              {"motor": "rotary", "rotary.rotor_inertia": 1e-5},
              {"mechanics.linkage_damping": 2000.0}]


@pytest.mark.parametrize("over", AUTO_CASES)
def test_auto_is_the_largest_step_the_checks_allow_with_a_margin(over):
    cfg = load_config(overrides={**over, "solver.timestep": "auto"})
    lim = step_limits(cfg)
    dt = auto_timestep(cfg)
    m_r, m_s = cfg["mechanics.rammer_mass"], cfg["ammunition.projectile_mass"]
    if cfg["motor"] == "rotary":
        i = cfg["rotary.pinion_radius"]
        m_r = cfg["rotary.rotor_inertia"] / i**2 + m_r
    inv_m = 1 / m_r + 1 / m_s
    half = math.pi / math.sqrt(cfg["mechanics.linkage_stiffness"] * inv_m)
    c = cfg["mechanics.linkage_damping"]
    bound = min(AUTO_STEP_MAX, AUTO_MARGIN * lim.dt_eq16_s, AUTO_MARGIN * lim.dt_rk4_s,
                half / AUTO_STEPS_PER_CONTACT, 1 / (100 * cfg["source.pulsation_frequency"]),
                1 / (c * inv_m) / AUTO_STEPS_PER_DAMPING if c else math.inf)
    assert 0.9 * bound <= dt <= bound            # two significant digits, rounded down
    assert float(f"{dt:.2g}") == dt
    check_timestep(cfg.replace({"solver.timestep": dt}))   # refused by nothing
    assert check_timestep(cfg).warnings == ()              # not even warned about


def test_auto_reaches_the_engines_as_a_number_and_every_output_says_it_was_auto(tmp_path):
    cfg = load_config(overrides={"solver.timestep": "auto", "solver.duration": 0.3})
    assert cfg["solver.timestep"] == "auto" and cfg.timestep_auto
    dt = auto_timestep(cfg)
    assert 3e-4 <= dt <= 3.5e-4          # the default linear ram: about 3.3 times the paper's
    for engine in ("mujoco", "reference"):
        r = run_trial(cfg, engine=engine)
        assert r.config["solver.timestep"] == dt and r.config.timestep_auto
        assert r.summary["config"]["solver"]["timestep"] == dt
        assert r.summary["config"]["solver"]["timestep_auto"] is True
        assert r["t"][1] == pytest.approx(dt)
    # a resolved configuration changed anew resolves anew (the rotary motor takes 3.5e-4)
    resolved = resolve_timestep(cfg)
    assert resolved.replace({"motor": "rotary"})["solver.timestep"] == "auto"
    assert resolve_timestep(resolved.replace({"motor": "rotary"}))["solver.timestep"] == 3.5e-4
    # its TOML says "auto" again, and so does its summary's config read back
    assert load_config_text(resolved.to_toml())["solver.timestep"] == "auto"
    from rammer_mj import Config

    flat = {f"{s}.{k}": v for s, t in resolved.to_dict().items() if isinstance(t, dict)
            for k, v in t.items()}
    assert Config({**flat, "motor": "linear"})["solver.timestep"] == "auto"
    # a number stays a number
    fixed = load_config()
    assert resolve_timestep(fixed) is fixed
    assert not load_config().timestep_auto and load_config().to_dict()["solver"] == {
        "timestep": 1e-4, "duration": 6.0}


def load_config_text(text):
    import tempfile
    from pathlib import Path

    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / "c.toml"
        p.write_text(text)
        return load_config(p)


@pytest.mark.parametrize("motor", ["linear", "rotary"])
def test_the_auto_step_gives_the_paper_step_result_and_the_reference_agrees(motor):
    """The accuracy the auto step is chosen by: negligible against Δt = 1e-4 s."""
    base = load_config(overrides={"motor": motor, "control.mode": "ram"})
    auto = base.replace({"solver.timestep": "auto"})
    a, p = run_trial(auto), run_trial(base)
    assert a.config["solver.timestep"] > 3e-4
    assert abs(a.summary["v_shell_end"] / p.summary["v_shell_end"] - 1) < 1e-4    # 0.01 %
    assert abs(a.summary["t_ram"] - p.summary["t_ram"]) < 1e-4
    for k in ("p1_max", "p2_max", "p1_mean_steady", "q_supply_mean"):
        assert abs(a.summary[k] / p.summary[k] - 1) < 2e-3, k
    ref = run_trial(auto, engine="reference")
    e = engine_errors(a, ref)
    assert all(e[k] <= BOUNDS[k] for k in e), e


def test_auto_with_too_short_a_duration_names_both_keys():
    with pytest.raises(ConfigError) as err:
        resolve_timestep(load_config(overrides={"solver.timestep": "auto",
                                                "solver.duration": 0.002}))
    assert "solver.duration" in str(err.value) and '"auto" resolved to' in str(err.value)


def test_a_word_that_is_not_auto_is_refused():
    with pytest.raises(ConfigError, match='"auto" or a number > 0 and ≤ 0.01 s'):
        load_config(overrides={"solver.timestep": "fast"})


def test_step_limits_is_typed_and_says_its_units():
    lim = step_limits(load_config())
    for name in ("f_max_hz", "dt_eq16_s", "dt_rk4_s", "dt_pulsation_s", "dt_contact_s",
                 "dt_contact_good_s", "dt_auto_s"):
        assert type(getattr(lim, name)) is float, name
    assert lim.dt_rk4 == lim.dt_rk4_s and lim.f_max == lim.f_max_hz      # the old names
    text = repr(lim)
    assert "Hz" in text and "ms (RK4)" in text and "auto 0.33 ms" in text
