"""Stage 1: the paper's closed-form estimates from measured traces.

The paper: b_D "determined by measurement in the course of steady-state motion
of the ramming system under off-load conditions"; R1, R2 "calculated from
measured flows and pressures"; C01, C02 "obtained from measurement".  Each
estimate here integrates an equation of MODEL.md over a window of the traces,
so that it holds exactly for exact traces, whatever the pulsation does inside
the window, and averages the noise:

- b_D (eq. 8 off load, no shell):  m_r Δv = ∫F_RAM dt − b_D Δx − w m_r g sin j · T,
  F_RAM = p1 S1 − p2 S2 (eq. 9).
  Rotary (eqs. 21–24): J Δω = ∫M_T dt − b_DM Δφ − i w m_r g sin j · T.
- R1 (eq. 13, the source flow Q_G = q(p_G − p1, R1)):  1/√R1 = ∫Q_G dt / ∫g(p_G − p1) dt,
  with q = g(Δp)/√R, g(Δp) = Δp (Δp² + p_cr²)^(−¼) (MODEL.md §3).  A first-order flow
  meter reads y with τ ẏ = Q − y, so ∫Q dt = ∫y dt + τ (y_b − y_a).
- R2 (eqs. 11, 14):  ∫Q_2 dt = S2 Δx − ∫C2 dp2 − Z2 ∫p2 dt and 1/√R2 = ∫Q_2 dt / ∫g(p2 − p1) dt
  (rotary, eq. 28: the outlet drains to the tank, g(p2 − p_T)).
- C01 (eq. 10) over the first pressure rise:
  C01 Δp1 = ∫(Q_G + Q_2 − S1 v − Z1 p1) dt − b_L S1 ∫x dp1;
  C02 (eq. 11):  C02 Δp2 = S2 Δx − ∫(Q_2 + Z2 p2) dt − b_L S2 ∫(h − x) dp2.  Only where the
  pressure is sampled often enough to see the rise (MIN_RISE_SAMPLES).

The source pressure p_G(t) is eq. 15 with the run's configuration, t = 0 the
distributor opening.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..model import GRAVITY
from .spec import Inspection, RunSpec

__all__ = ["Estimate", "stage1", "MIN_RISE_SAMPLES"]

MIN_RISE_SAMPLES = 5      # pressure samples inside the first rise to estimate a capacity
_trap = getattr(np, "trapezoid", None) or np.trapz  # numpy 2 renamed it
_SETTLE = 0.10            # s after the start before the flows count as steady
_STOP_MARGIN = 0.03       # s before the trace ends (an off-load run ends on the front stop)


@dataclass
class Estimate:
    key: str
    value: float | None
    runs: list[str] = field(default_factory=list)
    window: list[float] | None = None
    why: str = ""

    def to_json(self) -> dict[str, Any]:
        out: dict[str, Any] = {"value": self.value, "runs": self.runs}
        if self.window is not None:
            out["window_s"] = self.window
        if self.why:
            out["why" if self.value is None else "note"] = self.why
        return out


def _integral(t: np.ndarray, y: np.ndarray, a: float, b: float) -> float:
    """∫_a^b y dt of samples, trapezoidal, linear between samples and at the window's ends."""
    inside = (t > a) & (t < b)
    tt = np.concatenate(([a], t[inside], [b]))
    yy = np.concatenate(([np.interp(a, t, y)], y[inside], [np.interp(b, t, y)]))
    return float(_trap(yy, tt))


def _g(dp: np.ndarray, p_cr: float) -> np.ndarray:
    """The orifice law without its √R (MODEL.md §3): q = g(Δp)/√R."""
    return dp / np.sqrt(np.sqrt(dp * dp + p_cr * p_cr))


