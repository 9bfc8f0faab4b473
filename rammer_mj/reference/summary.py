"""The reference's own summary, from its own dense solution (issue 14 §3; CYCLE.md keys).

Nothing here uses :func:`rammer_mj.results.make_result`: the engine that is
the proof computes every figure itself, so the two engines' summaries can be
compared key by key.

- Peaks are maxima of the dense output: sampled inside every solver step,
  refined by a bounded scalar search around the best sample, and with the
  segments' ends (the event roots) as candidates.
- Means and integrals are exact time integrals: 5-point Gauss–Legendre on
  every solver step (the dense output is a polynomial per step), split at the
  events.  ``q_supply_mean`` and the steady pressures are the time averages
  over the steady window, the last 70 % of [0, t_ram] (of the whole trial if
  not rammed); ``oil_cycle`` is ∫ q_supply dt over the whole trial.
- t_ram, the end velocities, t_engage, t_reverse and f_held are event roots.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import minimize_scalar

from ..table1 import band as table1_band
from ..table1 import verdict
from .plant import P1, QD, VS, XS, Q
from .sampling import columns_at, state_at

__all__ = ["summarise", "STEADY_FRACTION", "PLAUSIBLE_COMPRESSION"]

# "Steady" = the last 70 % of the ram (issue 2).
STEADY_FRACTION = 0.7
# A linkage compressed further than this is no flexible linkage but a rammer
# head deep inside the shell: a sign of a stiffness typed in kN/m for N/m.
PLAUSIBLE_COMPRESSION = 0.05  # m
FRONT_STOP_MARGIN = 1e-4      # m: the rammer is on its front stop within this

_GL_X, _GL_W = np.polynomial.legendre.leggauss(5)


class _Dense:
    """Columns of the whole chain at any times, and their peaks and integrals.

    The dense output is evaluated once per segment on a fine set of times (four
    a solver step, and the ends) for the peaks, and once on the Gauss–Legendre
    nodes of every step, with the windows' bounds ``breaks`` as extra step
    boundaries, for the integrals; every figure is then a masked max or sum.
    """

    def __init__(self, run, segments, breaks: tuple[float, ...] = ()):
        self.run, self.P, self.segments = run, run.P, segments
        self.p_tol = run.atol[P1]
        self.fine: list[tuple] = []   # (segment, times, columns)
        self.gl: list[tuple] = []     # (segment, interval starts, ends, half-widths, columns)
        frac = np.array([0.0, 0.25, 0.5, 0.75])
        for seg in segments:
            pts = seg.ts
            inner = [b for b in breaks if seg.t0 < b < seg.t1]
            if pts.size > 1:
                tt = (pts[:-1, None] + np.diff(pts)[:, None] * frac[None, :]).ravel()
                tt = np.append(tt, pts[-1])
            else:
                tt = pts.copy()
            self.fine.append((seg, tt, self._cols(seg, tt)))
            pts = np.unique(np.concatenate((pts, inner)))
            if pts.size < 2:
                continue
            a, b = pts[:-1], pts[1:]
            half, mid = 0.5 * (b - a), 0.5 * (a + b)
            tq = (mid[:, None] + half[:, None] * _GL_X[None, :]).ravel()
            self.gl.append((seg, a, b, half, self._cols(seg, tq)))

    def _cols(self, seg, tt: np.ndarray) -> dict[str, np.ndarray]:
        Y = state_at(self.P, seg, tt, self.p_tol)
        cols = columns_at(self.P, seg, tt, Y)
        cols["compression"] = cols["x_rammer"] - cols["x_shell"] - self.P.dx
        if "p_s" in cols:
            cols["neg_p_s"] = -cols["p_s"]
        return cols

    def peak(self, col: str, lo: float = 0.0, hi: float = math.inf) -> float:
        """max over [lo, hi] of a column: the best fine sample, refined between its neighbours."""
        best, where = -math.inf, None
        for seg, tt, cols in self.fine:
            inside = (tt >= lo - 1e-15) & (tt <= hi + 1e-15)
            if not inside.any():
                continue
            idx = np.flatnonzero(inside)
            v = cols[col][idx]
            k = int(np.argmax(v))
            if v[k] > best:
                best = float(v[k])
                j = idx[k]
                where = (seg, max(tt[max(j - 1, 0)], lo), min(tt[min(j + 1, tt.size - 1)], hi))
        if where is None:
            raise ValueError(f"no solution in [{lo}, {hi}]")
        seg, a, b = where
        if b > a:
            res = minimize_scalar(lambda x: -float(self._cols(seg, np.array([x]))[col][0]),
                                  bounds=(a, b), method="bounded",
                                  options={"xatol": 1e-12 + 1e-12 * b})
            best = max(best, -float(res.fun))
        return best

    def integral(self, col: str, lo: float = 0.0, hi: float = math.inf) -> float:
        """∫ over [lo, hi] of a column; lo and hi must be 0, a break, or a segment's end."""
        total = 0.0
        for _seg, a, b, half, cols in self.gl:
            inside = (a >= lo - 1e-12) & (b <= hi + 1e-12)
            if not inside.any():
                continue
            v = cols[col].reshape(-1, _GL_X.size)[inside]
            total += float(np.sum(half[inside] * (v @ _GL_W)))
        return total


