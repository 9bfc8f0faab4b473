"""Stepping a two-chamber drive through any distributor position (MODEL.md §7c).

The extend phase keeps each circuit's own fused stepper (:mod:`hydraulics.circuit`).
From the reversal on, the distributor's five paths (:mod:`hydraulics.valve`) are
whatever the spool makes them, so one stepper covers switching, retract and
neutral, for both motors:

    q(Δp, g) = g·Δp / (Δp² + p_cr²)^¼                        (eqs. 13, 14, 27, 28)
    Q_a = q(p_G − p1, g_s1) − q(p1 − p_T, g_1T) + q(p2 − p1, g_21)   net valve flow into 1
    Q_b = q(p2 − p_T, g_2T) − q(p_G − p2, g_s2) + q(p2 − p1, g_21)   net valve flow out of 2
    dp1/dt = (Q_a − D1·v − Z1 p1) / C1(x)                    (eqs. 10, 25; §7c)
    dp2/dt = (D2·v − Q_b − Z2 p2) / C2(x)                    (eqs. 11, 26; §7c)
    supply = q(p_G − p1, g_s1) + q(p_G − p2, g_s2)

D1, D2 are the drive's S1, S2 (linear, eq. 9) or D_m, D_m (rotary, eq. 23).  With
the linear extend paths this is eqs. 10–14 again, with the retract paths it is
§7c's retract circuit; a closed centre (all g = 0) leaves two sealed chambers,
a hydraulic spring that brakes the motor.
"""

from __future__ import annotations

import math

from .valve import ValveRamp

__all__ = ["ported_stepper", "RETRACT_PATHS"]

# The retract position of both drives: only source → 2 and 1 → tank open (§7c)
RETRACT_PATHS = (False, True, True, False, False)


def ported_stepper(circuit, ramp: ValveRamp):
    """``advance(t, dt, pos, vel, acc) -> (mean drive, p1, p2, q_supply)`` and ``sync()``.

    The same contract and the same RK4 as :meth:`hydraulics.circuit.Circuit._stepper`
    (pressures floored at each stage, Simpson's rule for the step-mean drive, the
    start-of-step flows for the record), with the conductances of ``ramp`` at
    each stage's time.  ``circuit.oil`` accumulates ∫ supply dt with the RK4 weights.

    A distributor that stands still in the retract position, or closed (most of a
    cycle), gets :func:`_retract_stepper`, the same equations with its two paths
    written out (both of conductance 0 for the closed centre).
    """
    if ramp.g_from == ramp.g_to:
        open_ = tuple(g > 0 for g in ramp.g_to)
        if open_ == RETRACT_PATHS:
            return _retract_stepper(circuit, ramp.g_to[1], ramp.g_to[2])
        if not any(open_):
            return _retract_stepper(circuit, 0.0, 0.0)     # closed centre: no flow at all
    return _general_stepper(circuit, ramp)