class _Run:
    """A run's signals as functions of time, and its drive's constants."""

    def __init__(self, run: RunSpec):
        self.run = run
        self.ch = run.trace.channels
        cfg = self.cfg = run.config
        self.rotary = run.motor == "rotary"
        if self.rotary:
            dm = cfg["rotary.displacement"] / (2 * math.pi)
            self.D1 = self.D2 = dm
            self.i = cfg["rotary.pinion_radius"]
        else:
            D, d = cfg["linear.piston_diameter"], cfg["linear.rod_diameter"]
            self.D1 = math.pi * D * D / 4                     # S1 (eq. 9)
            self.D2 = math.pi * (D * D - d * d) / 4           # S2
            self.i = 1.0
        self.p_cr = cfg["hydraulics.orifice_transition"]
        self.t_end = run.trace.t_end
        q = self.ch.get("q_supply")
        self.lag = 0.0
        if q is not None and run.sensors is not None and "q_supply" in run.sensors:
            self.lag = run.sensors["q_supply"].lag

    def has(self, *names: str) -> bool:
        return all(n in self.ch for n in names)

    @property
    def has_motion(self) -> bool:
        return "x_rammer" in self.ch or "v_rammer" in self.ch

    def p_source(self, t: np.ndarray) -> np.ndarray:
        c = self.cfg                                           # eq. 15
        return c["source.pressure_mean"] + c["source.pressure_amplitude"] * np.sin(
            2 * math.pi * c["source.pulsation_frequency"] * t)

    def x_at(self, t: float) -> float:
        """Rammer position [m] (the measured one, else ∫v dt from 0)."""
        if "x_rammer" in self.ch:
            c = self.ch["x_rammer"]
            return float(np.interp(t, c.t, c.y))
        c = self.ch["v_rammer"]
        return _integral(c.t, c.y, 0.0, t) if t > 0 else 0.0

    def v_at(self, t: float, half: float = 0.015) -> float:
        """Rammer velocity [m/s]: the measured one, else the slope of x over ±``half``."""
        if "v_rammer" in self.ch:
            c = self.ch["v_rammer"]
            return float(np.interp(t, c.t, c.y))
        c = self.ch["x_rammer"]
        sel = (c.t >= t - half) & (c.t <= t + half)
        if sel.sum() < 3:
            k = np.searchsorted(c.t, t)
            sel = np.zeros_like(c.t, dtype=bool)
            sel[max(k - 2, 0):k + 2] = True
        return float(np.polyfit(c.t[sel], c.y[sel], 1)[0])

    def time_at_x(self, frac: float) -> float | None:
        """When the rammer first passes ``frac`` of the stroke (None if it never does)."""
        h = self.cfg["linear.stroke"]
        if "x_rammer" in self.ch:
            c = self.ch["x_rammer"]
            k = np.flatnonzero(c.y >= frac * h)
            return float(c.t[k[0]]) if k.size else None
        c = self.ch["v_rammer"]
        dt = np.diff(c.t)
        x = np.concatenate(([0.0], np.cumsum(0.5 * (c.y[1:] + c.y[:-1]) * dt)))
        k = np.flatnonzero(x >= frac * h)
        return float(c.t[k[0]]) if k.size else None

    def flow_window(self) -> tuple[float, float] | None:
        """A window of developed flow: after the start (and the meter's lag), before the end."""
        a = max(_SETTLE, 5 * self.lag)
        if self.rotary:
            a = max(a, self.cfg["rotary.opening_time"] + _SETTLE)
        b = self.t_end - _STOP_MARGIN
        if self.run.kind == "offload" and self.has_motion:
            tb = self.time_at_x(0.95)
            if tb is not None:
                b = min(b, tb)
        return (a, b) if b - a > 0.1 else None


def _b_d(runs: list[_Run]) -> Estimate:
    key_of = {False: "linear.damping", True: "rotary.damping"}
    cands = [r for r in runs if r.run.kind == "offload"]
    if not cands:
        return Estimate("linear.damping", None, why="needs an off-load run (kind = \"offload\")")
    for r in cands:
        key = key_of[r.rotary]
        if not (r.has("p1", "p2") and r.has_motion):
            continue
        ta, tb = r.time_at_x(0.15), r.time_at_x(0.85)
        if ta is None or tb is None:
            ta, tb = _SETTLE, r.t_end - _STOP_MARGIN
        tb = min(tb, r.t_end - _STOP_MARGIN)
        if tb - ta < 0.1:
            continue
        cfg = r.cfg
        p1, p2 = r.ch["p1"], r.ch["p2"]
        drive = r.D1 * _integral(p1.t, p1.y, ta, tb) - r.D2 * _integral(p2.t, p2.y, ta, tb)
        m_r = cfg["mechanics.rammer_mass"]
        w = 1.0 if cfg["mechanics.rammer_weight"] else 0.0
        weight = w * m_r * GRAVITY * math.sin(math.radians(cfg["mechanics.elevation_deg"]))
        dx = r.x_at(tb) - r.x_at(ta)
        dv = r.v_at(tb) - r.v_at(ta)
        if r.rotary:
            i = r.i
            J = cfg["rotary.rotor_inertia"] + m_r * i * i                # eq. 24
            value = (drive - J * dv / i - i * weight * (tb - ta)) / (dx / i)
        else:
            value = (drive - m_r * dv - weight * (tb - ta)) / dx       # eq. 8 off load
        if dx <= 0 or value <= 0:
            return Estimate(key, None, [r.run.name], [ta, tb],
                            "the off-load run shows no forward motion against a drive force")
        return Estimate(key, float(value), [r.run.name], [ta, tb])
    return Estimate(key_of[cands[0].rotary], None,
                    why="needs p1, p2 and the rammer's position or velocity in the off-load run")


