"""Benchmark the sweep machinery (issue 5).

    .venv/bin/python bench/bench_sweep.py [--trials 32] [--repeat 3]

A 32-trial elevation sweep (linear motor, 0°…70°, full rams) is timed, wall clock,
in interleaved rounds (best of ``--repeat``), each sweep writing its results.csv,
results.parquet and study.json (no plot):

- a plain loop of ``run_trial`` calls: the baseline;
- ``sweep(..., workers=1)``: the trials in this process;
- ``sweep`` through a 1-process pool, and ``sweep(..., workers=2)`` (its own pool of 2);
- two bare processes each looping over half the trials (no sweep machinery): what two
  cores give on this machine at best.

Figures:

- trials per second of each;
- parallel efficiency at 2 workers, ``T(1 worker) / (2 · T(2 workers))`` (target ≥ 90 %);
- overhead against the loop, ``T(sweep, 1 worker) / T(loop) − 1`` (target ≤ 5 %).

The machine may be shared, so wall-clock ratios between runs carry the noise of
whatever else runs.  Two direct measures do not: the *machinery time*, the
sweep's wall time less the time spent inside ``run_trial`` (in process), and the
*busy share* at 2 workers, the time the workers spent inside ``run_trial``
over 2 × the sweep's wall time (what parallel efficiency can at most be lost to the
machinery: start-up, dispatch, results, writing).
"""

from __future__ import annotations

import argparse
import importlib
import multiprocessing
import os
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import rammer_mj
import rammer_mj.simulation as simulation

sweep_mod = importlib.import_module("rammer_mj.sweep")
_run_trial = simulation.run_trial
_busy = None


def _timed_run_trial(*args, **kwargs):
    t0 = time.perf_counter()
    try:
        return _run_trial(*args, **kwargs)
    finally:
        dt = time.perf_counter() - t0
        if _busy is not None:
            with _busy.get_lock():
                _busy.value += dt


def _init_timed(busy) -> None:
    global _busy
    sweep_mod._worker_init()
    _busy = busy
    simulation.run_trial = _timed_run_trial


def _loop_part(base: dict, part: list[dict]) -> int:
    cfg = rammer_mj.Config(base)
    for t in part:
        _run_trial(cfg.replace(t))
    return len(part)


def main(argv=None) -> int:
    global _busy
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=32)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)
    n = args.trials
    cfg = rammer_mj.load_config()
    grid = {"mechanics.elevation_deg": [round(70.0 * i / (n - 1), 6) for i in range(n)]}
    trials = sweep_mod.grid(grid)
    opts = {"plot": False, "progress": False, "as_frame": False}

    def loop():
        for t in trials:
            _run_trial(cfg.replace(t))

    def sweep(**kw):
        with tempfile.TemporaryDirectory() as tmp:
            sweep_mod.sweep(cfg, grid, out=Path(tmp) / "s", **opts, **kw)

    def pool1():
        with ProcessPoolExecutor(1, initializer=sweep_mod._worker_init) as ex:
            sweep(executor=ex)

    def bare2():
        with ProcessPoolExecutor(2) as ex:
            list(ex.map(_loop_part, [dict(cfg)] * 2, [trials[0::2], trials[1::2]]))

    load0 = "/".join(f"{x:.2f}" for x in os.getloadavg())
    loop()
    sweep(workers=1)  # warm the caches (model XML, pyarrow import)
    cases = {"loop": loop, "s1": lambda: sweep(workers=1), "p1": pool1,
             "p2": lambda: sweep(workers=2), "b2": bare2}
    best = dict.fromkeys(cases, float("inf"))
    for _ in range(args.repeat):   # interleaved: a burst of outside load hits every case alike
        for name, fn in cases.items():
            t0 = time.perf_counter()
            fn()
            best[name] = min(best[name], time.perf_counter() - t0)

    # Direct measures: time inside run_trial against the sweep's wall time.
    _busy = multiprocessing.Value("d", 0.0)
    simulation.run_trial = _timed_run_trial
    machinery = []
    for _ in range(args.repeat):
        _busy.value = 0.0
        t0 = time.perf_counter()
        sweep(workers=1)
        wall = time.perf_counter() - t0
        machinery.append((wall - _busy.value, _busy.value))
    simulation.run_trial = _run_trial
    busy2 = []
    for _ in range(args.repeat):
        shared = multiprocessing.Value("d", 0.0)
        with ProcessPoolExecutor(2, initializer=_init_timed, initargs=(shared,)) as ex:
            t0 = time.perf_counter()
            sweep(executor=ex)
            wall = time.perf_counter() - t0
        busy2.append(shared.value / (2 * wall))
    t_mach, t_in = min(machinery)

    t_loop, t_s1, t_p1, t_p2, t_b2 = (best[k] for k in ("loop", "s1", "p1", "p2", "b2"))
    load = "/".join(f"{x:.2f}" for x in os.getloadavg())
    print(f"{n}-trial elevation sweep (linear motor, 0–70°, full rams); best of {args.repeat} "
          f"rounds; {os.cpu_count()} CPUs; load average {load0} before, {load} after")
    print(f"  run_trial loop          {t_loop:6.2f} s  {n / t_loop:6.2f} trials/s")
    print(f"  sweep, 1 worker         {t_s1:6.2f} s  {n / t_s1:6.2f} trials/s  (in process)")
    print(f"  sweep, 1-process pool   {t_p1:6.2f} s  {n / t_p1:6.2f} trials/s")
    print(f"  sweep, 2 workers        {t_p2:6.2f} s  {n / t_p2:6.2f} trials/s  (own pool of 2)")
    print(f"  2 bare processes        {t_b2:6.2f} s  {n / t_b2:6.2f} trials/s  "
          f"(no machinery: this machine's ceiling, {100 * t_loop / (2 * t_b2):.1f} % of 2×)")
    print(f"  parallel efficiency     {100 * t_s1 / (2 * t_p2):5.1f} %  at 2 workers vs 1 worker "
          f"({100 * t_p1 / (2 * t_p2):.1f} % vs the 1-process pool); target ≥ 90 %")
    print(f"  overhead vs the loop    {100 * (t_s1 / t_loop - 1):+5.1f} %  with 1 worker "
          f"({100 * (t_p1 / t_loop - 1):+.1f} % through a 1-process pool); target ≤ 5 %")
    print(f"  direct: machinery time  {1e3 * t_mach:6.1f} ms per {n}-trial sweep = "
          f"{100 * t_mach / t_in:.2f} % of the time in run_trial (in process)")
    print(f"  direct: busy share      {100 * max(busy2):5.1f} %  of 2 workers × wall time spent "
          "in run_trial (the most efficiency the machinery can lose is 100 % − this)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
