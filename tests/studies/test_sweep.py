"""rammer-mj sweep and rammer_mj.sweep end to end: grids, resume after signals, refusals."""

from __future__ import annotations

import csv
import importlib
import json
import os
import shlex
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from conftest import need

import rammer_mj
from rammer_mj import ConfigError
from rammer_mj.cli import main

# The module, not the function rammer_mj.sweep re-exports.
sw = importlib.import_module("rammer_mj.sweep")

ROOT = Path(__file__).resolve().parents[2]
GRID = {"mechanics.elevation_deg": [0.0, 35.0, 70.0], "motor": ["linear", "rotary"]}
SHORT = {"solver.duration": 0.25}   # not rammed, but a full trial's machinery in 1/4 the time


def _csv_rows(path: Path) -> list[dict[str, str]]:
    with open(path, newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


def _no_temp_files(folder: Path) -> None:
    assert not [p.name for p in folder.iterdir() if p.name.endswith(".tmp")]


# ---------------------------------------------------------------------------------------------
# A small grid


def test_small_grid_rows_match_single_trials(tmp_path):
    cfg = rammer_mj.load_config(overrides={"control.mode": "ram"})
    rows = sw.sweep(cfg, GRID, out=tmp_path, workers=2, progress=False)
    assert isinstance(rows, sw.Table) and isinstance(rows, list)
    assert [r["index"] for r in rows] == list(range(6))
    expected = sw.grid(GRID)
    assert [{k: r[k] for k in GRID} for r in rows] == expected
    for row, inputs in zip(rows, expected, strict=True):
        # the sweep takes solver.timestep = "auto" when the configuration does not set it
        single = rammer_mj.run_trial(cfg.replace({**inputs, "solver.timestep": "auto"}))
        for key in sw.SUMMARY_COLUMNS:
            assert row[key] == single.summary.get(key), (inputs, key)   # bit-identical
        assert row["timestep"] == single.config["solver.timestep"] == \
            rammer_mj.stability.auto_timestep(cfg.replace(inputs))
        assert row["error"] is None and row["warnings"] is None
        assert row["rammed"] and row["verdict"] == "within"
    # The files: results.csv reads back to the same table, in index order.
    assert sw.read_rows(tmp_path / "results.csv") == list(rows)
    header = next(csv.reader(open(tmp_path / "results.csv", encoding="utf-8")))
    assert header[:3] == ["index", "mechanics.elevation_deg", "motor"]
    assert header[-3:] == ["timestep", "warnings", "error"] and "config" not in header
    assert header.count("motor") == 1
    assert (tmp_path / "sweep.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    study = json.loads((tmp_path / "study.json").read_text())
    assert study["trials"] == expected
    # the keys the base sets: what follows from them is derived in each trial again
    assert study["base"] == {"control.mode": "ram", "solver.timestep": "auto"}
    pq = need("pyarrow.parquet")
    assert pq.read_table(tmp_path / "results.parquet").to_pylist() == list(rows)
    _no_temp_files(tmp_path)
    assert not (tmp_path / ".rammer-mj.lock").exists()


def test_a_sweep_returns_one_type_and_a_frame_on_request():
    cfg = rammer_mj.load_config(overrides=SHORT)
    table = sw.sweep(cfg, {"mechanics.elevation_deg": [0.0, 10.0]}, workers=1, progress=False)
    assert type(table) is sw.Table
    assert table.columns == sw.Study(cfg, sw.grid({"mechanics.elevation_deg": [0]})).columns
    assert table.column("mechanics.elevation_deg") == [0.0, 10.0]
    pd = need("pandas")
    df = table.to_pandas()
    assert isinstance(df, pd.DataFrame) and list(df.columns) == table.columns
    assert list(df["mechanics.elevation_deg"]) == [0.0, 10.0]
    df2 = sw.sweep(cfg, {"mechanics.elevation_deg": [0.0, 10.0]}, workers=1, progress=False,
                   as_frame=True)
    assert df2.equals(df)


def test_the_step_is_auto_unless_the_user_sets_it():
    cfg = rammer_mj.load_config(overrides=SHORT)
    g = {"mechanics.elevation_deg": [0.0], "motor": ["linear", "rotary"]}
    auto = sw.sweep(cfg, g, workers=1, progress=False)
    from rammer_mj.stability import auto_timestep
    dt_lin, dt_rot = (auto_timestep(cfg.replace({"motor": m, "solver.timestep": "auto"}))
                      for m in ("linear", "rotary"))
    assert [r["timestep"] for r in auto] == [dt_lin, dt_rot]
    given = sw.sweep(cfg.replace({"solver.timestep": 1e-4}), g, workers=1, progress=False)
    assert [r["timestep"] for r in given] == [1e-4, 1e-4]
    kept = sw.sweep(cfg, g, workers=1, progress=False, timestep_auto=False)
    assert [r["timestep"] for r in kept] == [1e-4, 1e-4]
    varied = sw.sweep(cfg, {"solver.timestep": "1e-4,auto"}, workers=1, progress=False)
    assert [r["solver.timestep"] for r in varied] == [1e-4, "auto"]
    assert [r["timestep"] for r in varied] == [1e-4, dt_lin]


def test_what_follows_from_a_varied_key_follows_it_in_each_trial():
    """The pressure switch follows the source pressure; a preset brings its mass."""
    cfg = rammer_mj.load_config(overrides=SHORT)
    study = sw.Study(cfg, sw.grid({"source.pressure_mean": [2e6, 4e6],
                                   "ammunition.preset": ["152mm", "122mm"]}))
    for i, t in enumerate(study.trials):
        c = study.config(i)
        assert c["control.reverse_pressure"] == pytest.approx(0.9 * t["source.pressure_mean"])
        assert c["ammunition.projectile_mass"] == {"152mm": 43.5, "122mm": 21.76}[
            t["ammunition.preset"]]
    rows = sw.sweep(cfg, {"ammunition.preset": ["152mm", "122mm"]}, workers=1, progress=False)
    assert all(r["error"] is None for r in rows)


def test_the_optional_reverse_position_can_be_varied_with_none(tmp_path):
    cfg = rammer_mj.load_config(overrides={"solver.duration": 0.05})
    out = tmp_path / "rp"
    rc = main(["sweep", "--vary", "control.reverse_position=none,1.0,1.4", "--set",
               "solver.duration=0.05", "--workers", "1", "--quiet", "--no-plot", "--out",
               str(out)])
    assert rc == 0
    cells = [r["control.reverse_position"] for r in _csv_rows(out / "results.csv")]
    assert cells == ["none", "1.0", "1.4"]
    rows = sw.read_rows(out / "results.csv")
    assert [r["control.reverse_position"] for r in rows] == [None, 1.0, 1.4]
    assert all(r["error"] is None for r in rows)
    # resuming a complete study trusts those rows: nothing runs again, nothing changes
    before = (out / "results.csv").read_bytes()
    assert main(["sweep", "--resume", "--out", str(out), "--quiet", "--no-plot"]) == 0
    assert (out / "results.csv").read_bytes() == before
    assert sw.grid({"control.reverse_position": "none,1"}) == [
        {"control.reverse_position": None}, {"control.reverse_position": 1.0}]
    assert sw.sweep(cfg, {"control.reverse_position": [None, 1.2]}, workers=1,
                    progress=False).column("control.reverse_position") == [None, 1.2]


def test_the_summary_is_per_group_not_pooled(tmp_path, capsys):
    rc = main(["sweep", "--vary", "mechanics.elevation_deg=0,60", "--vary",
               "motor=linear,rotary", "--set", "control.mode=ram", "--workers", "2",
               "--no-plot", "--out", str(tmp_path / "g")])
    assert rc == 0
    out = capsys.readouterr().out.splitlines()
    heads = [s.strip() for s in out if s.strip().startswith(("linear motor:", "rotary motor:"))]
    assert heads == ["linear motor: 2 trials over elevation; verdicts within 2",
                     "rotary motor: 2 trials over elevation; verdicts within 2"]
    ranges = [s for s in out if s.strip().startswith("shell velocity")]
    assert len(ranges) == 2 and all("–" in s for s in ranges)


# ---------------------------------------------------------------------------------------------
# Interruption and resume


def _start_sweep(out: Path, workers: int) -> subprocess.Popen:
    cmd = [sys.executable, "-m", "rammer_mj.cli", "sweep", "--vary",
           "mechanics.elevation_deg=0:70:2", "--set", "solver.duration=0.3",
           "--workers", str(workers), "--quiet", "--no-plot", "--out", str(out)]
    return subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)


def _rows_written(path: Path) -> int:
    try:
        return max(0, path.read_text(encoding="utf-8").count("\n") - 1)
    except FileNotFoundError:
        return 0


@pytest.mark.parametrize("sig, workers", [(signal.SIGINT, 1), (signal.SIGTERM, 2),
                                          (signal.SIGKILL, 2)],
                         ids=["SIGINT-1-worker", "SIGTERM-2-workers", "SIGKILL-2-workers"])
def test_interrupted_sweep_resumes_and_runs_each_trial_once(tmp_path, sig, workers):
    # every case checks that no worker outlives the sweep (after SIGKILL the orphaned
    # workers are the point): psutil is a test dependency, missing it is no pass
    psutil = need("psutil")
    out = tmp_path / "sweep"
    proc = _start_sweep(out, workers)
    deadline = time.monotonic() + 60
    while _rows_written(out / "results.csv") < 3:
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, "no rows written"
        time.sleep(0.005)
    children = psutil.Process(proc.pid).children(recursive=True)
    if workers > 1:
        assert children, "no worker processes to watch: the exit check would be empty"
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    kept = sw.read_rows(out / "results.csv")
    assert 3 <= len(kept) < 36
    if sig == signal.SIGKILL:  # no say in it: the workers must notice by themselves
        assert proc.returncode == -signal.SIGKILL
        resume = [sys.executable, "-m", "rammer_mj.cli", "sweep", "--resume", "--out", str(out),
                  "--no-plot", "--workers", str(workers)]
    else:
        # one line: how many trials are saved, and the exact command that completes the sweep
        assert proc.returncode == 130, err
        last = err.strip().splitlines()[-1]
        assert last.startswith("rammer-mj sweep: interrupted; ")
        assert f"{len(kept)} of 36 trials are saved in {out / 'results.csv'}" in last
        command = last.split("complete the sweep with: ", 1)[1]
        assert command == shlex.join(["rammer-mj", "sweep", "--resume", "--out", str(out),
                                      "--workers", str(workers), "--no-plot"])
        resume = [sys.executable, "-m", "rammer_mj.cli", *shlex.split(command)[1:]]
    # Nothing half-written; the finished rows kept; the workers gone.
    _no_temp_files(out)
    json.loads((out / "study.json").read_text())
    gone_by = time.monotonic() + 10

    def alive(c) -> bool:
        try:
            return c.is_running() and c.status() != psutil.STATUS_ZOMBIE
        except psutil.NoSuchProcess:
            return False

    while any(alive(c) for c in children):
        assert time.monotonic() < gone_by, "worker processes outlived the sweep"
        time.sleep(0.05)

    res = subprocess.run(resume, cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    assert f"resuming: {len(kept)} done, running {36 - len(kept)}" in res.stderr
    rows = sw.read_rows(out / "results.csv")
    assert [r["index"] for r in rows] == list(range(36))         # every trial exactly once
    assert [r["mechanics.elevation_deg"] for r in rows] == [2.0 * i for i in range(36)]
    assert all(r["error"] is None for r in rows)
    for r in kept:                                               # the kept rows are unchanged
        assert rows[r["index"]] == r
    probe = rows[len(kept) + 1]                                   # and a resumed one is right
    cfg = rammer_mj.load_config(overrides={"mechanics.elevation_deg": probe[
        "mechanics.elevation_deg"], "solver.duration": 0.3, "solver.timestep": "auto"})
    summary = rammer_mj.run_trial(cfg).summary
    assert all(probe[k] == summary.get(k) for k in sw.SUMMARY_COLUMNS)

    # A complete sweep resumes to nothing.
    again = main(["sweep", "--resume", "--out", str(out), "--quiet", "--no-plot"])
    assert again == 0 and sw.read_rows(out / "results.csv") == rows


def test_an_existing_or_different_study_is_refused(tmp_path, capsys):
    args = ["sweep", "--vary", "mechanics.elevation_deg=0,10", "--set", "solver.duration=0.05",
            "--workers", "1", "--quiet", "--no-plot", "--out", str(tmp_path)]
    assert main(args) == 0
    capsys.readouterr()
    assert main(args) == 2
    assert "already holds a sweep; add --resume" in capsys.readouterr().err
    other = [a.replace("0,10", "0,20") for a in args] + ["--resume"]
    assert main(other) == 2
    err = capsys.readouterr().err
    assert "holds a different study" in err and len(err.strip().splitlines()) == 1


# ---------------------------------------------------------------------------------------------
# A trial that fails while it runs


def test_a_trial_failing_at_run_time_is_an_error_row_and_the_others_complete(
        tmp_path, capsys, monkeypatch):
    import rammer_mj.simulation as simulation

    real = simulation.run_trial

    def flaky(cfg, *a, **kw):
        if cfg["mechanics.elevation_deg"] == 20.0:
            raise RuntimeError("the engine gave up\nat step 12")
        return real(cfg, *a, **kw)

    monkeypatch.setattr(simulation, "run_trial", flaky)
    cfg = rammer_mj.load_config(overrides=SHORT)
    rows = sw.sweep(cfg, {"mechanics.elevation_deg": [10.0, 20.0, 40.0]}, out=tmp_path,
                    workers=1, progress=False)
    assert [r["index"] for r in rows] == [0, 1, 2]
    assert rows[1]["error"] == "RuntimeError: the engine gave up at step 12"
    assert all(rows[1][k] is None for k in sw.SUMMARY_COLUMNS)
    for r in (rows[0], rows[2]):
        assert r["error"] is None and r["reason"] == "duration exceeded"
    assert sw.read_rows(tmp_path / "results.csv") == list(rows)
    assert (tmp_path / "sweep.png").is_file()

    # On the command line: the sweep goes on, exit status 1 and a one-line note.
    out = tmp_path / "cli"
    rc = main(["sweep", "--vary", "mechanics.elevation_deg=10,20", "--set",
               "solver.duration=0.25", "--workers", "1", "--quiet", "--out", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 1 and len(err) == 1 and "1 of 2 trials failed" in err[0]
    assert [bool(r["error"]) for r in _csv_rows(out / "results.csv")] == [False, True]


# ---------------------------------------------------------------------------------------------
# Refused before the first trial: what a trial would refuse, a sweep refuses (exit 2)


@pytest.mark.parametrize("extra, words", [
    # out-of-range grid values (issue 10 §2: "2 of 10 failed at run time")
    (["--vary", "mechanics.elevation_deg=0:80:10"], "mechanics.elevation_deg = 80 is out of range"),
    (["--vary", "mechanics.elevation_deg=10,90"], "≥ -5 and ≤ 75"),
    (["--vary", "mechanics.clearance=10,20"], "10 mm is 0.01"),
    # a contradiction between a varied key and the base
    (["--vary", "linear.rod_diameter=0.04,0.06"],
     "1 of 2 trials cannot run, e.g. #1 (linear.rod_diameter=0.06)"),
    # every trial would refuse the step (issue 9 §4: was a folder of error rows, exit 1)
    (["--vary", "mechanics.elevation_deg=0,10", "--set", "solver.timestep=0.01"],
     "every trial would refuse this: solver.timestep = 0.01 s"),
    (["--vary", "mechanics.linkage_stiffness=2e5,1e9", "--set", "solver.timestep=1e-4"],
     "1 of 2 trials cannot run"),   # with "auto" (no --set) the stiff one takes a finer step
    (["--samples", "50", "--vary", "mechanics.tray_friction=normal(0.05,0.1)"],
     "draws are outside the key's range"),
])
def test_a_study_no_trial_could_run_is_refused_before_it_starts(tmp_path, capsys, extra, words):
    out = tmp_path / "x"
    rc = main(["sweep", *extra, "--workers", "1", "--out", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1, err
    assert words in err[0], err[0]
    assert not out.exists()


def test_trial_and_sweep_refuse_the_same_step_alike(tmp_path):
    t = subprocess.run([sys.executable, "-m", "rammer_mj.cli", "trial", "--set",
                        "solver.timestep=0.01", "--out", str(tmp_path / "t")], cwd=ROOT,
                       capture_output=True, text=True, timeout=60)
    s = subprocess.run([sys.executable, "-m", "rammer_mj.cli", "sweep", "--set",
                        "solver.timestep=0.01", "--vary", "mechanics.elevation_deg=0,10",
                        "--out", str(tmp_path / "s")], cwd=ROOT, capture_output=True,
                       text=True, timeout=60)
    assert t.returncode == s.returncode == 2
    why = t.stderr.strip().removeprefix("rammer-mj trial: config: ")
    assert why in s.stderr
    assert not (tmp_path / "t").exists() and not (tmp_path / "s").exists()


def test_the_python_api_refuses_before_it_starts(tmp_path):
    cfg = rammer_mj.load_config(overrides=SHORT)
    with pytest.raises(ConfigError, match="1 of 2 trials cannot run.*elevation_deg = 80"):
        sw.sweep(cfg, [{"mechanics.elevation_deg": 10.0}, {"mechanics.elevation_deg": 80.0}],
                 out=tmp_path / "x", workers=1)
    with pytest.raises(ConfigError, match="mechanics.elevation_deg = 80 is out of range"):
        sw.sweep(cfg, {"mechanics.elevation_deg": [10.0, 80.0]}, out=tmp_path / "x")
    assert not (tmp_path / "x").exists()


# ---------------------------------------------------------------------------------------------
# Monte Carlo on the command line


def test_monte_carlo_command(tmp_path, capsys):
    args = ["sweep", "--samples", "4", "--seed", "3", "--vary",
            "mechanics.elevation_deg=uniform(0,70)", "--vary", "mechanics.tray_friction="
            "truncnorm(-2,2,loc=0.15,scale=0.01)", "--set", "control.mode=ram",
            "--workers", "2", "--out", str(tmp_path)]
    assert main(args) == 0
    out = capsys.readouterr().out
    assert "outside Table 1  0 of 4 = 0.0 % (95 % Wilson CI 0.0–49.0 %)" in out
    rows = sw.read_rows(tmp_path / "results.csv")
    drawn = sw.monte_carlo({"mechanics.elevation_deg": "uniform(0,70)",
                            "mechanics.tray_friction": "truncnorm(-2,2,loc=0.15,scale=0.01)"},
                           4, seed=3)
    assert [{k: r[k] for k in drawn[0]} for r in rows] == list(drawn)
    study = json.loads((tmp_path / "study.json").read_text())
    assert study["mode"] == "monte-carlo" and study["seed"] == 3 and study["samples"] == 4
    assert (tmp_path / "sweep.png").read_bytes()[:4] == b"\x89PNG"


def test_monte_carlo_through_the_python_api_is_a_monte_carlo_study(tmp_path):
    samples = sw.monte_carlo({"mechanics.tray_friction": "uniform(0.1,0.2)"}, 4, seed=3,
                             sampling="lhs")
    cfg = rammer_mj.load_config(overrides={"solver.duration": 0.05})
    sw.sweep(cfg, samples, out=tmp_path / "mc", workers=1, plot=False)
    doc = json.loads((tmp_path / "mc" / "study.json").read_text())
    assert doc["mode"] == "monte-carlo" and doc["sampling"] == "lhs" and doc["seed"] == 3


# ---------------------------------------------------------------------------------------------
# Bad input: exit 2, one line naming the problem and the fix


@pytest.mark.parametrize("extra, words", [
    (["--vary", "mechanics.elevation_deg"], "no '='"),
    (["--vary", "mechanics.elevaton=0:70:5"], "did you mean mechanics.elevation_deg"),
    (["--vary", "nosuch.key=1,2"], "unknown key nosuch.key"),
    (["--vary", "mechanics.elevation_deg=0:70"], "is not a:b:step"),
    (["--vary", "mechanics.elevation_deg=0:70:-5"], "give the step the sign"),
    (["--vary", "mechanics.elevation_deg=0:70:0"], "does not go from"),
    (["--vary", "mechanics.elevation_deg=zero,10"], "'zero' is not a number"),
    (["--vary", "mechanics.elevation_deg=0-70"],
     "write a range as start:end:step (end included), e.g. mechanics.elevation_deg=0:70:5"),
    (["--vary", "mechanics.elevation_deg=1,,2"], "an empty value"),
    (["--vary", "motor=0:1:1"], "list the values: motor=linear,rotary"),
    (["--vary", "motor=linear,rotory"], "did you mean rotary"),
    (["--vary", "control.reverse_position=nowhere"], '"none" or a number'),
    (["--samples", "5", "--vary", "linear.R1=gauss(2.2e11,1e10)"], "unknown distribution 'gauss'"),
    (["--samples", "5", "--vary", "linear.R1=normal(2.2e11)"], "takes 2 numbers"),
    (["--samples", "5", "--vary", "linear.R1=normal(2.2e11,-1)"], "negative"),
    (["--samples", "5", "--vary", "mechanics.tray_friction=uniform(0.2,0.1)"], "reversed"),
    (["--samples", "5", "--vary", "mechanics.tray_friction=truncnorm(1)"],
     "write truncnorm(a, b, loc=0, scale=1)"),
    (["--samples", "5", "--vary", "mechanics.tray_friction=lognorm(-1)"], "invalid parameters"),
    (["--samples", "5", "--vary", "motor=normal(1,2)"], "use motor=choice(linear,rotary)"),
    (["--samples", "5", "--vary", "mechanics.elevation_deg=0:70:5"], "a grid in a Monte Carlo"),
    (["--samples", "0", "--vary", "linear.R1=normal(2.2e11,1e10)"], "--samples 0"),
    (["--vary", "linear.R1=normal(2.2e11,1e10)"], "add --samples N"),
    (["--vary", "mechanics.elevation_deg=0,1", "--vary", "mechanics.elevation_deg=2"],
     "varied twice"),
    (["--vary", "mechanics.elevation_deg=0,1", "--seed", "3"], "--seed applies to Monte Carlo"),
    (["--vary", "mechanics.elevation_deg=0,1", "--sampling", "sobol"],
     "--sampling applies to Monte Carlo"),
    (["--vary", "mechanics.elevation_deg=0,1", "--workers", "0"], "--workers 0"),
    ([], "nothing to vary"),
    (["--resume"], "--resume needs the folder"),
])
def test_bad_input_exits_2_with_one_line(tmp_path, capsys, extra, words):
    rc = main(["sweep", *extra, "--out", str(tmp_path / "x")] if "--resume" not in extra
              else ["sweep", *extra])
    err = capsys.readouterr().err
    assert rc == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("rammer-mj sweep: ") and words in lines[0], lines[0]
    assert not (tmp_path / "x").exists()


def test_bad_vary_exit_status_of_the_real_command(tmp_path):
    res = subprocess.run([sys.executable, "-m", "rammer_mj.cli", "sweep", "--samples", "3",
                          "--vary", "linear.R1=lognormal(1,2)", "--out", str(tmp_path / "x")],
                         cwd=ROOT, capture_output=True, text=True, timeout=60,
                         env={**os.environ, "PYTHONWARNINGS": "ignore"})
    assert res.returncode == 2
    assert res.stderr.count("\n") == 1 and "unknown distribution 'lognormal'" in res.stderr
    assert "did you mean lognorm?" in res.stderr
    assert res.stdout == ""
