"""rammer-mj optimize against answers known without it (short ram-mode trials, tiny populations).

- the supply pressure that makes v_shell_end exactly 1.5 m/s at 30°, found by brentq on
  single trials, is the optimum of "shortest ram with v_shell_end ≤ 1.5" to 1 %;
- the optimum meets the constraints in every case when its trials are run afresh;
- an infeasible problem ends infeasible, with the least-violating design;
- the same seed gives the same designs.csv, on a process pool and in this process;
- a run stopped by SIGINT and resumed computes none of the trials on disk again.
"""

import csv
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from scipy.optimize import brentq

from rammer_mj import run_trial
from rammer_mj.cli import main
from rammer_mj.config import Config, load_config
from rammer_mj.optimize import optimize

ROOT = Path(__file__).resolve().parents[1]
STEP = 3e-4
KNOWN = f"""
[set]
"control.mode" = "ram"
"mechanics.elevation_deg" = 30
"solver.timestep" = {STEP}
"solver.duration" = 3.0
[variables]
"source.pressure_mean" = [2.0e6, 5.0e6]
[cases]
"mechanics.tray_friction" = [0.15]
[[constraints]]
key = "v_shell_end"
max = 1.5
[objective]
minimize = "t_ram"
[optimizer]
seed = 3
popsize = 5
maxiter = 3
[robustness]
samples = 0
"""


def _v(p: float) -> float:
    cfg = Config({"control.mode": "ram", "mechanics.elevation_deg": 30.0,
                  "solver.timestep": STEP, "solver.duration": 3.0,
                  "mechanics.tray_friction": 0.15, "source.pressure_mean": p})
    return run_trial(cfg).summary["v_shell_end"]


@pytest.fixture(scope="module")
def known(tmp_path_factory):
    d = tmp_path_factory.mktemp("known")
    prob = d / "known.toml"
    prob.write_text(KNOWN)
    res = optimize(prob, d / "pool", workers=2)
    return prob, d, res


def test_the_optimiser_finds_the_pressure_brentq_finds(known):
    _, _, res = known
    p_star = brentq(lambda p: _v(p) - 1.5, 2.0e6, 5.0e6, xtol=1e3)
    p_opt = res.x["source.pressure_mean"]
    print(f"brentq p* = {p_star / 1e6:.4f} MPa, optimiser {p_opt / 1e6:.4f} MPa, "
          f"error {100 * (p_opt - p_star) / p_star:+.3f} %")
    assert res.feasible
    assert abs(p_opt - p_star) / p_star < 0.01
    # the constraint is active: the optimum's velocity is 1.5 m/s from below
    v = res.best.rows[0]["v_shell_end"]
    assert 1.5 * 0.99 < v <= 1.5


def test_best_toml_is_a_configuration_trial_runs(known):
    _, d, res = known
    cfg = load_config(d / "pool" / "best.toml")
    assert cfg["source.pressure_mean"] == res.x["source.pressure_mean"]
    assert run_trial(cfg).summary["v_shell_end"] <= 1.5


def test_serial_and_pool_give_the_same_designs_csv_for_the_same_seed(known):
    prob, d, res = known
    again = optimize(prob, d / "serial", workers=1)
    assert (d / "serial" / "designs.csv").read_bytes() == (d / "pool" / "designs.csv").read_bytes()
    assert again.x == res.x


TWO_CASES = f"""
[set]
"control.mode" = "ram"
"solver.timestep" = {STEP}
"solver.duration" = 3.0
[variables]
"source.pressure_mean" = [2.0e6, 5.0e6]
"mechanics.linkage_stiffness" = [1.0e5, 4.0e5]
[cases]
"mechanics.elevation_deg" = [0, 60]
[[constraints]]
key = "v_shell_end"
table1 = true
margin = 1.1          # 1.4 ... 1.9 m/s
[[constraints]]
key = "p1_max"
max = 3.5e6
[objective]
minimize = {{t_ram = 1.0, p1_max = 0.1}}
[optimizer]
seed = 2
popsize = 3
maxiter = 2
polish_maxiter = 4
[robustness]
samples = 4
seed = 5
"mechanics.elevation_deg" = "uniform(0, 60)"
"""


def test_the_optimum_meets_every_constraint_in_every_case_run_afresh(tmp_path):
    prob = tmp_path / "two.toml"
    prob.write_text(TWO_CASES)
    res = optimize(prob, tmp_path / "out", workers=2)
    assert res.feasible
    cfg = load_config(tmp_path / "out" / "best.toml")
    for j in (0.0, 60.0):
        s = run_trial(cfg.replace({"mechanics.elevation_deg": j})).summary
        assert 1.4 <= s["v_shell_end"] <= 1.9, (j, s["v_shell_end"])
        assert s["p1_max"] <= 3.5e6
    # the robustness Monte Carlo: 4 draws, a share per constraint with its Wilson interval
    rob = res.robustness
    assert len(rob.rows) == 4
    for s in [*rob.shares.values(), rob.any_fail]:
        assert s.n == 4 and 0 <= s.k <= 4 and s.lo <= s.k / s.n <= s.hi
    rows = list(csv.DictReader(open(tmp_path / "out" / "robustness.csv")))
    assert len(rows) == 4
    assert (tmp_path / "out" / "convergence.png").stat().st_size > 10_000


