"""rammer-mj sweep and rammer_mj.sweep (issue 5): grids, Monte Carlo, resume, Dask, errors."""

from __future__ import annotations

import csv
import importlib
import json
import math
import os
import signal
import statistics
import subprocess
import sys
import time
from concurrent.futures import Executor
from pathlib import Path

import pytest
from conftest import need

import rammer_mj
from rammer_mj.cli import main

# The module, not the function rammer_mj.sweep re-exports.
sw = importlib.import_module("rammer_mj.sweep")

ROOT = Path(__file__).resolve().parent.parent
GRID = {"mechanics.elevation_deg": [0.0, 35.0, 70.0], "motor": ["linear", "rotary"]}
SHORT = {"solver.duration": 0.25}   # not rammed, but a full trial's machinery in 1/4 the time


def _csv_rows(path: Path) -> list[dict[str, str]]:
    with open(path, newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


def _no_temp_files(folder: Path) -> None:
    assert not [p.name for p in folder.iterdir() if p.name.endswith(".tmp")]


# ---------------------------------------------------------------------------------------------
# Parsing


def test_parse_vary_grid_forms():
    assert sw.parse_vary("mechanics.elevation_deg=0:70:5")[1] == [5.0 * i for i in range(15)]
    assert sw.parse_vary("mechanics.tray_friction=0.1:0.3:0.1")[1] == [0.1, 0.2, 0.3]
    assert sw.parse_vary("mechanics.elevation_deg=70:0:-35")[1] == [70.0, 35.0, 0.0]
    assert sw.parse_vary("mechanics.elevation_deg=0:10:4")[1] == [0.0, 4.0, 8.0]
    assert sw.parse_vary("mechanics.tray_friction=0.10,0.15,0.20")[1] == [0.10, 0.15, 0.20]
    assert sw.parse_vary("motor=linear,rotary") == ("motor", ["linear", "rotary"])
    assert sw.parse_vary("mechanics.rammer_weight=true,false")[1] == [True, False]
    assert sw.parse_vary("linear.R1=normal(2.2e11,1e10)")[1] == sw.Normal(2.2e11, 1e10)
    assert sw.parse_vary("mechanics.tray_friction=uniform(0.1,0.2)")[1] == sw.Uniform(0.1, 0.2)
    assert sw.parse_vary("motor=choice(linear,rotary)")[1] == sw.Choice(("linear", "rotary"))


def test_grid_is_the_product_last_key_fastest():
    trials = sw.grid({"mechanics.elevation_deg": "0:70:35", "motor": "linear,rotary"})
    assert trials == [{"mechanics.elevation_deg": e, "motor": m}
                      for e in (0.0, 35.0, 70.0) for m in ("linear", "rotary")]


# ---------------------------------------------------------------------------------------------
# A small grid


def test_small_grid_rows_match_single_trials(tmp_path):
    cfg = rammer_mj.load_config()
    rows = sw.sweep(cfg, GRID, out=tmp_path, workers=2, progress=False, as_frame=False)
    assert [r["index"] for r in rows] == list(range(6))
    expected = sw.grid(GRID)
    assert [{k: r[k] for k in GRID} for r in rows] == expected
    for row, inputs in zip(rows, expected, strict=True):
        summary = rammer_mj.run_trial(cfg.replace(inputs)).summary
        for key in sw.SUMMARY_COLUMNS:
            assert row[key] == summary[key], (inputs, key)   # bit-identical
        assert row["error"] is None
        assert row["rammed"] and row["verdict"] == "within"
    # The files: results.csv reads back to the same table, in index order.
    assert sw.read_rows(tmp_path / "results.csv") == rows
    header = next(csv.reader(open(tmp_path / "results.csv", encoding="utf-8")))
    assert header[:3] == ["index", "mechanics.elevation_deg", "motor"]
    assert header[-1] == "error" and "config" not in header
    assert header.count("motor") == 1
    assert (tmp_path / "sweep.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    study = json.loads((tmp_path / "study.json").read_text())
    assert study["trials"] == expected and study["base"] == dict(cfg)
    pq = need("pyarrow.parquet")
    table = pq.read_table(tmp_path / "results.parquet").to_pylist()
    assert table == rows
    _no_temp_files(tmp_path)


def test_dataframe_when_pandas_is_installed():
    pd = need("pandas")
    cfg = rammer_mj.load_config(overrides=SHORT)
    df = sw.sweep(cfg, {"mechanics.elevation_deg": [0.0, 10.0]}, workers=1, progress=False)
    assert isinstance(df, pd.DataFrame)
    assert list(df["mechanics.elevation_deg"]) == [0.0, 10.0]
    assert list(df.columns) == sw.Study(cfg, sw.grid({"mechanics.elevation_deg": [0]})).columns


# ---------------------------------------------------------------------------------------------
# Interruption and resume


def _start_sweep(out: Path, workers: int) -> subprocess.Popen:
    cmd = [sys.executable, "-m", "rammer_mj.cli", "sweep", "--vary",
           "mechanics.elevation_deg=0:70:2", "--set", "solver.duration=0.3",
           "--workers", str(workers), "--quiet",
           "--no-plot", "--out", str(out)]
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
    if sig == signal.SIGKILL:
        psutil = need("psutil")  # the orphaned workers are the point of this case
    else:
        try:
            import psutil  # comes with distributed; without it the workers' exit is unchecked
        except ImportError:
            psutil = None
    out = tmp_path / "sweep"
    proc = _start_sweep(out, workers)
    deadline = time.monotonic() + 60
    while _rows_written(out / "results.csv") < 3:
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, "no rows written"
        time.sleep(0.01)
    children = psutil.Process(proc.pid).children(recursive=True) if psutil else []
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    if sig == signal.SIGKILL:  # no say in it: the workers must notice by themselves
        assert proc.returncode == -signal.SIGKILL
    else:
        assert proc.returncode == 130, err
        assert err.strip().splitlines()[-1] == "rammer-mj sweep: interrupted"
    # Nothing half-written; the finished rows kept; the workers gone.
    _no_temp_files(out)
    json.loads((out / "study.json").read_text())
    kept = sw.read_rows(out / "results.csv")
    assert 3 <= len(kept) < 36
    gone_by = time.monotonic() + 10
    def alive(c) -> bool:
        try:
            return c.is_running() and c.status() != psutil.STATUS_ZOMBIE
        except psutil.NoSuchProcess:
            return False

    while any(alive(c) for c in children):
        assert time.monotonic() < gone_by, "worker processes outlived the sweep"
        time.sleep(0.05)

    res = subprocess.run([sys.executable, "-m", "rammer_mj.cli", "sweep", "--resume",
                          "--out", str(out), "--no-plot", "--workers", str(workers)],
                         cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    assert f"resuming: {len(kept)} done, running {36 - len(kept)}" in res.stderr
    rows = sw.read_rows(out / "results.csv")
    assert [r["index"] for r in rows] == list(range(36))         # every trial exactly once
    assert [r["mechanics.elevation_deg"] for r in rows] == [2.0 * i for i in range(36)]
    assert all(r["error"] is None and r["steps"] == 3000 for r in rows)
    for r in kept:                                               # the kept rows are unchanged
        assert rows[r["index"]] == r
    probe = rows[len(kept) + 1]                                   # and a resumed one is right
    cfg = rammer_mj.load_config(overrides={"mechanics.elevation_deg": probe[
        "mechanics.elevation_deg"], "solver.duration": 0.3})
    summary = rammer_mj.run_trial(cfg).summary
    assert all(probe[k] == summary[k] for k in sw.SUMMARY_COLUMNS)

    # A complete sweep resumes to nothing.
    again = main(["sweep", "--resume", "--out", str(out), "--quiet", "--no-plot"])
    assert again == 0 and sw.read_rows(out / "results.csv") == rows


def test_resume_skips_a_torn_last_line(tmp_path):
    cfg = rammer_mj.load_config(overrides=SHORT)
    g = {"mechanics.elevation_deg": [0.0, 20.0, 40.0]}
    full = sw.sweep(cfg, g, out=tmp_path, workers=1, progress=False, plot=False,
                    as_frame=False)
    lines = (tmp_path / "results.csv").read_text().splitlines(keepends=True)
    (tmp_path / "results.csv").write_text("".join(lines[:2]) + lines[3][:25])  # 1 row + a torn one
    again = sw.sweep(cfg, g, out=tmp_path, workers=1, resume=True, progress=False,
                     plot=False, as_frame=False)
    assert again == full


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
# A failing trial


def test_failing_trial_gives_an_error_row_and_the_others_complete(tmp_path, capsys):
    cfg = rammer_mj.load_config(overrides=SHORT)
    rows = sw.sweep(cfg, [{"mechanics.elevation_deg": 10.0},
                          {"mechanics.elevation_deg": 80.0},          # out of range
                          {"linear.rod_diameter": 0.06},              # wider than the piston
                          {"solver.timestep": 5e-3},                  # breaks eq. 16
                          {"mechanics.elevation_deg": 40.0}],
                    out=tmp_path, workers=2, progress=False, as_frame=False)
    assert [r["index"] for r in rows] == [0, 1, 2, 3, 4]
    assert "mechanics.elevation_deg = 80 is out of range" in rows[1]["error"]
    assert "linear.rod_diameter" in rows[2]["error"]
    assert "solver.timestep" in rows[3]["error"]
    for r in rows[1:4]:
        assert r["t_end"] is None and "\n" not in r["error"]
    for r in (rows[0], rows[4]):
        assert r["error"] is None and r["steps"] == 2500 and r["reason"] == "duration exceeded"
    assert sw.read_rows(tmp_path / "results.csv") == rows
    assert (tmp_path / "sweep.png").is_file()

    # On the command line: the sweep goes on, exit status 1 and a one-line note.
    out = tmp_path / "cli"
    rc = main(["sweep", "--vary", "mechanics.elevation_deg=10,80", "--set",
               "solver.duration=0.25", "--workers", "1", "--quiet", "--out", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 1 and len(err) == 1 and "1 of 2 trials failed" in err[0]
    cli_rows = _csv_rows(out / "results.csv")
    assert [bool(r["error"]) for r in cli_rows] == [False, True]


# ---------------------------------------------------------------------------------------------
# Monte Carlo


MC = {"linear.R1": "normal(2.2e11,1e10)", "mechanics.tray_friction": "uniform(0.1,0.2)",
      "motor": "choice(linear,rotary)"}


def test_monte_carlo_is_reproducible_and_follows_the_distributions():
    n = 4000
    a = sw.monte_carlo(MC, n, seed=7)
    assert a == sw.monte_carlo(MC, n, seed=7)
    assert a != sw.monte_carlo(MC, n, seed=8)
    # A key's samples depend on the seed and the key only.
    assert [t["linear.R1"] for t in sw.monte_carlo({"linear.R1": MC["linear.R1"]}, n, 7)] == \
        [t["linear.R1"] for t in a]
    r1 = [t["linear.R1"] for t in a]
    mu, sd = 2.2e11, 1e10
    assert abs(statistics.fmean(r1) - mu) < 4 * sd / math.sqrt(n)
    assert abs(statistics.stdev(r1) / sd - 1) < 4 / math.sqrt(2 * n)
    f = [t["mechanics.tray_friction"] for t in a]
    assert 0.1 <= min(f) and max(f) <= 0.2
    assert abs(statistics.fmean(f) - 0.15) < 4 * (0.1 / math.sqrt(12)) / math.sqrt(n)
    assert abs(statistics.pvariance(f) / (0.1**2 / 12) - 1) < 0.1
    share = sum(t["motor"] == "rotary" for t in a) / n
    assert abs(share - 0.5) < 4 * math.sqrt(0.25 / n)
    assert all(isinstance(v, float) for v in r1 + f)


def test_monte_carlo_command(tmp_path, capsys):
    args = ["sweep", "--samples", "4", "--seed", "3", "--vary",
            "mechanics.elevation_deg=uniform(0,70)", "--vary", "mechanics.tray_friction="
            "normal(0.15,0.01)", "--workers", "2", "--out", str(tmp_path)]
    assert main(args) == 0
    out = capsys.readouterr().out
    assert "outside Table 1    0 of 4 = 0.0 % (95 % Wilson CI 0.0–49.0 %" in out
    rows = sw.read_rows(tmp_path / "results.csv")
    drawn = sw.monte_carlo({"mechanics.elevation_deg": "uniform(0,70)",
                            "mechanics.tray_friction": "normal(0.15,0.01)"}, 4, seed=3)
    assert [{k: r[k] for k in drawn[0]} for r in rows] == drawn
    study = json.loads((tmp_path / "study.json").read_text())
    assert study["mode"] == "monte-carlo" and study["seed"] == 3 and study["samples"] == 4
    assert (tmp_path / "sweep.png").read_bytes()[:4] == b"\x89PNG"


def test_wilson_interval():
    lo, hi = sw.wilson_interval(5, 20)
    assert lo == pytest.approx(0.1119, abs=1e-4) and hi == pytest.approx(0.4687, abs=1e-4)
    assert sw.wilson_interval(0, 36)[0] == 0.0
    assert sw.wilson_interval(0, 36)[1] == pytest.approx(0.0964, abs=1e-4)
    assert sw.wilson_interval(10, 10)[1] == 1.0


# ---------------------------------------------------------------------------------------------
# Dask


def test_dask_local_cluster_gives_the_process_pool_table():
    distributed = need("distributed")
    import logging

    cfg = rammer_mj.load_config(overrides=SHORT)
    pool = sw.sweep(cfg, GRID, workers=2, progress=False, as_frame=False)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                                  dashboard_address=None, silence_logs=logging.ERROR) as cluster, \
            distributed.Client(cluster) as client:
        via_executor = sw.sweep(cfg, GRID, executor=client.get_executor(), progress=False,
                                as_frame=False)
        via_client = sw.sweep(cfg, GRID, executor=client, progress=False, as_frame=False)
    assert via_executor == pool
    assert via_client == pool


def test_dask_local_on_the_command_line_matches_the_process_pool(tmp_path):
    """--dask local runs worker processes: the trials cross a process boundary both ways."""
    need("distributed")
    common = ["sweep", "--vary", "mechanics.elevation_deg=0,35,70", "--vary",
              "motor=linear,rotary", "--set", "solver.duration=0.1", "--workers", "2",
              "--quiet", "--no-plot"]
    assert main([*common, "--dask", "local", "--out", str(tmp_path / "dask")]) == 0
    assert main([*common, "--out", str(tmp_path / "pool")]) == 0
    dask_rows = sw.read_rows(tmp_path / "dask" / "results.csv")
    assert [r["steps"] for r in dask_rows] == [1000] * 6
    assert (tmp_path / "dask" / "results.csv").read_bytes() == \
        (tmp_path / "pool" / "results.csv").read_bytes()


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
    (["--vary", "mechanics.elevation_deg=1,,2"], "an empty value"),
    (["--vary", "motor=0:1:1"], "list the values: motor=linear,rotary"),
    (["--vary", "motor=linear,rotory"], "did you mean rotary"),
    (["--samples", "5", "--vary", "linear.R1=gauss(2.2e11,1e10)"], "unknown distribution 'gauss'"),
    (["--samples", "5", "--vary", "linear.R1=normal(2.2e11)"], "takes 2 numbers"),
    (["--samples", "5", "--vary", "linear.R1=normal(2.2e11,-1)"], "negative"),
    (["--samples", "5", "--vary", "mechanics.tray_friction=uniform(0.2,0.1)"], "reversed"),
    (["--samples", "5", "--vary", "motor=normal(1,2)"], "use motor=choice(linear,rotary)"),
    (["--samples", "5", "--vary", "mechanics.elevation_deg=0:70:5"], "a grid in a Monte Carlo"),
    (["--samples", "0", "--vary", "linear.R1=normal(2.2e11,1e10)"], "--samples 0"),
    (["--vary", "linear.R1=normal(2.2e11,1e10)"], "add --samples N"),
    (["--vary", "mechanics.elevation_deg=0,1", "--vary", "mechanics.elevation_deg=2"],
     "varied twice"),
    (["--vary", "mechanics.elevation_deg=0,1", "--seed", "3"], "--seed applies to Monte Carlo"),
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
    assert res.stdout == ""


def test_monte_carlo_through_the_python_api_is_a_monte_carlo_study(tmp_path):
    samples = sw.monte_carlo({"mechanics.tray_friction": "uniform(0.1,0.2)"}, 4, seed=3)
    cfg = rammer_mj.load_config(overrides={"solver.duration": 0.05})
    sw.sweep(cfg, samples, out=tmp_path / "mc", workers=1, as_frame=False, plot=False)
    doc = json.loads((tmp_path / "mc" / "study.json").read_text())
    assert doc["mode"] == "monte-carlo"


class _LosingExecutor(Executor):
    """Runs trials in this process, but 'loses' two of them as a dead cluster would."""

    def __init__(self, lose):
        self.lose, self.n = set(lose), 0

    def submit(self, fn, *args, **kwargs):
        from concurrent.futures import Future

        fut, k = Future(), self.n
        self.n += 1
        if k in self.lose:
            fut.set_exception(OSError("connection to the scheduler lost"))
        else:
            fut.set_result(fn(*args, **kwargs))
        return fut


def test_trials_the_executor_loses_are_not_rows_and_resume_runs_them(tmp_path):
    cfg = rammer_mj.load_config(overrides={"solver.duration": 0.05})
    grid = {"mechanics.elevation_deg": [0.0, 10.0, 20.0, 30.0]}
    out = tmp_path / "lost"
    with pytest.raises(sw.SweepError, match="2 trials did not run.*--resume"):
        sw.sweep(cfg, grid, executor=_LosingExecutor({1, 3}), out=out, as_frame=False)
    assert sorted(r["index"] for r in sw.read_rows(out / "results.csv")) == [0, 2]
    rows = sw.sweep(cfg, grid, out=out, resume=True, workers=1, as_frame=False, plot=False)
    assert [r["index"] for r in rows] == [0, 1, 2, 3]
    assert all(r["error"] is None for r in rows)
