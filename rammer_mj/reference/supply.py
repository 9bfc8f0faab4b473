"""The supply node as a stiff state of the reference (MODEL.md §8), mode by mode.

Re-derived from MODEL.md §8 (nothing from ``hydraulics``).  With
``source.kind = "pump"`` the state vector gains y[PS] = p_s, the pressure every
path from the source sees:

    Q_p   = Q_max (1 + a_p sin 2π f_p t) · φ,   φ = 1 (``full``, p_s ≤ p_c),
            (p_c + Δp_c − p_s)/Δp_c (``band``), 0 (``cut``, p_s ≥ p_c + Δp_c)
    Q_rv  = 0 (``shut``, p_s ≤ p_rv),  (p_s − p_rv)/R_rv (``open``)
    C_acc = 0 (``empty``, p_s ≤ p_0),  V_0 p_0a^(1/n) / (n p_a^(1/n + 1)) (``gas``)
    dp_s/dt = (Q_p − Q_load − Q_rv) / (C_line + C_acc)

The clip, the relief's cracking and the precharge are kinks; like every other
kink of the reference they are mode boundaries with exact events (:func:`events`,
:func:`switch`), so inside a segment dp_s/dt is smooth and Radau solves the
stiff node exactly to its tolerance.  ``ps``: ``free``, or ``held`` at the vapour
floor (§3c) while the free rate would push it lower.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

__all__ = ["PS", "Supply", "events", "switch"]

PS = 6           # y index of p_s
ATM = 1e5        # Pa: gauge → absolute for the gas law (MODEL.md §8)


class Supply:
    """The §8 parameters and the node's smooth laws in fixed modes."""

    def __init__(self, cfg):
        self.q_max = cfg["supply.pump_flow"]
        self.a_p = cfg["supply.pump_ripple"]
        self.w_p = 2.0 * math.pi * cfg["source.pulsation_frequency"]
        self.p_c = cfg["supply.compensator_pressure"]
        self.dp_c = cfg["supply.compensator_band"]
        self.p_cut = self.p_c + self.dp_c
        self.p_rv = cfg["supply.relief_pressure"]
        self.R_rv = cfg["supply.relief_resistance"]
        self.V0 = cfg["supply.accumulator_volume"]
        self.p0 = cfg["supply.accumulator_precharge"]
        self.n = cfg["supply.polytropic_exponent"]
        self.C_line = cfg["supply.line_capacity"]
        self.p_vap = cfg["hydraulics.vapour_pressure"]

    # -- at rest ---------------------------------------------------------------------

    def rest_pressure(self) -> float:
        """No load: Q_p = Q_rv.  The cut-off, unless the relief cracks below it."""
        if self.p_rv >= self.p_cut:
            return self.p_cut
        k = self.q_max / self.dp_c
        p = (k * self.p_cut + self.p_rv / self.R_rv) / (k + 1.0 / self.R_rv)
        return p if p >= self.p_c else self.p_rv + self.q_max * self.R_rv

    def regions(self, p: float) -> dict[str, str]:
        """The modes a pressure lies in (a boundary value goes to the inner side)."""
        pump = "full" if p < self.p_c else ("cut" if p > self.p_cut else "band")
        relief = "open" if p > self.p_rv else "shut"
        acc = "gas" if (self.V0 > 0.0 and p > self.p0) else "empty"
        return {"pump": pump, "relief": relief, "acc": acc}

    # -- the laws in fixed modes (floats or arrays) -----------------------------------

    def q_pump(self, t, p, mode: str):
        sin = np.sin if isinstance(t, np.ndarray) else math.sin
        if mode == "cut":
            return 0.0 * p
        ripple = self.q_max * (1.0 + self.a_p * sin(self.w_p * t))
        return ripple if mode == "full" else ripple * (self.p_cut - p) / self.dp_c

    def dq_pump(self, t, mode: str) -> float:
        if mode != "band":
            return 0.0
        return -self.q_max * (1.0 + self.a_p * math.sin(self.w_p * t)) / self.dp_c

    def q_relief(self, p, mode: str):
        return (p - self.p_rv) / self.R_rv if mode == "open" else 0.0 * p

    def capacity(self, p, mode: str):
        if mode == "empty":
            return self.C_line + 0.0 * p
        pa = p + ATM
        return self.C_line + self.V0 * ((self.p0 + ATM) / pa) ** (1.0 / self.n) / (self.n * pa)

    def dcapacity(self, p, mode: str) -> float:
        """dC_acc/dp = −(1/n + 1) C_acc / p_a."""
        if mode == "empty":
            return 0.0
        pa = p + ATM
        return -(1.0 / self.n + 1.0) * (self.capacity(p, mode) - self.C_line) / pa

    def net(self, t, p, q_load, m):
        """C dp_s/dt = Q_p − Q_load − Q_rv in the modes of ``m``."""
        return self.q_pump(t, p, m.pump) - q_load - self.q_relief(p, m.relief)

    def rate(self, t, p, q_load, m):
        if m.ps == "held":
            return 0.0 * p
        return self.net(t, p, q_load, m) / self.capacity(p, m.acc)