def _general_stepper(circuit, ramp: ValveRamp):
    src, c1, c2 = circuit.source, circuit.chamber1, circuit.chamber2
    pressure = src.pressure
    pcr2 = circuit.p_cr * circuit.p_cr
    p_T = circuit.tank_pressure
    D1, D2 = circuit.D1, circuit.D2
    C01, bl1, l1, s1 = c1.C0, c1.bLS, c1.l0, c1.sign
    C02, bl2, l2, s2 = c2.C0, c2.bLS, c2.l0, c2.sign
    Z1, Z2, pv1, pv2 = c1.Z, c2.Z, c1.p_vap, c2.p_vap
    g_end = ramp.g_to
    t_end = ramp.t_end
    sealed = not any(g_end)
    cond = ramp.conductances
    sqrt = math.sqrt
    p1, p2, cav, oil = circuit.p1, circuit.p2, circuit.cavitation, circuit.oil
    qs = qa = qb = 0.0

    def flows(pg, a, b, g):
        """(Q_a, Q_b, supply) for pressures a = p1, b = p2 and conductances g."""
        gs1, gs2, gt1, gt2, g21 = g
        qin = qout = sup = 0.0
        if gs1:
            d = pg - a
            q = gs1 * d / sqrt(sqrt(d * d + pcr2))
            qin += q
            sup += q
        if gs2:
            d = pg - b
            q = gs2 * d / sqrt(sqrt(d * d + pcr2))
            qout -= q
            sup += q
        if gt1:
            d = a - p_T
            qin -= gt1 * d / sqrt(sqrt(d * d + pcr2))
        if gt2:
            d = b - p_T
            qout += gt2 * d / sqrt(sqrt(d * d + pcr2))
        if g21:
            d = b - a
            q = g21 * d / sqrt(sqrt(d * d + pcr2))
            qin += q
            qout += q
        return qin, qout, sup

    def rates(tt, x, v, a, b, g):
        if sealed and tt >= t_end:
            qin = qout = sup = 0.0
        else:
            qin, qout, sup = flows(pressure(tt), a, b, g)
        C1 = C01 + bl1 * (l1 + s1 * x)
        if C1 < C01:
            C1 = C01
        C2 = C02 + bl2 * (l2 + s2 * x)
        if C2 < C02:
            C2 = C02
        da = (qin - D1 * v - Z1 * a) / C1
        db = (D2 * v - qout - Z2 * b) / C2
        if a <= pv1 and da < 0.0:
            da = 0.0
        if b <= pv2 and db < 0.0:
            db = 0.0
        return da, db, sup, qin, qout

    def advance(t, dt, x, v, acc):
        nonlocal p1, p2, cav, qs, qa, qb, oil
        h = 0.5 * dt
        if t >= t_end:
            g0 = gh = g1 = g_end
        else:
            g0, gh, g1 = cond(t), cond(t + h), cond(t + dt)
        xh, vh = x + v * h + 0.5 * acc * h * h, v + acc * h
        a1, b1, qs, qa, qb = rates(t, x, v, p1, p2, g0)
        p1b, p2b = p1 + h * a1, p2 + h * b1
        if p1b < pv1:
            p1b = pv1
        if p2b < pv2:
            p2b = pv2
        a2, b2, s2_, _, _ = rates(t + h, xh, vh, p1b, p2b, gh)
        p1c, p2c = p1 + h * a2, p2 + h * b2
        if p1c < pv1:
            p1c = pv1
        if p2c < pv2:
            p2c = pv2
        a3, b3, s3_, _, _ = rates(t + h, xh, vh, p1c, p2c, gh)
        p1d, p2d = p1 + dt * a3, p2 + dt * b3
        if p1d < pv1:
            p1d = pv1
        if p2d < pv2:
            p2d = pv2
        a4, b4, s4_, _, _ = rates(t + dt, x + v * dt + 0.5 * acc * dt * dt, v + acc * dt,
                                  p1d, p2d, g1)
        n1 = p1 + dt * (a1 + 2.0 * (a2 + a3) + a4) / 6.0
        n2 = p2 + dt * (b1 + 2.0 * (b2 + b3) + b4) / 6.0
        if n1 <= pv1:
            n1, cav = pv1, True
        if n2 <= pv2:
            n2, cav = pv2, True
        oil += dt * (qs + 2.0 * (s2_ + s3_) + s4_) / 6.0
        force = (D1 * (p1 + 2.0 * (p1b + p1c) + n1) - D2 * (p2 + 2.0 * (p2b + p2c) + n2)) / 6.0
        start1, start2 = p1, p2
        p1, p2 = n1, n2
        return force, start1, start2, qs

    def sync():
        circuit.p1, circuit.p2, circuit.cavitation = p1, p2, cav
        circuit.q_supply, circuit.qa, circuit.qb = qs, qa, qb
        circuit.oil = oil

    return advance, sync


