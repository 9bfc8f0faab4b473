"""Benchmark rammer-mj optimize: designs per second, and parallel efficiency on 2 workers.

    .venv/bin/python bench/bench_optimize.py [--repeat 2] [--cases 4] [--popsize 4]

One optimisation (2 design variables — supply pressure and linkage stiffness —
over ``--cases`` elevations, whole cycles, solver.timestep = "auto"; DE with
``--popsize`` × 2 designs a generation, 2 generations, no polish, no
robustness) is run in a fresh folder with ``workers=1`` (the trials in this
process) and ``workers=2`` (a pool of 2), in interleaved rounds, best of
``--repeat``.  Both runs evaluate exactly the same designs (same seed), which
the script checks.

Figures: designs/s and trials/s of each; parallel efficiency
``T(1 worker) / (2 · T(2 workers))`` (target ≥ 85 %); the busy share at 2
workers, the CPU time the two workers spent over 2 × the wall time (what is
lost to the generations' barriers and the parent's own work, and to whatever
else the shared machine runs); and the CPU ratio, the serial run's CPU time
over the pooled run's (workers and parent): the work the pool adds, which the
machine's load does not change.  The load average is printed before and after:
on a busy machine the wall-clock ratio carries its noise.  So before each run a
2 s spin measures the capacity the machine gives one process (C1) and two (C2,
CPU seconds per second in all): the calibrated efficiency ``(T1/T2)·C1/C2`` is
the speed-up over what two processes could get at that moment (on a quiet
2-core machine C2 = 2·C1 and it is the plain efficiency).
"""

from __future__ import annotations

import argparse
import os
import resource
import tempfile
import time
from pathlib import Path

from rammer_mj.optimize import optimize, problem_from_dict


def _problem(cases: int, popsize: int):
    return problem_from_dict({
        "set": {"solver.timestep": "auto"},
        "variables": {"source.pressure_mean": [2.5e6, 5.0e6],
                      "mechanics.linkage_stiffness": [1.0e5, 4.0e5]},
        "cases": {"mechanics.elevation_deg": [round(75.0 * i / max(cases - 1, 1), 3)
                                              for i in range(cases)]},
        "constraints": [{"key": "outcome", "equals": "seated"},
                        {"key": "v_shell_end", "table1": True, "margin": 0.5}],
        "objective": {"minimize": "cycle_time"},
        "optimizer": {"seed": 4, "popsize": popsize, "maxiter": 2, "polish": False},
        "robustness": {"samples": 0},
    }, "bench")


def _spin(seconds: float) -> float:
    t0, w0 = time.process_time(), time.perf_counter()
    while time.perf_counter() - w0 < seconds:
        pass
    return (time.process_time() - t0) / seconds


def _capacity(seconds: float = 2.0) -> tuple[float, float]:
    """(CPU/s one spinning process gets, CPU/s two get together), now."""
    from concurrent.futures import ProcessPoolExecutor

    one = _spin(seconds)
    with ProcessPoolExecutor(2) as ex:
        two = sum(ex.map(_spin, [seconds, seconds]))
    return one, two


def _children_cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def _one(workers: int, cases: int, popsize: int) -> tuple[float, float, float, object]:
    """(wall, the workers' CPU, the whole run's CPU, (result, designs.csv))."""
    with tempfile.TemporaryDirectory() as d:
        c0, p0 = _children_cpu(), time.process_time()
        t0 = time.perf_counter()
        res = optimize(_problem(cases, popsize), Path(d) / "o", workers=workers, plot=False)
        wall = time.perf_counter() - t0
        kids, own = _children_cpu() - c0, time.process_time() - p0
        cpu = kids if workers > 1 else own
        designs = (Path(d) / "o" / "designs.csv").read_bytes()
    return wall, cpu, kids + own, (res, designs)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--cases", type=int, default=4)
    ap.add_argument("--popsize", type=int, default=4)
    args = ap.parse_args()
    print(f"load average before: {' '.join(f'{x:.2f}' for x in os.getloadavg())} "
          f"({os.cpu_count()} CPUs)")
    best = {1: None, 2: None}
    cpu = {1: 0.0, 2: 0.0}
    total = {1: 0.0, 2: 0.0}
    cal = []
    out = {}
    for r in range(args.repeat):
        walls = {}
        caps = {}
        for w in (1, 2):
            caps[w] = _capacity()
            wall, c, tot, (res, designs) = _one(w, args.cases, args.popsize)
            walls[w] = wall
            print(f"  round {r + 1}, {w} worker{'s' if w > 1 else ''}: {wall:.1f} s wall, "
                  f"{tot:.1f} s CPU, {res.counts['designs']} designs, "
                  f"{res.counts['trials_computed']} trials")
            if best[w] is None or wall < best[w]:
                best[w], cpu[w], total[w] = wall, c, tot
            out[w] = (res, designs)
        c1 = caps[1][0]
        c2 = caps[2][1]
        cal.append(walls[1] / walls[2] * c1 / c2)
        print(f"  round {r + 1}: capacity C1 = {c1:.2f}, C2 = {c2:.2f} CPU/s; speed-up "
              f"{walls[1] / walls[2]:.2f}; calibrated efficiency {100 * cal[-1]:.0f} %")
    (r1, d1), (_, d2) = out[1], out[2]
    assert d1 == d2, "workers=1 and workers=2 evaluated different designs"
    n_d, n_t = r1.counts["designs"], r1.counts["trials_computed"]
    t1, t2 = best[1], best[2]
    print(f"same designs.csv with 1 and 2 workers: {n_d} designs, {n_t} trials "
          f"({args.cases} cases, DE population {args.popsize}×2)")
    print(f"1 worker : {t1:6.1f} s  {n_d / t1:5.2f} designs/s  {n_t / t1:5.2f} trials/s")
    print(f"2 workers: {t2:6.1f} s  {n_d / t2:5.2f} designs/s  {n_t / t2:5.2f} trials/s")
    print(f"parallel efficiency T1/(2·T2) = {100 * t1 / (2 * t2):.0f} % (target ≥ 85 %)")
    print(f"busy share at 2 workers (worker CPU / (2·wall)) = {100 * cpu[2] / (2 * t2):.0f} %; "
          f"serial run's CPU / wall = {100 * cpu[1] / t1:.0f} %")
    print(f"CPU ratio serial / pooled (workers + parent) = {100 * total[1] / total[2]:.0f} %; "
          f"CPU per trial {total[1] / n_t:.3f} s")
    print("calibrated efficiency (T1/T2)·C1/C2 per round: "
          + ", ".join(f"{100 * c:.0f} %" for c in cal))
    print(f"load average after: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    from _machine import machine_load

    with machine_load():
        main()
