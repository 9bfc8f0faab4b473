"""The runtime guards (issue 9 §1b, §1c): a trial whose numbers no device gives stops with
one line, exits 4, and is an error row in a study; the energy balance closes on real rams.

The step check (check 5) refuses issue 9's instances at 0.1 ms before the run; here it is
bypassed (as a linearisation could be wrong) to see that the run itself is caught.
"""

import subprocess
import sys

import numpy as np
import pytest

import rammer_mj.guards as guards
import rammer_mj.simulation as sim_mod
from rammer_mj import load_config, run_trial, step_limits
from rammer_mj.guards import EXIT_GUARD, GuardError
from rammer_mj.studies.trial import run_row
from rammer_mj.validation import CASES, CYCLE_CASES

ISSUE9 = {
    "piston 0.35 m": {"linear.piston_diameter": 0.35},
    "rotary V_G 0.011": {"motor": "rotary", "rotary.displacement": 0.011},
    "rotary V_G 0.0044": {"motor": "rotary", "rotary.displacement": 0.0044},
    "rotor 1e-10 kg m2": {"motor": "rotary", "rotary.rotor_inertia": 1e-10},
}


def _sim(over, **extra):
    cfg = load_config(overrides={"control.mode": "ram", **over, **extra})
    s = sim_mod.Simulation(cfg)
    return s, s.run()


@pytest.mark.parametrize("name", list(ISSUE9))
def test_issue9_instances_at_01ms_are_stopped_by_the_guards(name, monkeypatch):
    monkeypatch.setattr(sim_mod, "check_timestep", step_limits)   # the pre-run check passes
    with pytest.raises(GuardError) as err:
        _sim(ISSUE9[name], **{"solver.timestep": 1e-4, "solver.duration": 0.5})
    msg = str(err.value)
    assert "\n" not in msg and msg.startswith("trial stopped at t = ")
    assert "likely cause:" in msg
    assert "solver.timestep ≤" in msg or "rotary.rotor_inertia ≥" in msg
    assert err.value.t <= 0.45         # caught within the first chunks, not at the end


@pytest.mark.parametrize("name", ["piston 0.35 m", "rotary V_G 0.0044"])
def test_at_the_step_the_check_accepts_the_guards_pass_and_the_numbers_are_sane(name):
    """A fixed step just inside the check's limit runs clean: pressures within the source's
    reach, speeds of a ram, balances closed."""
    over = ISSUE9[name]
    dt = 0.95 * step_limits(load_config(overrides={**over, "control.mode": "ram"})).dt_max
    s, r = _sim(over, **{"solver.timestep": dt, "solver.duration": 0.5})
    assert max(r.summary["p1_max"], r.summary["p2_max"]) < 2 * 4.1e6 * 1.1
    assert np.abs(r["v_rammer"]).max() < 3.0
    r_h, r_m = s.guard.residuals()
    assert abs(r_h) < 1e-3 * s.guard.tot["src"] and r_m > -1e-3 * s.guard.tot["src"]


def test_the_light_rotor_is_refused_at_any_step_naming_the_inertia():
    """1e-10 kg·m²: the soft rack-pinion equality lets the rack slip 17 mm whatever the step
    (2 mm at 1e-8, converged in the step): no step helps, so "auto" does not retry."""
    with pytest.raises(GuardError) as err:
        run_trial(load_config(overrides={**ISSUE9["rotor 1e-10 kg m2"], "control.mode": "ram",
                                         "solver.timestep": "auto"}))
    assert err.value.check == "mesh" and not err.value.retry
    assert "rotary.rotor_inertia ≥" in str(err.value) and "retried" not in str(err.value)


def test_auto_retries_at_a_smaller_step_and_says_so(monkeypatch):
    """An "auto" step that a guard stops (here: the step check made to pass 0.1 ms on the
    0.35 m piston) is halved until the trial passes; the result says so and is suspect."""
    monkeypatch.setattr(sim_mod, "check_timestep", step_limits)
    monkeypatch.setattr(sim_mod, "resolve_timestep",
                        lambda c: c.with_resolved_timestep(1e-4) if c.timestep_auto else c)
    cfg = load_config(overrides={**ISSUE9["piston 0.35 m"], "control.mode": "ram",
                                 "solver.timestep": "auto", "solver.duration": 0.3})
    r = run_trial(cfg)
    assert r.config["solver.timestep"] < 1e-4 and r.summary["suspect"]
    assert any("runtime check stopped" in w for w in r.summary["warnings"])
    assert r.summary["p1_max"] < 5e6


