"""Speed of a ram: bare mj_step, the coupled trial, the reference solver — one process.

    python bench/bench_core.py [--repeat 10] [--motor linear rotary]

Prints, per motor, the seconds of (a) bare ``mj_step`` of the compiled model
with a constant control (the ram's mean drive), for as many steps as the ram
takes, (a') bare ``mj_step`` replaying the ram's own drive sequence — the same
trajectory, so the same constraint work, as the trial —, (b) the coupled MuJoCo
trial (hydraulics every step, recording, events), (c) the reference (Radau,
rtol 1e-9); and the ratios b/a (target ≤ 1.5), b/a' and b/c.  Best of
``--repeat`` runs each, so a busy machine inflates nothing.
"""

from __future__ import annotations

import argparse
import time

import mujoco

from rammer_mj import build_model, load_config, run_trial


def best(fn, repeat):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), out


def bench(motor: str, repeat: int) -> None:
    cfg = load_config(overrides={"motor": motor})
    result = run_trial(cfg)
    steps = result.summary["steps"]
    model = build_model(cfg)
    data = mujoco.MjData(model)

    i = cfg["rotary.pinion_radius"] if motor == "rotary" else 1.0
    drive = (result["force_ram"] * i).tolist()   # N, or N·m at the rotor
    mean_drive = sum(drive) / len(drive)

    def bare():
        mujoco.mj_resetData(model, data)
        data.ctrl[0] = mean_drive
        step = mujoco.mj_step
        for _ in range(steps):
            step(model, data)

    def replay():
        mujoco.mj_resetData(model, data)
        step, ctrl = mujoco.mj_step, data.ctrl
        for u in drive:
            ctrl[0] = u
            step(model, data)

    # interleaved, best of each: a slow moment of the machine hits all alike
    t_a = t_r = t_b = float("inf")
    for _ in range(repeat):
        t_a = min(t_a, best(bare, 1)[0])
        t_r = min(t_r, best(replay, 1)[0])
        t_b = min(t_b, best(lambda: run_trial(cfg), 1)[0])
    t_c, _ = best(lambda: run_trial(cfg, engine="reference"), max(1, repeat // 3))
    print(f"{motor:7s} steps {steps:6d} (dt {cfg['solver.timestep']:g} s, "
          f"{model.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4 and 'RK4' or 'other'})")
    print(f"  (a) bare mj_step      {t_a:8.4f} s  {t_a / steps * 1e6:6.2f} µs/step "
          f"(constant control {mean_drive:.4g})")
    print(f"  (a') bare, replayed   {t_r:8.4f} s  {t_r / steps * 1e6:6.2f} µs/step "
          "(the ram's own drive sequence)")
    print(f"  (b) coupled trial     {t_b:8.4f} s  {t_b / steps * 1e6:6.2f} µs/step")
    print(f"  (c) reference Radau   {t_c:8.4f} s")
    print(f"  b/a = {t_b / t_a:.3f}   (target ≤ 1.5)")
    print(f"  b/a' = {t_b / t_r:.3f}  (hydraulics and loop over MuJoCo on the same trajectory)")
    print(f"  b/c = {t_b / t_c:.4f}  (the reference is {t_c / t_b:.0f}× slower)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=10)
    ap.add_argument("--motor", nargs="+", default=["linear", "rotary"],
                    choices=["linear", "rotary"])
    args = ap.parse_args()
    print(f"mujoco {mujoco.__version__}")
    for motor in args.motor:
        bench(motor, args.repeat)


if __name__ == "__main__":
    main()