def _retract_stepper(circuit, g_s2: float, g_t1: float):
    """The ported stepper for the standing retract position, fused (see LinearCircuit._stepper):

        dp1/dt = (−q(p1 − p_T, g_1T) − D1·v − Z1 p1) / C1(x)
        dp2/dt = ( q(p_G − p2, g_s2) + D2·v − Z2 p2) / C2(x),   supply = q(p_G − p2, g_s2)

    Same arithmetic as :func:`_general_stepper` with those two paths open, up to the
    order of additions (a test holds the two equal to rounding).
    """
    src, c1, c2 = circuit.source, circuit.chamber1, circuit.chamber2
    p_mean, p_amp, w = src.p_mean, src.p_amp, 2.0 * math.pi * src.frequency
    pcr2 = circuit.p_cr * circuit.p_cr
    p_T = circuit.tank_pressure
    D1, D2 = circuit.D1, circuit.D2
    C01, bl1, l1, s1 = c1.C0, c1.bLS, c1.l0, c1.sign
    C02, bl2, l2, s2 = c2.C0, c2.bLS, c2.l0, c2.sign
    Z1, Z2, pv1, pv2 = c1.Z, c2.Z, c1.p_vap, c2.p_vap
    sqrt, sin = math.sqrt, math.sin
    p1, p2, cav, oil = circuit.p1, circuit.p2, circuit.cavitation, circuit.oil
    qs = qa = qb = 0.0

    def advance(t, dt, x, v, acc):
        nonlocal p1, p2, cav, qs, qa, qb, oil
        h = 0.5 * dt
        xh, vh = x + v * h + 0.5 * acc * h * h, v + acc * h
        xe, ve = x + v * dt + 0.5 * acc * dt * dt, v + acc * dt
        # eq. 15 at the stage times (PulsatingSource.pressure, inlined)
        g0 = p_mean + p_amp * sin(w * t)
        gh = p_mean + p_amp * sin(w * (t + h))
        ge = p_mean + p_amp * sin(w * (t + dt))
        C1 = C01 + bl1 * (l1 + s1 * x)
        C1 = C1 if C1 > C01 else C01
        C2 = C02 + bl2 * (l2 + s2 * x)
        C2 = C2 if C2 > C02 else C02
        C1h = C01 + bl1 * (l1 + s1 * xh)
        C1h = C1h if C1h > C01 else C01
        C2h = C02 + bl2 * (l2 + s2 * xh)
        C2h = C2h if C2h > C02 else C02
        C1e = C01 + bl1 * (l1 + s1 * xe)
        C1e = C1e if C1e > C01 else C01
        C2e = C02 + bl2 * (l2 + s2 * xe)
        C2e = C2e if C2e > C02 else C02
        # stage 1 (its flows are the step's record)
        d = g0 - p2
        qs = g_s2 * d / sqrt(sqrt(d * d + pcr2))
        d = p1 - p_T
        q_t = g_t1 * d / sqrt(sqrt(d * d + pcr2))
        qa, qb = -q_t, -qs
        a1 = (-q_t - D1 * v - Z1 * p1) / C1
        b1 = (qs + D2 * v - Z2 * p2) / C2
        if p1 <= pv1 and a1 < 0.0:
            a1 = 0.0
        if p2 <= pv2 and b1 < 0.0:
            b1 = 0.0
        p1b, p2b = p1 + h * a1, p2 + h * b1
        if p1b < pv1:
            p1b = pv1
        if p2b < pv2:
            p2b = pv2
        # stage 2
        d = gh - p2b
        q_b = g_s2 * d / sqrt(sqrt(d * d + pcr2))
        d = p1b - p_T
        q_t = g_t1 * d / sqrt(sqrt(d * d + pcr2))
        a2 = (-q_t - D1 * vh - Z1 * p1b) / C1h
        b2 = (q_b + D2 * vh - Z2 * p2b) / C2h
        if p1b <= pv1 and a2 < 0.0:
            a2 = 0.0
        if p2b <= pv2 and b2 < 0.0:
            b2 = 0.0
        p1c, p2c = p1 + h * a2, p2 + h * b2
        if p1c < pv1:
            p1c = pv1
        if p2c < pv2:
            p2c = pv2
        # stage 3
        d = gh - p2c
        q_c = g_s2 * d / sqrt(sqrt(d * d + pcr2))
        d = p1c - p_T
        q_t = g_t1 * d / sqrt(sqrt(d * d + pcr2))
        a3 = (-q_t - D1 * vh - Z1 * p1c) / C1h
        b3 = (q_c + D2 * vh - Z2 * p2c) / C2h
        if p1c <= pv1 and a3 < 0.0:
            a3 = 0.0
        if p2c <= pv2 and b3 < 0.0:
            b3 = 0.0
        p1d, p2d = p1 + dt * a3, p2 + dt * b3
        if p1d < pv1:
            p1d = pv1
        if p2d < pv2:
            p2d = pv2
        # stage 4
        d = ge - p2d
        q_d = g_s2 * d / sqrt(sqrt(d * d + pcr2))
        d = p1d - p_T
        q_t = g_t1 * d / sqrt(sqrt(d * d + pcr2))
        a4 = (-q_t - D1 * ve - Z1 * p1d) / C1e
        b4 = (q_d + D2 * ve - Z2 * p2d) / C2e
        if p1d <= pv1 and a4 < 0.0:
            a4 = 0.0
        if p2d <= pv2 and b4 < 0.0:
            b4 = 0.0
        n1 = p1 + dt * (a1 + 2.0 * (a2 + a3) + a4) / 6.0
        n2 = p2 + dt * (b1 + 2.0 * (b2 + b3) + b4) / 6.0
        if n1 <= pv1:
            n1, cav = pv1, True
        if n2 <= pv2:
            n2, cav = pv2, True
        oil += dt * (qs + 2.0 * (q_b + q_c) + q_d) / 6.0
        force = (D1 * (p1 + 2.0 * (p1b + p1c) + n1) - D2 * (p2 + 2.0 * (p2b + p2c) + n2)) / 6.0
        start1, start2 = p1, p2
        p1, p2 = n1, n2
        return force, start1, start2, qs

    def sync():
        circuit.p1, circuit.p2, circuit.cavitation = p1, p2, cav
        circuit.q_supply, circuit.qa, circuit.qb = qs, qa, qb
        circuit.oil = oil

    return advance, sync