def events(run, m, event) -> list:
    """The boundaries of the node's modes in ``m`` (``event`` is modes.event)."""
    S, P = run.P.supply, run.P
    ev = []
    if m.ps == "held":
        ev.append(event(lambda t, y: P.supply_net(t, y, m), +1, "ps_release"))
        return ev
    ev.append(event(lambda t, y: y[PS] - S.p_vap, -1, "ps_floor"))
    if m.pump == "full":
        ev.append(event(lambda t, y: y[PS] - S.p_c, +1, "pump_band"))
    elif m.pump == "band":
        ev.append(event(lambda t, y: y[PS] - S.p_c, -1, "pump_full"))
        ev.append(event(lambda t, y: y[PS] - S.p_cut, +1, "pump_cut"))
    else:
        ev.append(event(lambda t, y: y[PS] - S.p_cut, -1, "pump_band"))
    ev.append(event(lambda t, y: y[PS] - S.p_rv, +1 if m.relief == "shut" else -1,
                    "relief_open" if m.relief == "shut" else "relief_shut"))
    if S.V0 > 0.0:
        ev.append(event(lambda t, y: y[PS] - S.p0, +1 if m.acc == "empty" else -1,
                        "acc_gas" if m.acc == "empty" else "acc_empty"))
    return ev


_TAGS = {"pump_band": ("pump", "band"), "pump_full": ("pump", "full"),
         "pump_cut": ("pump", "cut"), "relief_open": ("relief", "open"),
         "relief_shut": ("relief", "shut"), "acc_gas": ("acc", "gas"),
         "acc_empty": ("acc", "empty")}

_BAND = 1e-6   # Pa: a value check trusts a mode this close to its boundary (event rounding)


def switch(run, t, y, m, fired):
    """New node modes after ``fired``; the others checked against p_s's value."""
    P, S = run.P, run.P.supply
    p = float(y[PS])
    changes = {}
    for tag in fired:
        if tag in _TAGS:
            part, mode = _TAGS[tag]
            changes[part] = mode
    by_value = S.regions(p)
    bounds = {"pump": {"full": (-math.inf, S.p_c), "band": (S.p_c, S.p_cut),
                       "cut": (S.p_cut, math.inf)},
              "relief": {"shut": (-math.inf, S.p_rv), "open": (S.p_rv, math.inf)},
              "acc": {"empty": (-math.inf, S.p0 if S.V0 > 0.0 else math.inf),
                      "gas": (S.p0, math.inf)}}
    for part in ("pump", "relief", "acc"):
        mode = changes.get(part, getattr(m, part))
        lo, hi = bounds[part][mode]
        if not lo - _BAND <= p <= hi + _BAND:
            mode = by_value[part]
        if mode != getattr(m, part):
            run.note(t, f"supply: {part} {getattr(m, part)} → {mode} at p_s = {p / 1e6:.6g} MPa")
        changes[part] = mode
    m = replace(m, **changes)
    if m.ps == "free" and ("ps_floor" in fired or p < S.p_vap):
        y[PS] = S.p_vap
        run.st.cavitation = True
        if P.supply_net(t, y, m) < 0.0:
            m = replace(m, ps="held")
            run.note(t, "p_s held at the vapour pressure")
    elif m.ps == "held" and ("ps_release" in fired or P.supply_net(t, y, m) > 0.0):
        m = replace(m, ps="free")
        run.note(t, "p_s leaves the vapour pressure")
    return m