def summarise(run, segments, reason: str, steps: int) -> tuple[dict, list[str]]:
    """Every summary key of CYCLE.md except ``config`` (added by the caller)."""
    P, st, cfg = run.P, run.st, run.cfg
    t_end = run.t_end
    rammed = st.t_ram is not None
    cycle = not run.ram
    # the ram's figures end at the end position; a cycle that never got there, at its
    # reversal (what follows is the return stroke, not the ram)
    t_stop = st.t_ram if rammed else (st.t_reverse if cycle and st.t_reverse is not None
                                      else t_end)
    t_lo = (1.0 - STEADY_FRACTION) * t_stop
    D = _Dense(run, segments, (t_lo, t_stop))
    y_ram = st.y_ram
    v_end = float(y_ram[VS]) if rammed else None
    v_r_end = float(P.ratio * y_ram[QD]) if rammed else None
    steady = t_stop - t_lo

    def mean(col):
        return D.integral(col, t_lo, t_stop) / steady if steady > 0.0 else \
            float(D._cols(segments[0], np.array([0.0]))[col][0])

    kind = cfg["ammunition.kind"]
    s = {
        "engine": "reference",
        "motor": cfg["motor"],
        "rammed": rammed,
        "reason": reason,
        "verdict": verdict(v_end, rammed, kind),
        "t_ram": st.t_ram,
        "v_shell_end": v_end,
        "v_rammer_end": v_r_end,
        "t_engage": st.t_engage,
        "p1_max": D.peak("p1", 0.0, t_stop),
        "p2_max": D.peak("p2", 0.0, t_stop),
        "p1_mean_steady": mean("p1"),
        "p2_mean_steady": mean("p2"),
        "q_supply_mean": mean("q_supply"),
        "v_shell_max": D.peak("v_shell", 0.0, t_stop),
        "cavitation": bool(st.cavitation),
        "t_end": float(t_end),
        "steps": int(steps),
    }
    if P.supply is not None:   # §8, as rammer_mj.results has them
        s["p_s_min"] = -D.peak("neg_p_s", 0.0, t_stop)
        s["p_s_mean_steady"] = mean("p_s")
        s["q_pump_mean"] = mean("q_pump")
    c_max = D.peak("compression", 0.0, t_stop)
    x_r_max = D.peak("x_rammer", 0.0, t_stop)
    s.update(_cycle_keys(run, D, rammed, cycle))
    s["oil_cycle"] = D.integral("q_supply", 0.0, t_end)
    s["p1_max_cycle"] = D.peak("p1")
    s["p2_max_cycle"] = D.peak("p2")
    s["f_link_max"] = D.peak("force_link")
    if rammed:
        c = P.ratio * y_ram[Q] - y_ram[XS] - P.dx
        s["engaged_at_end"] = bool(c > 0.0)
        s["gap_at_end"] = float(max(0.0, -c))
    else:
        s["engaged_at_end"] = s["gap_at_end"] = None
    s["table1_band"] = list(table1_band(kind).outer)
    warnings = _warnings(run, s, c_max, x_r_max, cycle)
    s["suspect"] = bool(warnings)
    return s, warnings