def test_an_infeasible_problem_is_reported_as_infeasible(tmp_path, capsys):
    prob = tmp_path / "inf.toml"
    prob.write_text(KNOWN.replace("max = 1.5", "max = 0.2").replace("maxiter = 3", "maxiter = 1")
                    .replace("seed = 3", "seed = 3\npolish = false"))
    out = tmp_path / "out"
    code = main(["optimize", str(prob), "--out", str(out), "--workers", "2"])
    cap = capsys.readouterr()
    assert code == 1
    assert "INFEASIBLE" in cap.out and "infeasible" in cap.err
    assert not (out / "best.toml").exists()
    text = (out / "least_violating.toml").read_text()
    assert "INFEASIBLE" in text.splitlines()[0]
    # the least-violating design is the least violating of all evaluated: the lowest pressure
    rows = list(csv.DictReader(open(out / "designs.csv")))
    least = min(rows, key=lambda r: float(r["violation"]))
    assert load_config(out / "least_violating.toml")["source.pressure_mean"] == \
        float(least["source.pressure_mean"])
    assert all(r["feasible"] == "False" for r in rows)
    assert float(least["source.pressure_mean"]) == min(float(r["source.pressure_mean"])
                                                       for r in rows)


def _trials_on_disk(folder: Path) -> dict[str, list[str]]:
    with open(folder / "results.csv", newline="") as f:
        rows = list(csv.reader(f))
    return {r[0]: r for r in rows[1:]}


def test_resume_after_sigint_recomputes_nothing_on_disk(known, tmp_path):
    prob, d, res = known
    out = tmp_path / "stopped"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen([sys.executable, "-m", "rammer_mj.cli", "optimize", str(prob),
                             "--out", str(out), "--workers", "2", "--quiet"], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    t0 = time.monotonic()
    while time.monotonic() - t0 < 240:
        if (out / "results.csv").exists() and len(_trials_on_disk(out)) >= 8:
            break
        time.sleep(0.2)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "--resume" in err
    before = _trials_on_disk(out)
    total = res.counts["trials_computed"]          # the uninterrupted run's
    assert 8 <= len(before) < total
    again = optimize(prob, out, workers=2, resume=True)
    assert again.counts["trials_on_disk"] == len(before)
    assert again.counts["trials_computed"] == total - len(before)
    after = _trials_on_disk(out)
    assert all(after[i] == row for i, row in before.items())      # untouched
    assert again.x == res.x


PARETO = f"""
[set]
"control.mode" = "ram"
"mechanics.elevation_deg" = 30
"solver.timestep" = {STEP}
"solver.duration" = 3.0
[variables]
"source.pressure_mean" = [2.5e6, 4.5e6]
[cases]
"mechanics.tray_friction" = [0.15]
[[objectives]]
minimize = "t_ram"
[[objectives]]
minimize = "p1_max"
[optimizer]
seed = 1
popsize = 5
maxiter = 1
polish = false
pareto_points = 2
[robustness]
samples = 0
"""


def test_two_objectives_trace_a_front_that_trades_one_for_the_other(tmp_path):
    prob = tmp_path / "pareto.toml"
    prob.write_text(PARETO)
    res = optimize(prob, tmp_path / "out", workers=2)
    front = res.front
    assert res.feasible and len(front) >= 3
    j1 = [e.objectives[0] for e in front]
    j2 = [e.objectives[1] for e in front]
    # non-dominated: a shorter ram costs a higher peak pressure, all along the front
    assert j1 == sorted(j1) and j2 == sorted(j2, reverse=True)
    # and physically: the faster ram is the one with the higher supply pressure
    p = [e.x[0] for e in front]
    assert p == sorted(p, reverse=True)
    # each ε optimum meets its ε, and a tighter ε costs a longer ram
    assert len(res.epsilon) == 2
    for eps, e in res.epsilon:
        assert e.feasible and e.objectives[1] <= eps
    assert res.epsilon[0][1].objectives[0] <= res.epsilon[1][1].objectives[0]
    assert (tmp_path / "out" / "pareto.png").stat().st_size > 10_000
    rows = list(csv.DictReader(open(tmp_path / "out" / "pareto.csv")))
    assert len(rows) == len(front)
