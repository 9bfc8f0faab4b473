"""A drive fed by the supply node instead of eq. 15 (MODEL.md §8, ``source.kind = "pump"``).

The node's pressure p_s is the circuit's p_G, and it is one more state in the
same RK4 step as the chambers: at each stage the distributor's paths
(:mod:`hydraulics.valve`, conductances g) give

    Q_a = q(p_s − p1, g_s1) − q(p1 − p_T, g_1T) + q(p2 − p1, g_21)   net flow into 1
    Q_b = q(p2 − p_T, g_2T) − q(p_s − p2, g_s2) + q(p2 − p1, g_21)   net flow out of 2
    Q_load = q(p_s − p1, g_s1) + q(p_s − p2, g_s2)      (§3a Q_G, §3b Q_1, §7c Q_2in)
    dp1/dt = (Q_a − D1·v − Z1 p1) / C1(x),   dp2/dt = (D2·v − Q_b − Z2 p2) / C2(x)
    dp_s/dt = (Q_p(t, p_s) − Q_load − Q_rv(p_s)) / (C_line + C_acc(p_s))          (§8)

for every distributor position: extend (regenerative, differential or rotary,
whose opening ramps in time), switching, retract, neutral.  One stepper for all,
so the extend phase costs more than the fused eq. 15 steppers; ``bench`` reports it.
"""

from __future__ import annotations

import math

from .accumulator import ATMOSPHERE
from .circuit import LinearCircuit, RotaryCircuit
from .differential import DifferentialCircuit
from .supply import SupplyNode

__all__ = ["supplied_stepper", "circuit_from_config"]


def circuit_from_config(cfg):
    """The drive of a configuration: motor, linear circuit, and the §8 supply if a pump."""
    if cfg["motor"] == "rotary":
        circuit = RotaryCircuit.from_config(cfg)
    elif cfg.get("linear.circuit", "regenerative") == "differential":
        circuit = DifferentialCircuit.from_config(cfg)
    else:
        circuit = LinearCircuit.from_config(cfg)
    if cfg.get("source.kind", "pressure") == "pump":
        circuit.attach_supply(SupplyNode.from_config(cfg))
    return circuit