def _cycle_keys(run, D: _Dense, rammed: bool, cycle: bool) -> dict:
    """outcome, s_max, f_band_max, f_retention, retention_margin, t_reverse, … (§7d)."""
    P, st = run.P, run.st
    keys = dict.fromkeys(("outcome", "outcome_detail", "s_max", "f_band_max", "f_retention",
                          "retention_margin", "t_reverse", "reverse_cause", "f_held",
                          "cycle_time"))
    if not cycle:
        return keys
    y = run.y_end
    s_end = float(y[XS] - P.L_ram)
    keys["t_reverse"] = st.t_reverse
    keys["reverse_cause"] = st.reverse_cause
    keys["f_held"] = st.f_held
    keys["f_band_max"] = max(0.0, D.peak("force_band"))
    x_top = max(D.peak("x_shell"), float(y[XS]))
    if rammed:
        s_max = max(0.0, x_top - P.L_ram)
        keys["s_max"] = s_max
        keys["f_retention"] = f_ret = P.eta * P.k_e * s_max
        if P.j > 0.0:
            keys["retention_margin"] = (f_ret + P.F_mu) / P.G_s
        if s_end > 0.0:
            keys["outcome"] = "seated"
            keys["outcome_detail"] = (f"seated {s_end * 1e3:.1f} mm deep, held by "
                                      f"{f_ret / 1e3:.2f} kN")
        else:
            keys["outcome"] = "fell back"
            keys["outcome_detail"] = (f"fell back out of the cone at {st.t_out:.2f} s"
                                      if st.t_out is not None and s_max > 0.0 else
                                      "fell back from the end position before it entered "
                                      "the cone")
    else:
        keys["outcome"] = "not rammed"
        detail = f"stopped {(P.L_ram - x_top) * 1e3:.0f} mm short of the end position"
        if D.peak("x_rammer") >= P.h - FRONT_STOP_MARGIN:
            detail += "; the rammer reached its front stop"
        keys["outcome_detail"] = detail
    if run.end_reason == "cycle complete":
        keys["cycle_time"] = st.t_rest
    return keys


def _warnings(run, s: dict, c_max: float, x_r_max: float, cycle: bool) -> list[str]:
    """The summary's warnings, this engine's own code (CYCLE.md "Warnings")."""
    P, cfg = run.P, run.cfg
    out = []
    if c_max > PLAUSIBLE_COMPRESSION:
        k = cfg["mechanics.linkage_stiffness"]
        out.append(f"the linkage compressed by {c_max * 1e3:.0f} mm (k_RAM = {k:g} N/m): no real "
                   "linkage does that; check mechanics.linkage_stiffness (in N/m: 200 kN/m is 2e5)")
    if x_r_max >= P.h - FRONT_STOP_MARGIN:
        out.append("the rammer reached its front stop before the shell reached the end position")
    hi = table1_band(cfg["ammunition.kind"]).outer[1]
    v_end = s["v_shell_end"]
    if s["rammed"] and v_end is not None and v_end <= hi < s["v_shell_max"]:
        out.append(f"peak shell velocity {s['v_shell_max']:.2f} m/s before the end position is "
                   f"above Table 1's {hi:g} m/s")
    if s["reason"] == "duration exceeded":
        out.append(_duration_warning(run, s, cycle))
    return out


def _duration_warning(run, s: dict, cycle: bool) -> str:
    """Where the bodies got to, and what to change (issue 8; CYCLE.md "Outcome")."""
    P, cfg = run.P, run.cfg
    t_max = cfg["solver.duration"]
    x_s, x_r = float(run.y_end[XS]), float(P.ratio * run.y_end[Q])
    if not cycle or not s["rammed"]:
        what = "the cycle did not complete" if cycle else "the ram did not reach the end position"
        x_top = max(run.st.xs_max, x_s)
        return (f"{what} within solver.duration = {t_max:g} s: the shell got to "
                f"{x_top * 1e3:.0f} mm of {P.L_ram * 1e3:.0f} mm (now at {max(x_s, 0.0) * 1e3:.0f} "
                "mm); raise solver.duration")
    depth = x_s - P.L_ram
    where = (f"{depth * 1e3:.1f} mm into the cone" if depth > 0.0
             else f"{-depth * 1e3:.0f} mm behind the end position")
    return (f"the cycle did not complete within solver.duration = {t_max:g} s (shell {where}, "
            f"rammer at {x_r * 1e3:.0f} mm, distributor {run.m_end.valve.word}); the outcome is "
            "judged on that state; raise solver.duration")
