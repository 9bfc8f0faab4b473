"""Benchmark the studies: the sweep machinery, and Δt = 1e-4 s against solver.timestep = "auto".

    .venv/bin/python bench/bench_sweep.py [--trials 32] [--repeat 3]
                                          [--no-accuracy | --accuracy-only]

Part 1, speed.  A 32-trial elevation sweep (linear motor, 0°…70°, full rams) is
timed, wall clock, in interleaved rounds (best of ``--repeat``), each sweep
writing its results.csv, results.parquet and study.json (no plot), once with
the paper's step (1e-4 s) and once with ``solver.timestep = "auto"``:

- a plain loop of ``run_trial`` calls: the baseline;
- ``sweep(..., workers=1)``: the trials in this process;
- ``sweep(..., workers=2)``: its own pool of 2;
- (1e-4 s only) ``sweep`` through a 1-process pool, and two bare processes each looping
  over half the trials (no sweep machinery): what two cores give on this machine at best.

Figures: trials per second of each, side by side; parallel efficiency at 2 workers
``T(1 worker) / (2 · T(2 workers))`` (target ≥ 90 %); overhead against the loop
``T(sweep, 1 worker) / T(loop) − 1`` (target ≤ 5 %); the speed-up of "auto".

The machine may be shared, so wall-clock ratios between runs carry the noise of
whatever else runs (the load average is printed before and after).  The
*machinery time*, the sweep's wall time less the time spent inside ``run_trial``
(in process), does not.  The *busy share* at 2 workers, the time the workers
spent inside ``run_trial`` over 2 × the sweep's wall time, says how much of the
pool's time the sweep's own machinery leaves idle; it says nothing about
contention, since other jobs slow ``run_trial`` itself and that time counts as
busy (a sweep can be 98 % busy at 85 % efficiency).  Two bare processes looping
over half the trials each show what the machine gave two processes during this
run; under contention that varies from run to run and bounds nothing.

Part 2, accuracy of "auto".  On every validation case (``rammer_mj.validation.CASES``)
the MuJoCo trial at the auto step against the same trial at 1e-4 s (end velocity, time to
ram, peak and steady pressures) and against the independent reference engine
(``engine_errors``: pointwise velocity and pressure errors over the whole ram, the
bounds of the accuracy tests), beside the 1e-4 s trial's own errors.
"""

from __future__ import annotations

import argparse
import multiprocessing
import os
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import rammer_mj
import rammer_mj.simulation as simulation
from rammer_mj.studies import grid, sweep, worker_init
from rammer_mj.studies.trial import run_row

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
    worker_init()
    _busy = busy
    simulation.run_trial = _timed_run_trial


def _loop_part(base: dict, part: list[dict]) -> int:
    for t in part:
        run_row(base, t)
    return len(part)


def _cases(n: int, step):
    """The ways of running the sweep at ``step``, and what the direct measures need."""
    cfg = rammer_mj.load_config(overrides={"solver.timestep": step, "control.mode": "ram"})
    g = {"mechanics.elevation_deg": [round(70.0 * i / (n - 1), 6) for i in range(n)]}
    trials = grid(g)
    base = dict(cfg)
    opts = {"plot": False, "progress": False}

    def loop():
        for t in trials:
            run_row(base, t)          # what a worker does: resolve "auto", run, pick the row

    def run_sweep(**kw):
        with tempfile.TemporaryDirectory() as tmp:
            sweep(cfg, g, out=Path(tmp) / "s", **opts, **kw)

    def pool1():
        with ProcessPoolExecutor(1, initializer=worker_init) as ex:
            run_sweep(executor=ex)

    def bare2():
        with ProcessPoolExecutor(2) as ex:
            list(ex.map(_loop_part, [base] * 2, [trials[0::2], trials[1::2]]))

    cases = {"loop": loop, "s1": lambda: run_sweep(workers=1),
             "p2": lambda: run_sweep(workers=2)}
    if step != "auto":
        cases.update({"p1": pool1, "b2": bare2})
    return cfg, run_sweep, cases


def speed(n: int, repeat: int) -> tuple[dict[str, float], dict[str, float]]:
    """Best-of-``repeat`` wall times at 1e-4 s and at "auto", interleaved round by round
    (a burst of outside load hits both steps and every case alike)."""
    global _busy
    setups = {step: _cases(n, step) for step in (1e-4, "auto")}
    best = {step: dict.fromkeys(cases, float("inf")) for step, (_, _, cases) in setups.items()}
    for _, run_sweep, cases in setups.values():
        cases["loop"]()
        run_sweep(workers=1)  # warm the caches (model XML, pyarrow import)
    machinery = {step: [] for step in setups}
    busy2 = {step: [] for step in setups}
    for _ in range(repeat):
        for step, (_, _, cases) in setups.items():
            for name, fn in cases.items():
                t0 = time.perf_counter()
                fn()
                best[step][name] = min(best[step][name], time.perf_counter() - t0)
        # Direct measures: time inside run_trial against the sweep's wall time.
        for step, (_, run_sweep, _) in setups.items():
            _busy = multiprocessing.Value("d", 0.0)
            simulation.run_trial = _timed_run_trial
            t0 = time.perf_counter()
            run_sweep(workers=1)
            wall = time.perf_counter() - t0
            simulation.run_trial = _run_trial
            machinery[step].append((wall - _busy.value, _busy.value))
            shared = multiprocessing.Value("d", 0.0)
            with ProcessPoolExecutor(2, initializer=_init_timed, initargs=(shared,)) as ex:
                t0 = time.perf_counter()
                run_sweep(executor=ex)
                wall = time.perf_counter() - t0
            busy2[step].append(shared.value / (2 * wall))
    for step, (cfg, _, _) in setups.items():
        best[step]["machinery"], best[step]["inside"] = min(machinery[step])
        best[step]["busy2"] = max(busy2[step])
        best[step]["dt"] = rammer_mj.resolve_timestep(cfg)["solver.timestep"]
    return best[1e-4], best["auto"]


