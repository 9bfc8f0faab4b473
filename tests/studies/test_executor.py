"""The one executor layer (issue 10 §1): this process, a process pool, any executor, Dask."""

from __future__ import annotations

import importlib
import os
from concurrent.futures import Executor, Future

import pytest
from conftest import need

import rammer_mj
from rammer_mj.studies import Pool, SweepError, TrialsLost, evaluate, run_row

sw = importlib.import_module("rammer_mj.sweep")
SHORT = {"solver.duration": 0.1}
GRID = {"mechanics.elevation_deg": [0.0, 35.0, 70.0], "motor": ["linear", "rotary"]}


def square(x: float) -> float:
    return x * x


def pid(_: object) -> int:
    return os.getpid()


def die(_: object) -> None:
    os._exit(3)


def test_map_keeps_order_in_process_and_in_a_pool():
    xs = [3.0, -1.0, 2.5, 0.0, 7.0]
    assert Pool(workers=1).map(square, xs) == [x * x for x in xs]
    assert Pool(workers=2).map(square, xs) == [x * x for x in xs]
    assert Pool(workers=2)(square, xs) == [x * x for x in xs]   # scipy's workers=pool form


def test_a_pool_in_a_with_block_keeps_its_processes():
    with Pool(workers=2) as pool:
        a = set(pool.map(pid, range(8)))
        own = pool._own
        b = set(pool.map(pid, range(8)))
        assert pool._own is own                     # the same pool served both
        procs = set(own._processes)
    assert os.getpid() not in a and a | b <= procs
    assert pool._own is None                        # and it ended with the block


def test_a_dead_worker_stops_the_run_in_words():
    with pytest.raises(SweepError, match="a worker process died.*--resume"):
        Pool(workers=2).map(die, range(4))


def test_evaluate_gives_rows_in_trial_order_whatever_runs_them():
    cfg = rammer_mj.load_config(overrides=SHORT)
    trials = sw.grid(GRID)
    serial = evaluate(cfg, trials, run_row, workers=1)
    assert evaluate(cfg, trials, run_row, workers=2) == serial
    assert [r["steps"] for r in serial] == [1000] * 6 and all(r["error"] is None for r in serial)


def test_the_pool_is_what_scipy_optimisers_take_as_workers():
    """Issue 12 evaluates a population through this layer: same optimum, in parallel."""
    from scipy.optimize import differential_evolution

    def run(workers):
        with Pool(workers=workers) as pool:
            return differential_evolution(_quadratic, [(-2, 2), (-2, 2)], seed=3, maxiter=15,
                                          tol=0, polish=False, updating="deferred",
                                          workers=pool.map)
    a, b = run(1), run(2)
    assert (a.x == b.x).all() and a.fun == b.fun
    assert abs(a.x[0] - 0.5) < 0.05 and abs(a.x[1] + 0.25) < 0.05


def _quadratic(x) -> float:
    return float((x[0] - 0.5) ** 2 + (x[1] + 0.25) ** 2)


class _LosingExecutor(Executor):
    """Runs trials in this process, but 'loses' some of them as a dead cluster would."""

    def __init__(self, lose):
        self.lose, self.n = set(lose), 0

    def submit(self, fn, *args, **kwargs):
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
    with pytest.raises(TrialsLost, match="2 trials did not run.*--resume") as err:
        sw.sweep(cfg, grid, executor=_LosingExecutor({1, 3}), out=out)
    assert err.value.lost == [1, 3]
    assert sorted(r["index"] for r in sw.read_rows(out / "results.csv")) == [0, 2]
    rows = sw.sweep(cfg, grid, out=out, resume=True, workers=1, plot=False)
    assert [r["index"] for r in rows] == [0, 1, 2, 3]
    assert all(r["error"] is None for r in rows)


def test_dask_local_cluster_gives_the_process_pool_table():
    distributed = need("distributed")
    import logging

    cfg = rammer_mj.load_config(overrides=SHORT)
    pool = sw.sweep(cfg, GRID, workers=2, progress=False)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                                  dashboard_address=None, silence_logs=logging.ERROR) as cluster, \
            distributed.Client(cluster) as client:
        via_executor = sw.sweep(cfg, GRID, executor=client.get_executor(), progress=False)
        via_client = sw.sweep(cfg, GRID, executor=client, progress=False)
        assert Pool(client).map(square, [1.0, 2.0]) == [1.0, 4.0]
    assert via_executor == pool
    assert via_client == pool


def test_dask_local_on_the_command_line_matches_the_process_pool(tmp_path):
    """--dask local runs worker processes: the trials cross a process boundary both ways."""
    need("distributed")
    from rammer_mj.cli import main

    common = ["sweep", "--vary", "mechanics.elevation_deg=0,35,70", "--vary",
              "motor=linear,rotary", "--set", "solver.duration=0.1", "--workers", "2",
              "--quiet", "--no-plot"]
    assert main([*common, "--dask", "local", "--out", str(tmp_path / "dask")]) == 0
    assert main([*common, "--out", str(tmp_path / "pool")]) == 0
    dask_rows = sw.read_rows(tmp_path / "dask" / "results.csv")
    # the sweep took the "auto" step of each trial (a row records it)
    from rammer_mj.stability import auto_timestep
    auto = [auto_timestep(rammer_mj.load_config(overrides={
        "mechanics.elevation_deg": r["mechanics.elevation_deg"], "motor": r["motor"],
        "solver.duration": 0.1, "solver.timestep": "auto"})) for r in dask_rows]
    assert [r["timestep"] for r in dask_rows] == auto and all(1e-4 < dt <= 3.5e-4 for dt in auto)
    assert (tmp_path / "dask" / "results.csv").read_bytes() == \
        (tmp_path / "pool" / "results.csv").read_bytes()
