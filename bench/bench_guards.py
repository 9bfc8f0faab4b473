"""The runtime guards' figures (issue 9): their cost, the energy balance, the bounded RSS,
and the step check against the measured onset of instability.  One process; prints tables.

    python bench/bench_guards.py cost [--repeat 5]     # per-step time, guards on vs off
    python bench/bench_guards.py balance               # residuals on the validation cases
    python bench/bench_guards.py rss [--steps 1000000] # peak RSS of a long trial, real bound
    python bench/bench_guards.py onset                 # check 5 against halving the step

``cost`` runs each trial with the guards on and with a stand-in that only records (the
lists the trial kept before the guards, no checks), interleaved, best of ``--repeat``:
the ratio is what the guards cost a step.  ``onset`` runs each configuration at 10 ms,
5 ms, … until the trial is right (no guard stops it and it is within 20 % of peak of a
run at an eighth of the check's step everywhere), and prints the check's limit beside
the last step that was wrong.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time

import numpy as np

import rammer_mj.guards as guards
import rammer_mj.simulation as sim_mod
from rammer_mj import load_config, step_limits
from rammer_mj.guards import GuardError, TrialGuard
from rammer_mj.validation import CASES, CYCLE_CASES


class _RecordOnly(TrialGuard):
    """What the trial did before the guards: keep every row in the lists, check nothing."""

    def take(self, rec_q, rec_v, rec_h, n0, data, ctl=None):
        pass

    def finish(self, rec_q, rec_v, rec_h, n0, data, q_end, v_end, p_end, n_end, ctl=None):
        idx = np.arange(len(rec_q))   # take() kept them all, from step 0
        return idx, np.asarray(rec_q), np.asarray(rec_v), np.asarray(rec_h).reshape(-1, 4)


class _Timed(TrialGuard):
    """The guards, with the time spent in their checks counted (not the lists' conversion
    to arrays, which the trial paid at its end before the guards)."""

    spent = 0.0

    def _check(self, *a, **k):
        t0 = time.perf_counter()
        try:
            return super()._check(*a, **k)
        finally:
            _Timed.spent += time.perf_counter() - t0

    def _check_mujoco(self, *a, **k):
        t0 = time.perf_counter()
        try:
            return super()._check_mujoco(*a, **k)
        finally:
            _Timed.spent += time.perf_counter() - t0


def cost(repeat: int) -> None:
    print(f"{'trial':16s} {'steps':>7s} {'off µs/step':>12s} {'on µs/step':>11s} {'on/off':>7s} "
          f"{'checks µs/step':>15s} {'share':>6s}")
    ratios, shares = [], []
    for motor in ("linear", "rotary"):
        for mode in ("ram", "cycle"):
            cfg = load_config(overrides={"motor": motor, "control.mode": mode})
            best = {"on": np.inf, "off": np.inf}
            steps, share, inside = 0, np.inf, np.inf
            for _ in range(repeat):
                for which, cls in (("off", _RecordOnly), ("on", _Timed)):
                    sim_mod.TrialGuard = cls
                    _Timed.spent = 0.0
                    t0 = time.perf_counter()
                    r = sim_mod.Simulation(cfg).run()
                    wall = time.perf_counter() - t0
                    best[which] = min(best[which], wall)
                    steps = r.summary["steps"]
                    if which == "on":
                        share = min(share, _Timed.spent / wall)
                        inside = min(inside, _Timed.spent / steps)
            sim_mod.TrialGuard = TrialGuard
            ratio = best["on"] / best["off"]
            ratios.append(ratio)
            shares.append(share)
            print(f"{motor + ' ' + mode:16s} {steps:7d} {best['off'] / steps * 1e6:12.2f} "
                  f"{best['on'] / steps * 1e6:11.2f} {ratio:7.3f} {inside * 1e6:15.2f} "
                  f"{share:6.1%}")
    print(f"time in the checks: at most {max(shares):.1%} of a trial; on/off "
          f"{min(ratios):.3f}–{max(ratios):.3f} (best of {repeat}, interleaved; on a busy "
          "machine the ratio is noisy, the share inside is not)")


def balance() -> None:
    print(f"{'case':34s} {'E_src J':>9s} {'hydraulic':>10s} {'mechanical':>11s}  (of E_src)")
    worst_h = worst_made = worst_m = 0.0
    for name, over in {**CASES, **CYCLE_CASES}.items():
        cfg = sim_mod.resolve_timestep(load_config(overrides=over))
        s = sim_mod.Simulation(cfg)
        s.run()
        r_h, r_m = s.guard.residuals()
        E = s.guard.tot["src"]
        worst_h, worst_m = max(worst_h, abs(r_h) / E), max(worst_m, r_m / E)
        worst_made = min(worst_made, r_m / E)
        print(f"{name:34s} {E:9.1f} {r_h / E:+10.2e} {r_m / E:+11.2e}")
    print(f"worst: hydraulic |r| {worst_h:.2e}, mechanical made {-worst_made:.2e}, mechanical "
          f"lost (stops) {worst_m:.2e}; tolerances {guards.TOL_HYDRAULIC:.0%} / "
          f"{guards.TOL_MECHANICAL:.0%}")


_RSS = """
import json, resource, sys
from rammer_mj import load_config, run_trial
n = int(sys.argv[1])
dt = 6.0 / n
cfg = load_config(overrides={"solver.timestep": float(f"{dt:.3g}"), "solver.duration": 6.0})
r = run_trial(cfg)
print(json.dumps({"rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
                  "steps": r.summary["steps"], "rows": len(r["t"]),
                  "every": r.summary["record_every"]}))