def accuracy() -> None:
    from rammer_mj.validation import CASES, engine_errors

    keys = ("v_shell_end", "t_ram", "p1_max", "p2_max", "p1_mean_steady", "q_supply_mean")
    print("\nAccuracy of \"auto\" on the validation cases: against the 1e-4 s trial (largest "
          "relative difference\nof the summary figures above), and against the reference engine "
          "(max pointwise |Δv_shell| / peak v,\n|Δp| / peak p, |Δt_ram|; bounds 1 %, 2 %, 2 ms), "
          "auto | 1e-4 s:")
    print(f"  {'case':32s} {'auto Δt':>8s}  {'vs 1e-4':>9s}  {'Δv_shell':>17s}  {'Δp':>17s}  "
          f"{'Δt_ram [ms]':>15s}")
    worst = {"vs": 0.0, "v": 0.0, "p": 0.0, "t": 0.0}
    for name, over in CASES.items():
        fine = rammer_mj.load_config(overrides={**over, "control.mode": "ram"})
        auto = fine.replace({"solver.timestep": "auto"})
        a, f = rammer_mj.run_trial(auto), rammer_mj.run_trial(fine)
        ea = engine_errors(a, rammer_mj.run_trial(auto, engine="reference"))
        ef = engine_errors(f, rammer_mj.run_trial(fine, engine="reference"))
        vs = max(abs(a.summary[k] / f.summary[k] - 1) for k in keys
                 if a.summary[k] is not None and f.summary[k])
        worst = {"vs": max(worst["vs"], vs), "v": max(worst["v"], ea["v_shell"]),
                 "p": max(worst["p"], ea["p"]), "t": max(worst["t"], ea.get("t_ram", 0.0))}
        print(f"  {name:32s} {a.config['solver.timestep'] * 1e3:6.3f}ms  {vs:9.3%}  "
              f"{ea['v_shell']:7.3%} | {ef['v_shell']:7.3%}  {ea['p']:7.3%} | {ef['p']:7.3%}  "
              f"{ea.get('t_ram', 0) * 1e3:6.4f} | {ef.get('t_ram', 0) * 1e3:6.4f}", flush=True)
    print(f"  worst: {worst['vs']:.3%} against 1e-4 s; against the reference "
          f"{worst['v']:.3%} of peak v, {worst['p']:.3%} of peak p, {worst['t'] * 1e3:.4f} ms")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=32)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--no-accuracy", action="store_true", help="skip part 2")
    ap.add_argument("--accuracy-only", action="store_true", help="part 2 only")
    args = ap.parse_args(argv)
    if args.accuracy_only:
        accuracy()
        return 0
    n = args.trials
    load0 = "/".join(f"{x:.2f}" for x in os.getloadavg())
    fine, auto = speed(n, args.repeat)
    load = "/".join(f"{x:.2f}" for x in os.getloadavg())
    print(f"{n}-trial elevation sweep (linear motor, 0–70°, full rams); best of {args.repeat} "
          f"rounds; {os.cpu_count()} CPUs; load average {load0} before, {load} after")
    auto_head = f"auto, Δt = {auto['dt'] * 1e3:g} ms"
    print(f"  {'':24s} {'Δt = 1e-4 s':>24s}   {auto_head:>24s}")

    def row(label: str, key: str) -> None:
        cells = []
        for b in (fine, auto):
            cells.append(f"{b[key]:6.2f} s {n / b[key]:6.2f} trials/s" if key in b
                         else f"{'—':>24s}")
        print(f"  {label:24s} {cells[0]:>24s}   {cells[1]:>24s}")

    row("run_trial loop", "loop")
    row("sweep, 1 worker", "s1")
    row("sweep, 1-process pool", "p1")
    row("sweep, 2 workers", "p2")
    row("2 bare processes", "b2")
    figures = (
        ("parallel efficiency", lambda b: f"{100 * b['s1'] / (2 * b['p2']):5.1f} %"),
        ("overhead vs the loop", lambda b: f"{100 * (b['s1'] / b['loop'] - 1):+5.1f} %"),
        ("machinery per sweep", lambda b: f"{1e3 * b['machinery']:6.1f} ms = "
                                          f"{100 * b['machinery'] / b['inside']:.2f} %"),
        ("busy share, 2 workers", lambda b: f"{100 * b['busy2']:5.1f} %"),
    )
    for label, fn in figures:
        print(f"  {label:24s} {fn(fine):>24s}   {fn(auto):>24s}")
    print(f"  auto is {fine['p2'] / auto['p2']:.2f}× faster at 2 workers "
          f"({fine['s1'] / auto['s1']:.2f}× in one process); targets: efficiency ≥ 90 %, "
          "overhead ≤ 5 %")
    if "b2" in fine:
        print(f"  (2 bare processes reached {100 * fine['loop'] / (2 * fine['b2']):.1f} % of 2× "
              "in this run: what the machine gave two processes meanwhile, not a ceiling; "
              "busy share is the pool's own idle time, not contention)")
    if not args.no_accuracy:
        accuracy()
    return 0


if __name__ == "__main__":
    from _machine import machine_load

    with machine_load():
        raise SystemExit(main())