def test_a_fixed_step_is_never_retried(monkeypatch):
    monkeypatch.setattr(sim_mod, "check_timestep", step_limits)
    calls = []
    orig = sim_mod.Simulation.run
    monkeypatch.setattr(sim_mod.Simulation, "run",
                        lambda self, p=None: calls.append(1) or orig(self, p))
    with pytest.raises(GuardError):
        run_trial(load_config(overrides={**ISSUE9["piston 0.35 m"], "control.mode": "ram",
                                         "solver.timestep": 1e-4, "solver.duration": 0.3}))
    assert len(calls) == 1


@pytest.mark.parametrize("cases", [CASES, CYCLE_CASES], ids=["ram", "cycle"])
def test_the_energy_balance_closes_on_the_validation_cases(cases):
    """Every case: the hydraulic residual within 1e-4 of the energy drawn (both ways), the
    mechanical one never negative beyond 1e-4 (the stops only take energy), the terms
    physical (orifices and damping dissipate, the source delivers)."""
    for name, over in list(cases.items())[::3]:     # a third of them: CI's time
        cfg = sim_mod.resolve_timestep(load_config(overrides=over))
        s = sim_mod.Simulation(cfg)
        s.run()
        g = s.guard
        r_h, r_m = g.residuals()
        E = g.tot["src"]
        assert E > 100 and g.tot["orifice"] > 0 and g.tot["damp"] > 0, name
        assert abs(r_h) < 1e-4 * E, (name, r_h, E)
        assert -1e-4 * E < r_m < 5e-3 * E, (name, r_m, E)


def test_the_recomputed_source_flow_is_the_circuit_s():
    """The balance recomputes each orifice's flow from the pressures: the source's must be
    the flow the circuit recorded."""
    for motor in ("linear", "rotary"):
        cfg = load_config(overrides={"motor": motor, "control.mode": "cycle"})
        s = sim_mod.Simulation(cfg)
        r = s.run()
        g = s.guard
        t = r["t"]
        src = g.circuit.source
        pG = src.p_mean + src.p_amp * np.sin(2 * np.pi * src.frequency * t)
        gk = g._conductances(t)
        q = sum(gg * (pG - p) / np.sqrt(np.sqrt((pG - p) ** 2 + g.pcr2))
                for gg, p in ((gk[0], r["p1"]), (gk[1], r["p2"])))
        # the distributor's moves begin at step starts: compare away from them
        ok = np.ones(len(t), bool)
        for te in (g.t_reverse, g.t_neutral):
            if te is not None:
                ok &= np.abs(t - te) > 2 * cfg["solver.timestep"]
        scale = np.abs(r["q_supply"]).max()
        assert np.abs(q - r["q_supply"])[ok].max() < 1e-9 * scale + 1e-12, motor


def test_a_sweep_row_of_a_stopped_trial_is_an_error_row_with_the_message(monkeypatch):
    monkeypatch.setattr(sim_mod, "check_timestep", step_limits)
    row = run_row({"control.mode": "ram", "solver.timestep": 1e-4, "solver.duration": 0.3},
                  ISSUE9["piston 0.35 m"])
    assert set(row) == {"error"}
    assert row["error"].startswith("trial stopped at t = ") and "GuardError" not in row["error"]


def test_mujoco_warnings_are_errors_and_leave_no_log_file(tmp_path, monkeypatch):
    """rotor 1e-10 at 0.1 ms: MuJoCo's "Nan, Inf or huge value in QACC" (it resets the
    state and goes on) is the trial's error, and no MUJOCO_LOG.TXT appears."""
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(guards, "MESH_SLACK", float("inf"))
    monkeypatch.setattr(sim_mod, "check_timestep", step_limits)
    with pytest.raises(GuardError) as err:
        _sim(ISSUE9["rotor 1e-10 kg m2"], **{"solver.timestep": 1e-4, "solver.duration": 0.3})
    assert err.value.check == "mujoco" and "qacc" in str(err.value)
    assert not list(tmp_path.iterdir())


