"""How the §8 supply defaults were chosen: the default ram's p_s against eq. 15.

    .venv/bin/python bench/supply_defaults.py [--no-feedback]

1. Open loop: the supply node (hydraulics.supply, defaults of PARAMETERS) is
   driven by the supply flow Q_G(t) of today's default linear ram on the ideal
   eq. 15 source (``rammer_mj.run_trial()``, MuJoCo).  Printed over the ram's
   steady window, the last 70 % of the ram: the mean p_s and the amplitude of
   its 15 Hz component (a least-squares fit of mean + trend + sine + cosine),
   against eq. 15's 3.9 MPa and 0.2 MPa, and their phase.
2. Closed loop (the feedback of p_s on the load): the reference engine is run
   with p_G(t) := p_s(t) of step 1, its new Q_G drives the node again, and so
   on until p_s stops changing (waveform relaxation).  The fixed point is the
   coupled ram + supply.  This patches the reference's source law for the run
   only; it goes when source.kind = "pump" is wired into the engines.
3. The node's stiffness at the defaults: its most negative eigenvalue alone
   and coupled through the cap-side orifice R1 (laminar core) to the cap-side
   chamber C01, and the largest RK4 step each allows.
4. Why the accumulator is small: open loop again, for other accumulator
   volumes, the 15 Hz amplitude at the default a_p and the a_p that would
   give eq. 15's 0.2 MPa (none if even a_p = 1 falls short).

Nothing is written; it prints, and exits 1 if a figure misses its 5 % target.
"""

from __future__ import annotations

import argparse
import math
import sys
import time

import numpy as np

from hydraulics import SupplyNode
from hydraulics.supply import PARAMETERS, defaults

P_MEAN, P_AMP, F_P = 3.9e6, 0.2e6, 15.0   # eq. 15
WINDOW = 0.3                               # the steady window: the last 70 % of the ram
TOL = 0.05


def ripple_fit(t: np.ndarray, p: np.ndarray, t_end: float) -> tuple[float, float, float]:
    """(mean, 15 Hz amplitude, phase in degrees against sin 2πf t) over the window.

    The mean is the fit's constant at the window's centre, so that a window of
    a non-whole number of periods does not bias it (eq. 15 gives 3.9 MPa exactly).
    """
    m = (t >= WINDOW * t_end) & (t <= t_end)
    tt, pp = t[m], p[m]
    w = 2 * math.pi * F_P
    X = np.column_stack([np.ones(tt.size), tt - tt.mean(), np.sin(w * tt), np.cos(w * tt)])
    c, *_ = np.linalg.lstsq(X, pp, rcond=None)
    return float(c[0]), math.hypot(c[2], c[3]), math.degrees(math.atan2(c[3], c[2]))


def drive(node: SupplyNode, t: np.ndarray, q: np.ndarray, t_pad: float = 0.05):
    """p_s(t) on the load's grid (and a little beyond, the load held) from rest."""
    dt = float(t[1] - t[0])
    n = int(round((t[-1] + t_pad - t[0]) / dt))

    def load(tt, _p):
        return float(np.interp(tt, t, q))

    node.reset()
    return node.integrate(float(t[0]), dt, n, load)


