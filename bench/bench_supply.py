"""The §8 pump supply's cost per step: bare mj_step, the trial on eq. 15, the trial on the pump.

    python bench/bench_supply.py [--repeat 10] [--motor linear rotary] [--mode ram]

All three interleaved in the same rounds, best of ``--repeat`` each, so a busy
machine slows them alike; the ratios are of one run.  (a) bare ``mj_step`` of the
compiled model at the pump trial's mean drive, as many steps as the pump trial
takes; (b) the coupled trial with ``source.kind = "pressure"``; (c) with
``source.kind = "pump"``.  Prints µs a step and b/a, c/a, c/b.
"""

from __future__ import annotations

import argparse
import time

import mujoco

from rammer_mj import build_model, load_config, run_trial


def _timed(fn) -> float:
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def bench(motor: str, mode: str, repeat: int) -> None:
    over = {"motor": motor, "control.mode": mode}
    cfg_p = load_config(overrides=over)
    cfg_s = load_config(overrides={**over, "source.kind": "pump"})
    n_p = run_trial(cfg_p).summary["steps"]
    r_s = run_trial(cfg_s)
    n_s = r_s.summary["steps"]
    i = cfg_s["rotary.pinion_radius"] if motor == "rotary" else 1.0
    u = float((r_s["force_ram"] * i).mean())
    model = build_model(cfg_s)
    data = mujoco.MjData(model)

    def bare():
        mujoco.mj_resetData(model, data)
        data.ctrl[0] = u
        step = mujoco.mj_step
        for _ in range(n_s):
            step(model, data)

    t_a = t_b = t_c = float("inf")
    for _ in range(repeat):
        t_a = min(t_a, _timed(bare) / n_s)
        t_b = min(t_b, _timed(lambda: run_trial(cfg_p)) / n_p)
        t_c = min(t_c, _timed(lambda: run_trial(cfg_s)) / n_s)
    print(f"{motor:7s} {mode:5s} steps {n_p} (pressure) / {n_s} (pump), dt "
          f"{cfg_s['solver.timestep']:g} s")
    print(f"  (a) bare mj_step       {t_a * 1e6:7.2f} µs/step")
    print(f"  (b) trial, eq. 15      {t_b * 1e6:7.2f} µs/step   b/a = {t_b / t_a:.3f}")
    print(f"  (c) trial, pump        {t_c * 1e6:7.2f} µs/step   c/a = {t_c / t_a:.3f}   "
          f"c/b = {t_c / t_b:.3f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=10)
    ap.add_argument("--motor", nargs="+", default=["linear", "rotary"],
                    choices=["linear", "rotary"])
    ap.add_argument("--mode", nargs="+", default=["ram"], choices=["ram", "cycle"])
    args = ap.parse_args()
    print(f"mujoco {mujoco.__version__}")
    for motor in args.motor:
        for mode in args.mode:
            bench(motor, mode, args.repeat)


if __name__ == "__main__":
    from _machine import machine_load

    with machine_load():
        main()
