"""Benchmark of `rammer-mj inspect` on the example data set (examples/inspection).

    .venv/bin/python bench/bench_inspect.py [--seeds 10] [--workers N] [--skip-coverage]
                                               [--skip-step]

1. Wall time of the example inspection (an off-load and a ram run, 8 fitted parameters, the
   verdict at 7 elevations × 33 trials), on N workers, and its fitted-vs-true table.
2. Interval coverage: the same gun measured with other noise seeds; the share of fitted
   parameters whose true value lies inside the reported 95 % interval (with its Wilson interval).
3. The time step: the example fitted at the paper's 1e-4 s and at the fit's own step; the change
   of every fitted parameter, in % and in units of its standard deviation (≪ 1: the step's
   error is well below the measurement noise).
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
import time
import tomllib
from pathlib import Path

import numpy as np

import rammer_mj
from rammer_mj.inspection import load_sensors, measure, measured_csv
from rammer_mj.inspection.parallel import default_workers

ROOT = Path(__file__).resolve().parent.parent
EXAMPLE = ROOT / "examples" / "inspection"


def _truth() -> dict[str, float]:
    cfg = rammer_mj.load_config(EXAMPLE / "truth.toml")
    return {k: cfg[k] for k in cfg.given if isinstance(cfg[k], float)}


def _spec(**fit) -> dict:
    spec = tomllib.loads((EXAMPLE / "inspection.toml").read_text())
    spec["fit"] = {**spec.get("fit", {}), **fit}
    return spec


def _data(folder: Path, seed: int) -> None:
    """The example's two runs measured with noise seed ``seed`` (as make_data.py, other seed)."""
    truth = rammer_mj.load_config(EXAMPLE / "truth.toml")
    sensors = load_sensors(EXAMPLE / "sensors.toml")
    (folder / "sensors.toml").write_text((EXAMPLE / "sensors.toml").read_text())
    for name, offload, elevation in (("offload", True, 0.0), ("ram", False, 20.0)):
        cfg = truth.replace({"mechanics.elevation_deg": elevation, "solver.timestep": 1e-4})
        r = rammer_mj.run_trial(cfg, offload=offload)
        (folder / f"{name}.csv").write_text(measured_csv(measure(r.series, sensors, seed),
                                                         sensors))


def wall_time(workers: int) -> dict:
    t0 = time.perf_counter()
    doc = rammer_mj.inspect(EXAMPLE / "inspection.toml", workers=workers)
    wall = time.perf_counter() - t0
    truth = _truth()
    print(f"1. example inspection: {wall:.1f} s wall on {workers} worker(s) "
          f"(fit {doc['timing_s']['fit']:.1f} s, {doc['fit']['evaluations']} evaluations + "
          f"{doc['fit']['jacobians']} Jacobians; verdict {doc['timing_s']['verdict']:.1f} s, "
          f"{len(doc['verdict']['elevations'])} elevations × "
          f"{doc['verdict']['samples'] + 1} trials); step {doc['fit']['timestep_s'] * 1e3:.3g} ms, "
          f"s² = {doc['fit']['residual_scale']:.3f}, status {doc['status']}")
    print(f"   {'parameter':30s} {'true':>11s} {'stage 1':>11s} {'fitted':>11s} "
          f"{'95 % interval':>25s} {'error':>8s}  inside")
    for key, p in doc["parameters"].items():
        tv = truth[key]
        lo, hi = p["ci95"]
        s1 = "—" if p["stage1"] is None else f"{p['stage1']:.4g}"
        print(f"   {key:30s} {tv:11.4g} {s1:>11s} {p['value']:11.5g} "
              f"[{lo:10.5g}, {hi:10.5g}] {100 * (p['value'] / tv - 1):+7.2f} %  "
              f"{'yes' if lo <= tv <= hi else 'NO'}")
    return doc


def coverage(seeds: int, workers: int) -> None:
    from scipy.stats import binomtest

    truth = _truth()
    inside: dict[str, int] = {}
    n = 0
    t0 = time.perf_counter()
    for seed in range(1, seeds + 1):
        with tempfile.TemporaryDirectory() as tmp:
            folder = Path(tmp)
            _data(folder, seed)
            spec = _spec()
            spec["verdict"] = {"elevations": []}
            doc = rammer_mj.inspect(spec, base_dir=folder, workers=workers)
        n += 1
        miss = []
        for key, p in doc["parameters"].items():
            lo, hi = p["ci95"]
            ok = lo <= truth[key] <= hi
            inside[key] = inside.get(key, 0) + int(ok)
            if not ok:
                miss.append(key)
        print(f"   seed {seed:3d}: s² = {doc['fit']['residual_scale']:.3f}, outside: "
              f"{', '.join(miss) or 'none'}", flush=True)
    k, total = sum(inside.values()), n * len(inside)
    ci = binomtest(k, total).proportion_ci(method="wilson")
    print(f"2. coverage of the 95 % intervals over {n} seeds: {k} of {total} = "
          f"{100 * k / total:.1f} % (Wilson 95 % CI {100 * ci.low:.1f}–{100 * ci.high:.1f} %) "
          f"in {time.perf_counter() - t0:.0f} s")
    print("   per parameter: " + ", ".join(f"{key.split('.')[-1]} {v}/{n}"
                                          for key, v in inside.items()))


def step(workers: int) -> None:
    fine = rammer_mj.inspect(_spec(timestep=1e-4) | {"verdict": {"elevations": []}},
                             base_dir=EXAMPLE, workers=workers)
    own = rammer_mj.inspect(_spec() | {"verdict": {"elevations": []}}, base_dir=EXAMPLE,
                            workers=workers)
    print(f"3. the fit at 1e-4 s ({fine['fit']['wall_s']:.1f} s) against its own step "
          f"{own['fit']['timestep_s'] * 1e3:.3g} ms ({own['fit']['wall_s']:.1f} s):")
    worst = 0.0
    for key, p in own["parameters"].items():
        q = fine["parameters"][key]
        lo, hi = p["ci95"]
        sd = (math.log(hi / lo) if p["scale"] == "log" else hi - lo) / (2 * 1.959964)
        d = math.log(p["value"] / q["value"]) if p["scale"] == "log" else p["value"] - q["value"]
        worst = max(worst, abs(d) / sd)
        print(f"   {key:30s} {q['value']:11.6g} -> {p['value']:11.6g}: "
              f"{100 * (p['value'] / q['value'] - 1):+.4f} %, {d / sd:+.3f} σ")
    print(f"   largest change {worst:.3f} σ; s² {fine['fit']['residual_scale']:.4f} at 1e-4 s, "
          f"{own['fit']['residual_scale']:.4f} at the fit's step")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--workers", type=int, default=default_workers())
    ap.add_argument("--skip-coverage", action="store_true")
    ap.add_argument("--skip-step", action="store_true")
    args = ap.parse_args(argv)
    np.set_printoptions(precision=4)
    wall_time(args.workers)
    if not args.skip_coverage:
        coverage(args.seeds, args.workers)
    if not args.skip_step:
        step(args.workers)
    return 0


if __name__ == "__main__":
    from _machine import machine_load

    with machine_load():
        sys.exit(main())