def _r1(runs: list[_Run], rotary: bool) -> Estimate:
    key = "rotary.R1" if rotary else "linear.R1"
    num = den = 0.0
    used, win = [], None
    for r in runs:
        if r.rotary != rotary or not r.has("p1", "q_supply"):
            continue
        w = r.flow_window()
        if w is None:
            continue
        a, b = w
        q, p1 = r.ch["q_supply"], r.ch["p1"]
        flow = _integral(q.t, q.y, a, b)
        if r.lag > 0:  # τ ẏ = Q − y  ⇒  ∫Q = ∫y + τ (y_b − y_a)
            flow += r.lag * (np.interp(b, q.t, q.y) - np.interp(a, q.t, q.y))
        num += flow
        den += _integral(p1.t, _g(r.p_source(p1.t) - p1.y, r.p_cr), a, b)
        used.append(r.run.name)
        win = [a, b]
    if not used:
        return Estimate(key, None, why="needs p1 and the supply flow q_supply in a run")
    if num <= 0 or den <= 0:
        return Estimate(key, None, used, win, "no flow from the source in the window")
    return Estimate(key, float((den / num) ** 2), used, win if len(used) == 1 else None)


def _r2(runs: list[_Run], rotary: bool) -> Estimate:
    key = "rotary.R2" if rotary else "linear.R2"
    num = den = 0.0
    used, win = [], None
    for r in runs:
        need = ("p2",) if rotary else ("p1", "p2")
        if r.rotary != rotary or not (r.has(*need) and r.has_motion):
            continue
        w = r.flow_window()
        if w is None:
            continue
        a, b = w
        cfg = r.cfg
        p2 = r.ch["p2"]
        sel = (p2.t >= a) & (p2.t <= b)
        tt = np.concatenate(([a], p2.t[sel], [b]))
        pp = np.interp(tt, p2.t, p2.y)
        if rotary:
            c2 = np.full(len(tt) - 1, cfg["rotary.C2"])
            drop = _g(pp - cfg["rotary.tank_pressure"], r.p_cr)
        else:
            x_mid = np.array([r.x_at(0.5 * (u + v)) for u, v in zip(tt[:-1], tt[1:],
                                                                      strict=True)])
            c2 = cfg["linear.C02"] + cfg["linear.liquid_compressibility"] * r.D2 * (
                cfg["linear.stroke"] - x_mid)                          # eq. 11's C2
            p1 = r.ch["p1"]
            drop = _g(pp - np.interp(tt, p1.t, p1.y), r.p_cr)
        swept = r.D2 * (r.x_at(b) - r.x_at(a)) / r.i                   # S2 Δx, or D_m Δφ
        stored = float(np.sum(c2 * np.diff(pp)))                       # ∫C2 dp2
        lost = cfg["hydraulics.loss_Z2"] * _integral(p2.t, p2.y, a, b)
        num += swept - stored - lost
        den += float(_trap(drop, tt))
        used.append(r.run.name)
        win = [a, b]
    if not used:
        need = "p2" if rotary else "p1, p2"
        return Estimate(key, None, why=f"needs {need} and the rammer's position or velocity")
    if num <= 0 or den <= 0:
        return Estimate(key, None, used, win, "no flow through R2 in the window")
    return Estimate(key, float((den / num) ** 2), used, win if len(used) == 1 else None)


def _rise(r: _Run, signal: str) -> tuple[float, float] | None | str:
    """The window of the first pressure rise: from the start to half the early peak."""
    c = r.ch[signal]
    early = c.t <= min(0.2, r.t_end)
    if early.sum() < 2:
        return "no samples in the first 0.2 s"
    peak = float(np.max(c.y[early]))
    if peak <= 0:
        return "no pressure rise in the first 0.2 s"
    k = np.flatnonzero(c.y >= 0.5 * peak)
    t_half = float(c.t[k[0]])
    n = int(np.count_nonzero((c.t > c.t[0]) & (c.t <= t_half)))
    if n < MIN_RISE_SAMPLES:
        rate = c.rate
        need = MIN_RISE_SAMPLES / max(t_half, 1e-4)
        return (f"{signal} sampled at {rate:.0f} Hz has {n} sample(s) in the first rise "
                f"({t_half * 1e3:.0f} ms); a transducer at ≥ {need:.0f} Hz would show it")
    return float(c.t[0]), t_half