"""


def rss(steps: int) -> None:
    for n in (50_000, steps):
        p = subprocess.run([sys.executable, "-c", _RSS, str(n)], capture_output=True, text=True)
        out = json.loads(p.stdout.strip().splitlines()[-1])
        print(f"cycle at {6.0 / n * 1e6:.3g} µs: {out['steps']:,} steps, {out['rows']:,} rows "
              f"kept (every {out['every']}), peak RSS {out['rss_mb']:.0f} MB "
              f"(MAX_ROWS {guards.MAX_ROWS:,})")


ONSET = {
    "linear default": {},
    "linear piston 0.20 m": {"linear.piston_diameter": 0.20},
    "linear piston 0.30 m": {"linear.piston_diameter": 0.30},
    "linear piston 0.35 m": {"linear.piston_diameter": 0.35},
    "linear C02 2e-13": {"linear.C02": 2e-13},
    "linear rammer 1 kg": {"mechanics.rammer_mass": 1.0},
    "rotary default": {"motor": "rotary"},
    "rotary V_G 0.002": {"motor": "rotary", "rotary.displacement": 0.002},
    "rotary V_G 0.0044": {"motor": "rotary", "rotary.displacement": 0.0044},
    "rotary V_G 0.011": {"motor": "rotary", "rotary.displacement": 0.011},
    "rotary rotor 1e-6": {"motor": "rotary", "rotary.rotor_inertia": 1e-6},
    "rotary rotor 1e-10": {"motor": "rotary", "rotary.rotor_inertia": 1e-10},
    "rotary V_G 0.0044 at 60°": {"motor": "rotary", "rotary.displacement": 0.0044,
                                 "mechanics.elevation_deg": 60.0},
}


def _run(over, dt, duration=0.3):
    cfg = load_config(overrides={**over, "control.mode": "ram", "solver.timestep": dt,
                                 "solver.duration": duration})
    try:
        return sim_mod.Simulation(cfg).run()
    except GuardError:
        return None


def _wrong(r, ref) -> bool:
    if r is None:
        return True
    for col, floor in (("p1", 1e5), ("p2", 1e5), ("v_rammer", 0.05), ("v_shell", 0.05)):
        y_ref = np.interp(r["t"], ref["t"], ref[col])
        if np.abs(r[col] - y_ref).max() > 0.2 * max(np.abs(ref[col]).max(), floor):
            return True
    return False


START = 1e-2   # s: the largest step solver.timestep takes


def onset() -> None:
    sim_mod.check_timestep = step_limits           # let every step run
    guards.MESH_SLACK = float("inf")               # the light rotor: its stability only
    print(f"{'configuration':28s} {'check ms':>9s} {'binding':>8s} {'onset ms':>9s} "
          f"{'onset/check':>11s} {'at the check':>13s}")
    ratios = []
    for name, over in ONSET.items():
        lim = step_limits(load_config(overrides={**over, "control.mode": "ram"}))
        check = lim.dt_max
        which = min((lim.dt_eq16, "eq. 16"), (lim.dt_rk4, "RK4"), (lim.dt_pulsation, "pulse"),
                    (lim.dt_contact, "linkage"), (lim.dt_coupled, "coupled"))[1]
        ref = _run(over, check / 8)
        dt = START
        while _wrong(_run(over, dt), ref) and dt > check / 64:
            dt /= 2
        at_check = "right" if not _wrong(_run(over, check), ref) else "WRONG"
        if dt >= START:
            above = f"> {START / check:.3g}"
            print(f"{name:28s} {check * 1e3:9.4f} {which:>8s} {'> 10':>9s} {above:>11s} "
                  f"{at_check:>13s}")
            continue
        lo, hi = dt, 2 * dt          # right at lo, wrong at hi: narrow it to ±9 %
        for _ in range(4):
            mid = (lo * hi) ** 0.5
            lo, hi = (mid, hi) if not _wrong(_run(over, mid), ref) else (lo, mid)
        onset_dt = (lo * hi) ** 0.5
        ratios.append(onset_dt / check)
        print(f"{name:28s} {check * 1e3:9.4f} {which:>8s} {onset_dt * 1e3:9.4g} "
              f"{onset_dt / check:11.2f} {at_check:>13s}")
    print(f"onset: where the trial turns wrong (a guard stops it, or >20 % of peak off a run at "
          f"an eighth of the check's step), halving from {START * 1e3:g} ms then 4 bisections "
          f"(±9 %); onset/check {min(ratios):.2f}–{max(ratios):.2f}: the check refuses every "
          "step that was wrong where it is > 1")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("what", choices=("cost", "balance", "rss", "onset"))
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--steps", type=int, default=1_000_000)
    a = ap.parse_args()
    {"cost": lambda: cost(a.repeat), "balance": balance, "rss": lambda: rss(a.steps),
     "onset": onset}[a.what]()


if __name__ == "__main__":
    from _machine import machine_load

    with machine_load():
        main()