def closed_loop(node: SupplyNode, first, iterations: int = 10, tol: float = 1e3):
    """Waveform relaxation between the reference engine and the supply node."""
    from scipy.interpolate import CubicSpline

    import rammer_mj
    from rammer_mj import reference

    plant = reference._Plant
    original = plant.p_source
    res, p_prev, history, passes = first, None, [], 0
    try:
        for _ in range(iterations):
            passes += 1
            s = drive(node, np.asarray(res["t"]), np.asarray(res["q_supply"]))
            spline = CubicSpline(s["t"], s["p"])
            t_hi = float(s["t"][-1])

            def p_source(self, tt, spline=spline, t_hi=t_hi):
                return float(spline(min(max(tt, 0.0), t_hi)))

            plant.p_source = p_source
            res = rammer_mj.run_trial(rammer_mj.load_config(overrides={"control.mode": "ram"}),
                                      engine="reference")
            t_new = np.asarray(res["t"])
            p_new = spline(np.minimum(t_new, t_hi))
            change = math.inf if p_prev is None else float(np.max(np.abs(
                p_new - np.interp(t_new, *p_prev))))
            history.append(change)
            p_prev = (t_new, p_new)
            if change < tol:
                break
    finally:
        plant.p_source = original
    return res, p_prev, history, passes


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--no-feedback", action="store_true", help="skip the closed-loop check")
    args = ap.parse_args()

    import rammer_mj

    cfg = rammer_mj.load_config(overrides={"control.mode": "ram"})  # the ram of eq. 15
    node = SupplyNode.from_config(defaults())
    print("§8 supply defaults (all 'assumed'):")
    for key, value, unit, _src, _doc in PARAMETERS:
        print(f"  {key:32s} {value:<10g} {unit}")
    print(f"  rest pressure (no load, = cut-off) {node.steady_pressure(0.0) / 1e6:.3f} MPa")

    wall = time.perf_counter()
    ram = rammer_mj.run_trial(cfg)
    t, q = np.asarray(ram["t"]), np.asarray(ram["q_supply"])
    t_end = float(t[-1])
    steady_q = float(q[t >= WINDOW * t_end].mean())
    q_max = node.pump.q_max
    print(f"\ndefault linear ram on eq. 15 (MuJoCo): ends at {t_end:.4f} s; supply flow "
          f"{q.max():.3e} m³/s peak (t = {t[q.argmax()]:.3f} s), {steady_q:.3e} m³/s mean "
          f"over the window; pump Q_max = {q_max:.3e} m³/s "
          f"({q_max / q.max():.2f}× the peak)")
    fails = []
    if not q_max > q.max():
        fails.append("Q_max is not above the ram's peak demand")

    s = drive(node, t, q)
    m, a, ph = ripple_fit(s["t"], s["p"], t_end)
    m_ref, a_ref, ph_ref = ripple_fit(t, P_MEAN + P_AMP * np.sin(2 * math.pi * F_P * t), t_end)
    print(f"\n1. open loop (node driven by that Q_G(t)), window "
          f"{WINDOW * t_end:.3f}–{t_end:.3f} s:")
    print(f"   mean p_s   {m / 1e6:.4f} MPa  vs eq. 15 {m_ref / 1e6:.4f} MPa  "
          f"({(m / m_ref - 1) * 100:+.2f} %)")
    print(f"   15 Hz amp  {a / 1e6:.4f} MPa  vs eq. 15 {a_ref / 1e6:.4f} MPa  "
          f"({(a / a_ref - 1) * 100:+.2f} %), phase {ph - ph_ref:+.0f}° against eq. 15")
    win = (s["t"] >= WINDOW * t_end) & (s["t"] <= t_end)
    print(f"   p_s range  {s['p'][win].min() / 1e6:.3f}…{s['p'][win].max() / 1e6:.3f} MPa; "
          f"whole ram {s['p'][s['t'] <= t_end].min() / 1e6:.3f}…"
          f"{s['p'][s['t'] <= t_end].max() / 1e6:.3f} MPa; relief flow max "
          f"{s['q_relief'].max():.2e} m³/s; pump delivery over the window "
          f"{s['q_pump'][win].min():.2e}…{s['q_pump'][win].max():.2e} m³/s")
    for name, got, want in (("mean", m, m_ref), ("ripple", a, a_ref)):
        if abs(got / want - 1) > TOL:
            fails.append(f"open-loop {name} off by {(got / want - 1) * 100:+.1f} %")

    from rammer_mj import reference

    patchable = "p_source" in vars(getattr(reference, "_Plant", object))
    if not args.no_feedback and not patchable:
        print("\n2. closed loop skipped: the reference engine has no _Plant.p_source to patch "
              "(run the coupled trial with source.kind = 'pump' instead)")
    if not args.no_feedback and patchable:
        first = rammer_mj.run_trial(cfg, engine="reference")
        t0 = np.asarray(first["t"])
        res, (tp, pp), hist, n = closed_loop(node, first)
        t_end2 = float(np.asarray(res["t"])[-1])
        m2, a2, ph2 = ripple_fit(tp, pp, t_end2)
        qs2 = np.asarray(res["q_supply"])
        print(f"\n2. closed loop (reference engine on p_s, {n} relaxations, last change "
              f"{hist[-1] / 1e3:.2g} kPa):")
        print(f"   mean p_s   {m2 / 1e6:.4f} MPa  ({(m2 / m_ref - 1) * 100:+.2f} % vs eq. 15, "
              f"{(m2 / m - 1) * 100:+.2f} % vs open loop)")
        print(f"   15 Hz amp  {a2 / 1e6:.4f} MPa  ({(a2 / a_ref - 1) * 100:+.2f} % vs eq. 15, "
              f"{(a2 / a - 1) * 100:+.2f} % vs open loop), phase {ph2 - ph_ref:+.0f}°")
        print(f"   ram: t_ram {res.summary['t_ram']:.4f} s (eq. 15: "
              f"{first.summary['t_ram']:.4f} s), v_shell_end {res.summary['v_shell_end']:.4f} "
              f"m/s (eq. 15: {first.summary['v_shell_end']:.4f} m/s), steady supply "
              f"{qs2[np.asarray(res['t']) >= WINDOW * t_end2].mean():.3e} m³/s "
              f"(eq. 15: {np.asarray(first['q_supply'])[t0 >= WINDOW * t0[-1]].mean():.3e})")
        for name, got, want in (("mean", m2, m_ref), ("ripple", a2, a_ref)):
            if abs(got / want - 1) > TOL:
                fails.append(f"closed-loop {name} off by {(got / want - 1) * 100:+.1f} %")

    g1 = 1.0 / math.sqrt(cfg["linear.R1"] * cfg["hydraulics.orifice_transition"])
    c1 = cfg["linear.C01"]
    lam0, p0 = node.stiffest()
    lam1, p1 = node.stiffest(g1, c1)
    print("\n3. stiffness of the supply node (RK4 is stable for λΔt ≥ −2.785):")
    print(f"   alone: λ = {lam0:.4g} 1/s at p_s = {p0 / 1e6:.3f} MPa "
          f"(C = {node.capacity(p0):.3g} m³/Pa) → Δt ≤ {node.rk4_step_limit() * 1e3:.3g} ms")
    print(f"   with the cap side through R1 (g = {g1:.3g} m³/(s·Pa), C01 = {c1:g} m³/Pa): "
          f"λ = {lam1:.4g} 1/s at p_s = {p1 / 1e6:.3f} MPa → Δt ≤ "
          f"{node.rk4_step_limit(g1, c1) * 1e3:.3g} ms (solver.timestep "
          f"{cfg['solver.timestep'] * 1e3:g} ms)")
    print(f"   at the working point 3.9 MPa: λ = {node.eigenvalue(3.9e6):.4g} 1/s "
          f"(C = {node.capacity(3.9e6):.3g} m³/Pa, G = {node.conductance(3.9e6):.3g} m³/(s·Pa))")
    print("\n4. accumulator volume against the ripple (open loop, other defaults kept):")
    a_def = node.pump.ripple
    amp_at: dict[tuple[float, float], float] = {}
    for v0 in (0.0, 0.16e-3, 0.32e-3, 0.5e-3, 1e-3, 2e-3, 4e-3):
        def amp(a_p, v0=v0):
            if (v0, a_p) not in amp_at:
                c = defaults() | {"supply.accumulator_volume": v0, "supply.pump_ripple": a_p}
                run = drive(SupplyNode.from_config(c), t, q)
                amp_at[v0, a_p] = ripple_fit(run["t"], run["p"], t_end)[1]
            return amp_at[v0, a_p]

        need = "none ≤ 1"
        if amp(1.0) >= P_AMP:
            lo, hi = 0.0, 1.0
            for _ in range(12):
                mid = 0.5 * (lo + hi)
                lo, hi = (mid, hi) if amp(mid) < P_AMP else (lo, mid)
            need = f"{0.5 * (lo + hi):.2f}"
        cap = SupplyNode.from_config(defaults() | {"supply.accumulator_volume": v0}).capacity(3.9e6)
        print(f"   V_0 = {v0 * 1e3:4.2f} L: C(3.9 MPa) = {cap:.3g} m³/Pa, amplitude "
              f"{amp(a_def) / 1e6:.3f} MPa at a_p = {a_def:g}, {amp(1.0) / 1e6:.3f} MPa at "
              f"a_p = 1; a_p for 0.2 MPa: {need}")
    print(f"\n(wall {time.perf_counter() - wall:.1f} s)")
    if fails:
        print("MISSED: " + "; ".join(fails))
        return 1
    print("all within 5 % of eq. 15")
    return 0


if __name__ == "__main__":
    from _machine import machine_load

    with machine_load():
        sys.exit(main())