def _capacity(runs: list[_Run], rotary: bool, side: int, R1: float | None,
              R2: float | None) -> Estimate:
    names = {(False, 1): "linear.C01", (False, 2): "linear.C02", (True, 1): "rotary.C1",
             (True, 2): "rotary.C2"}
    key = names[(rotary, side)]
    why = f"needs p1, p2 and the rammer's position or velocity (side {side})"
    for r in runs:
        if r.rotary != rotary or not (r.has("p1", "p2") and r.has_motion):
            continue
        sig = f"p{side}"
        w = _rise(r, sig)
        if isinstance(w, str) or w is None:
            why = f"{r.run.label}: {w}"
            continue
        a, b = w
        cfg = r.cfg
        pa, pb = r.ch["p1"], r.ch["p2"]
        c = r.ch[sig]
        sel = (c.t > a) & (c.t < b)
        tt = np.concatenate(([a], c.t[sel], [b]))
        p1, p2 = np.interp(tt, pa.t, pa.y), np.interp(tt, pb.t, pb.y)
        if rotary:
            dist = _distributor(cfg, R1, R2)
            g1, g2 = np.array([dist(t) for t in tt]).T
            q_in = g1 * _g(r.p_source(tt) - p1, r.p_cr)               # eq. 27
            q_out = g2 * _g(p2 - cfg["rotary.tank_pressure"], r.p_cr)  # eq. 28
            q2 = -q_out                                                # into chamber 2's balance
        else:
            q_in = _g(r.p_source(tt) - p1, r.p_cr) / math.sqrt(R1)    # eq. 13
            q2 = _g(p2 - p1, r.p_cr) / math.sqrt(R2)                  # eq. 14
        swept = (r.x_at(b) - r.x_at(a)) / r.i
        x_mid = np.array([r.x_at(0.5 * (u + v)) for u, v in zip(tt[:-1], tt[1:], strict=True)])
        bl, h = cfg["linear.liquid_compressibility"], cfg["linear.stroke"]
        Z = cfg[f"hydraulics.loss_Z{side}"]
        if side == 1:
            inflow = _trap(q_in + (0.0 if rotary else q2) - Z * p1, tt) - r.D1 * swept
            dp = p1[-1] - p1[0]
            extra = 0.0 if rotary else bl * r.D1 * float(np.sum(x_mid * np.diff(p1)))
        else:
            inflow = r.D2 * swept - _trap((q_out if rotary else q2) + Z * p2, tt)
            dp = p2[-1] - p2[0]
            extra = 0.0 if rotary else bl * r.D2 * float(np.sum((h - x_mid) * np.diff(p2)))
        value = (inflow - extra) / dp if dp > 0 else -1.0
        if value <= 0:
            why = f"{r.run.label}: the first rise of {sig} gives no positive capacity"
            continue
        return Estimate(key, float(value), [r.run.name], [a, b])
    return Estimate(key, None, why=why)


def _distributor(cfg, R1: float | None, R2: float | None):
    """Rotary: 1/√R1(t), 1/√R2(t) of the opening distributor (MODEL.md §3b)."""
    from hydraulics import Distributor

    d = Distributor(cfg["rotary.R1_start"], cfg["rotary.R2_start"],
                    R1 or cfg["rotary.R1"], R2 or cfg["rotary.R2"], cfg["rotary.opening_time"])
    return d.conductances


def stage1(insp: Inspection) -> dict[str, Estimate]:
    """Every estimate the traces allow, keyed by configuration key (None: not estimated)."""
    runs = [_Run(r) for r in insp.runs]
    out: dict[str, Estimate] = {}
    for rotary in sorted({r.rotary for r in runs}):
        mine = [r for r in runs if r.rotary == rotary]
        b = _b_d(mine)
        out[b.key] = b
        r1, r2 = _r1(mine, rotary), _r2(mine, rotary)
        out[r1.key], out[r2.key] = r1, r2
        base = mine[0].cfg
        R1 = r1.value or base["rotary.R1" if rotary else "linear.R1"]
        R2 = r2.value or base["rotary.R2" if rotary else "linear.R2"]
        for side in (1, 2):
            e = _capacity(mine, rotary, side, R1, R2)
            out[e.key] = e
    return out