def test_the_cli_exits_4_with_one_line_and_writes_nothing(tmp_path):
    """The CLI path: a guard-stopped trial (the 0.35 m piston with the step check made to
    pass, in a real process) exits EXIT_GUARD with one line on stderr, no folder."""
    code = ("import sys, rammer_mj.simulation as s, rammer_mj.stability as st, rammer_mj.cli as c;"
            "s.check_timestep = st.step_limits; st.check_timestep = st.step_limits;"
            "sys.exit(c.main(sys.argv[1:]))")
    out = tmp_path / "run"
    p = subprocess.run([sys.executable, "-c", code, "trial", "--set", "control.mode=ram",
                        "--set", "linear.piston_diameter=0.35", "--set", "solver.duration=0.3",
                        "--out", str(out)], capture_output=True, text=True, timeout=300)
    assert p.returncode == EXIT_GUARD, p.stderr
    lines = [ln for ln in p.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "trial stopped at t =" in lines[0]
    assert not out.exists() and p.stdout.strip() == ""


def test_progress_follows_the_real_end_of_the_ram():
    """The CLI's bar: the shell's way to the end position, then the rammer's way back, not
    a share of solver.duration (a cycle's 6 s, where a ram ends near 0.9 s)."""
    from rammer_mj.cli import Progress, progress_words

    share, words = progress_words(0.45, 0.825, 0.85, 1.65, "ramming", 0.85)
    assert share == 0.5 and "shell 825 of 1650 mm" in words and "0.450 s" in words
    share, words = progress_words(2.0, 0.425, 0.425, 1.65, "returning", 1.7)
    assert share == 0.75 and "425 mm from its stop" in words
    seen = []

    class Probe(Progress):
        def __init__(self):
            super().__init__(6.0, "cycle", enabled=False)

        def __call__(self, t, t_max):
            q = self.sim.data.qpos
            seen.append((t, float(q[self._i[0]])))

    run_trial(load_config(overrides={"solver.duration": 0.5}), progress=Probe())
    assert seen and all(x > 0 for t, x in seen[1:])   # the live shell position was read


@pytest.mark.parametrize("name", list(ISSUE9))
def test_issue9_instances_on_the_cli_are_refused_or_sane_never_nonsense_with_exit_0(
        name, capsys, tmp_path):
    """At the paper's 0.1 ms: refused before the run (exit 2).  With "auto": a sane ram
    (exit 0: the pressures within the source's reach, speeds of a ram, the rammer within its
    stops), or stopped by a guard (exit 4) for the rotor too light for its rack."""
    import json

    from rammer_mj.cli import main

    sets = [a for k, v in ISSUE9[name].items() for a in ("--set", f"{k}={v}")]
    sets += ["--set", "control.mode=ram", "--set", "solver.duration=0.3"]
    assert main(["trial", "-q", "--no-plot", "--out", str(tmp_path / "a"), *sets]) == 2
    code = main(["trial", "-q", "--no-plot", "--out", str(tmp_path / "b"), *sets,
                 "--set", "solver.timestep=auto"])
    if name.startswith("rotor"):
        assert code == EXIT_GUARD and not (tmp_path / "b").exists()
        assert "rack slipped" in capsys.readouterr().err
        return
    assert code == 0
    s = json.loads((tmp_path / "b" / "summary.json").read_text())
    assert max(s["p1_max"], s["p2_max"]) < 2 * 4.1e6 and s["v_shell_max"] < 3.0
    assert s["q_supply_mean"] > 0 and not s["cavitation"]


def test_the_issue_s_endless_ram_is_refused_naming_the_keys(capsys):
    """Issue 9 §2: source 0.2 MPa, 75°, friction 1, 600 s at 0.01 ms (6e7 steps; the CLI
    reached 15.6 GB) is refused before anything runs."""
    from rammer_mj.cli import main

    code = main(["trial", "--set", "source.pressure_mean=2e5", "--set",
                 "source.pressure_amplitude=0", "--set", "mechanics.elevation_deg=75", "--set",
                 "mechanics.tray_friction=1", "--set", "solver.duration=600", "--set",
                 "solver.timestep=1e-5"])
    err = capsys.readouterr().err
    assert code == 2 and "solver.duration" in err and "solver.timestep" in err


def test_a_guard_error_crosses_a_process_pool_whole():
    import pickle

    err = pickle.loads(pickle.dumps(GuardError("trial stopped at t = 1 s: x", check="energy",
                                               t=1.0, timestep=1e-4, retry=False)))
    assert (str(err), err.check, err.t, err.timestep, err.retry) == \
        ("trial stopped at t = 1 s: x", "energy", 1.0, 1e-4, False)
