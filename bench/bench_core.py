"""Speed of a trial: bare mj_step, the coupled trial, the reference solver — one process.

    python bench/bench_core.py [--repeat 10] [--motor linear rotary] [--mode ram cycle]
                               [--source pressure pump]

Prints, per motor and control.mode, the seconds of (a) bare ``mj_step`` of the
compiled model with a constant control (the trial's mean drive), for as many
steps as the trial takes, (a') bare ``mj_step`` replaying the trial's own drive
sequence (and, in a cycle, the band's per-step frictionloss and bias) — the same
trajectory, so the same constraint work, as the trial —, (b) the coupled MuJoCo
trial (hydraulics every step, recording, events, control), (c) the reference
(Radau, rtol 1e-9; ram mode only); and the ratios b/a (target ≤ 1.5 for the ram),
b/a' and b/c.  Best of ``--repeat`` runs each, interleaved, so a busy machine
inflates nothing.  ``--source pump`` runs the same with the §8 supply node
(``source.kind = "pump"``), so the pump's cost is b/a with the pump on against off.
"""

from __future__ import annotations

import argparse
import time

import mujoco
import numpy as np

from rammer_mj import build_model, load_config, run_trial
from rammer_mj.model import Handles


def best(fn, repeat):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), out


def _band_sequence(cfg, result, model, shell_dof):
    """The shell joint's frictionloss and applied force at each step of a trial."""
    n = result.summary["steps"]
    f0 = float(model.dof_frictionloss[shell_dof])
    fl, bias = np.full(n, f0), np.zeros(n)
    k_e, eta = cfg["seating.engraving_stiffness"], cfg["seating.retention_ratio"]
    steps, sp = result.extra["band_steps"]
    push = k_e * sp
    hold = eta * push
    fl[steps], bias[steps] = f0 + 0.5 * (push + hold), -0.5 * (push - hold)
    return fl.tolist(), bias.tolist()


def bench(motor: str, mode: str, repeat: int, source: str = "pressure") -> None:
    cfg = load_config(overrides={"motor": motor, "control.mode": mode, "source.kind": source})
    result = run_trial(cfg)
    steps = result.summary["steps"]
    model = build_model(cfg)
    data = mujoco.MjData(model)
    shell = Handles(model).shell_dof

    i = cfg["rotary.pinion_radius"] if motor == "rotary" else 1.0
    drive = (result["force_ram"] * i).tolist()   # N, or N·m at the rotor
    mean_drive = sum(drive) / len(drive)
    fl, bias = _band_sequence(cfg, result, model, shell)
    f0 = fl[0]

    def bare():
        mujoco.mj_resetData(model, data)
        model.dof_frictionloss[shell] = f0
        data.ctrl[0] = mean_drive
        step = mujoco.mj_step
        for _ in range(steps):
            step(model, data)

    band = any(f != f0 for f in fl) or any(bias)

    def replay():
        mujoco.mj_resetData(model, data)
        model.dof_frictionloss[shell] = f0
        step, ctrl, friction, applied = mujoco.mj_step, data.ctrl, model.dof_frictionloss, \
            data.qfrc_applied
        if not band:     # a ram: the drive alone (writing constant band settings would only
            for u in drive:          # add Python work that the trial does not do)
                ctrl[0] = u
                step(model, data)
            return
        for u, f, b in zip(drive, fl, bias, strict=True):
            ctrl[0] = u
            friction[shell] = f
            applied[shell] = b
            step(model, data)

    # interleaved, best of each: a slow moment of the machine hits all alike
    t_a = t_r = t_b = float("inf")
    for _ in range(repeat):
        t_a = min(t_a, best(bare, 1)[0])
        t_r = min(t_r, best(replay, 1)[0])
        t_b = min(t_b, best(lambda: run_trial(cfg), 1)[0])
    s = result.summary
    print(f"{motor:7s} {mode:5s} {source:8s} steps {steps:6d} (dt {cfg['solver.timestep']:g} s, "
          f"{model.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4 and 'RK4' or 'other'}; "
          f"{s['reason']}, t_end {s['t_end']:.3f} s)")
    print(f"  (a) bare mj_step      {t_a:8.4f} s  {t_a / steps * 1e6:6.2f} µs/step "
          f"(constant control {mean_drive:.4g})")
    print(f"  (a') bare, replayed   {t_r:8.4f} s  {t_r / steps * 1e6:6.2f} µs/step "
          "(the trial's own drive and band sequence)")
    print(f"  (b) coupled trial     {t_b:8.4f} s  {t_b / steps * 1e6:6.2f} µs/step")
    print(f"  b/a = {t_b / t_a:.3f}   (target ≤ 1.5 for the ram)")
    print(f"  b/a' = {t_b / t_r:.3f}  (hydraulics, control and loop over MuJoCo on the same "
          "trajectory)")
    if mode == "ram":
        t_c, _ = best(lambda: run_trial(cfg, engine="reference"), max(1, repeat // 3))
        print(f"  (c) reference Radau   {t_c:8.4f} s")
        print(f"  b/c = {t_b / t_c:.4f}  (the reference is {t_c / t_b:.0f}× slower)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=10)
    ap.add_argument("--motor", nargs="+", default=["linear", "rotary"],
                    choices=["linear", "rotary"])
    ap.add_argument("--mode", nargs="+", default=["ram", "cycle"], choices=["ram", "cycle"])
    ap.add_argument("--source", nargs="+", default=["pressure"], choices=["pressure", "pump"],
                    help="source.kind: eq. 15, or the §8 pump supply node")
    args = ap.parse_args()
    print(f"mujoco {mujoco.__version__}")
    for motor in args.motor:
        for mode in args.mode:
            for source in args.source:
                bench(motor, mode, args.repeat, source)


if __name__ == "__main__":
    from _machine import machine_load

    with machine_load():
        main()