def supplied_stepper(circuit, cond, constant: bool):
    """``advance(t, dt, pos, vel, acc) -> (drive, p1, p2, Q_load, p_s, Q_p)`` and ``sync()``.

    The RK4 of :meth:`hydraulics.circuit.Circuit._stepper` (stage pressures floored,
    Simpson's rule for the step-mean drive, start-of-step values for the record)
    on (p1, p2, p_s).  ``cond(t)`` gives the five path conductances at t;
    ``constant``: they do not change (evaluated once).  The node's oil books
    (``v_pump``, ``v_load``, ``v_relief``) and ``circuit.oil`` (∫ Q_load dt) get the
    RK4 weights.
    """
    node = circuit.supply
    c1, c2 = circuit.chamber1, circuit.chamber2
    pcr2 = circuit.p_cr * circuit.p_cr
    p_T = circuit.tank_pressure
    D1, D2 = circuit.D1, circuit.D2
    C01, bl1, l1, s1 = c1.C0, c1.bLS, c1.l0, c1.sign
    C02, bl2, l2, s2 = c2.C0, c2.bLS, c2.l0, c2.sign
    Z1, Z2, pv1, pv2 = c1.Z, c2.Z, c1.p_vap, c2.p_vap
    # the node's laws (SupplyNode.fused_rate, inlined: a test holds the two equal)
    pump, accu = node.pump, node.accumulator
    q_max, p_top, dp_c = pump.q_max, pump.cutoff_pressure, pump.dp_c
    a_p, w_p = pump.ripple, 2.0 * math.pi * pump.frequency
    p_rv, R_rv = node.relief.p_rv, node.relief.R_rv
    V0, p0a, inv_n = accu.V0, accu.p0 + ATMOSPHERE, 1.0 / accu.n
    C_line, pvs = node.C_line, node.p_vap
    sqrt, sin = math.sqrt, math.sin
    g_fixed = tuple(cond(0.0)) if constant else None
    p1, p2, ps = circuit.p1, circuit.p2, node.p
    cav, cav_s, oil = circuit.cavitation, node.cavitation, circuit.oil
    v_pump, v_load, v_relief = node.v_pump, node.v_load, node.v_relief
    qs = qa = qb = qp = 0.0

    def rates(tt, x, v, a, b, s, g):
        gs1, gs2, gt1, gt2, g21 = g
        qin = qout = sup = 0.0
        if gs1:
            d = s - a
            q = gs1 * d / sqrt(sqrt(d * d + pcr2))                   # eqs. 13, 27 from p_s
            qin += q
            sup += q
        if gs2:
            d = s - b
            q = gs2 * d / sqrt(sqrt(d * d + pcr2))                   # §7c Q_2in from p_s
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
            q = g21 * d / sqrt(sqrt(d * d + pcr2))                   # eq. 14
            qin += q
            qout += q
        C1 = C01 + bl1 * (l1 + s1 * x)
        if C1 < C01:
            C1 = C01
        C2 = C02 + bl2 * (l2 + s2 * x)
        if C2 < C02:
            C2 = C02
        da = (qin - D1 * v - Z1 * a) / C1                             # eqs. 10, 25
        db = (D2 * v - qout - Z2 * b) / C2                            # eqs. 11, 26
        if a <= pv1 and da < 0.0:
            da = 0.0
        if b <= pv2 and db < 0.0:
            db = 0.0
        f = (p_top - s) / dp_c                                        # compensator (§8)
        f = 0.0 if f <= 0.0 else (1.0 if f >= 1.0 else f)
        q_p = q_max * (1.0 + a_p * sin(w_p * tt)) * f                 # Q_p with ripple (§8)
        q_rv = (s - p_rv) / R_rv if s > p_rv else 0.0                 # relief (§8)
        pa = s + ATMOSPHERE
        C = C_line + (V0 * (p0a / pa) ** inv_n * inv_n / pa if pa > p0a else 0.0)  # C_acc
        ds = (q_p - sup - q_rv) / C                                   # the node (§8)
        if s <= pvs and ds < 0.0:
            ds = 0.0
        return da, db, ds, sup, q_p, q_rv, qin, qout

    def advance(t, dt, x, v, acc):
        nonlocal p1, p2, ps, cav, cav_s, oil, v_pump, v_load, v_relief, qs, qa, qb, qp
        h = 0.5 * dt
        if g_fixed is not None:
            g0 = gh = g1 = g_fixed
        else:
            g0, gh, g1 = cond(t), cond(t + h), cond(t + dt)
        xh, vh = x + v * h + 0.5 * acc * h * h, v + acc * h
        a1, b1, c1_, qs, qp, r1, qa, qb = rates(t, x, v, p1, p2, ps, g0)
        p1b, p2b, psb = p1 + h * a1, p2 + h * b1, ps + h * c1_
        p1b = pv1 if p1b < pv1 else p1b
        p2b = pv2 if p2b < pv2 else p2b
        psb = pvs if psb < pvs else psb
        a2, b2, c2_, l2_, qp2, r2, _, _ = rates(t + h, xh, vh, p1b, p2b, psb, gh)
        p1c, p2c, psc = p1 + h * a2, p2 + h * b2, ps + h * c2_
        p1c = pv1 if p1c < pv1 else p1c
        p2c = pv2 if p2c < pv2 else p2c
        psc = pvs if psc < pvs else psc
        a3, b3, c3_, l3_, qp3, r3, _, _ = rates(t + h, xh, vh, p1c, p2c, psc, gh)
        p1d, p2d, psd = p1 + dt * a3, p2 + dt * b3, ps + dt * c3_
        p1d = pv1 if p1d < pv1 else p1d
        p2d = pv2 if p2d < pv2 else p2d
        psd = pvs if psd < pvs else psd
        a4, b4, c4_, l4_, qp4, r4, _, _ = rates(t + dt, x + v * dt + 0.5 * acc * dt * dt,
                                                 v + acc * dt, p1d, p2d, psd, g1)
        w = dt / 6.0
        n1 = p1 + w * (a1 + 2.0 * (a2 + a3) + a4)
        n2 = p2 + w * (b1 + 2.0 * (b2 + b3) + b4)
        ns = ps + w * (c1_ + 2.0 * (c2_ + c3_) + c4_)
        if n1 <= pv1:
            n1, cav = pv1, True
        if n2 <= pv2:
            n2, cav = pv2, True
        if ns <= pvs:
            ns, cav_s = pvs, True
        dv = w * (qs + 2.0 * (l2_ + l3_) + l4_)
        oil += dv
        v_load += dv
        v_pump += w * (qp + 2.0 * (qp2 + qp3) + qp4)
        v_relief += w * (r1 + 2.0 * (r2 + r3) + r4)
        force = (D1 * (p1 + 2.0 * (p1b + p1c) + n1) - D2 * (p2 + 2.0 * (p2b + p2c) + n2)) / 6.0
        out = (force, p1, p2, qs, ps, qp)
        p1, p2, ps = n1, n2, ns
        return out

    def sync():
        circuit.p1, circuit.p2, circuit.cavitation = p1, p2, cav
        circuit.q_supply, circuit.qa, circuit.qb = qs, qa, qb
        circuit.oil = oil
        node.p, node.cavitation = ps, cav_s
        node.v_pump, node.v_load, node.v_relief = v_pump, v_load, v_relief
        circuit.q_pump = qp

    return advance, sync
