"""The original linear design: a plain differential cylinder, no regeneration (MODEL.md §8).

The paper's remark — "the linear hydraulic motor applied in the original ramming
device design has failed to achieve the ramming velocity at given pressures and
flows" — is about this circuit.  Extending, the source feeds the cap side through
R1 and the rod side drains to the tank through R2 (instead of back into the cap
side, §3a):

    Q_G = q(p_G − p1, R1)                  source → cap side   (eq. 13)
    Q_2 = q(p2 − p_T, R2)                  rod side → tank     (eq. 14 with p_T, as §8 says)
    dp1/dt = (Q_G − S1 ẋ_r − Z1 p1) / C1   (eq. 10 without the regenerated Q_2)
    dp2/dt = (S2 ẋ_r − Q_2 − Z2 p2) / C2   (eq. 11)
    F_RAM  = p1 S1 − p2 S2                 (eq. 9)

So the pump must deliver S1 ẋ_r (not (S1 − S2) ẋ_r): the flow-limited speed is
Q_max/S1.  In steady motion against a load F (incompressible, |Δp| ≫ p_cr)
S1 p_G − (R1 S1³ + R2 S2³) v² − b_D v − F = 0 (:func:`steady_speed`).  The
retract path is §7c's, the same two-position distributor's other position.
"""

from __future__ import annotations

import math

from .circuit import Circuit, LinearCircuit
from .valve import conductance

__all__ = ["DifferentialCircuit", "steady_speed"]


def steady_speed(p_G: float, S1: float, S2: float, R1: float, R2: float, load: float = 0.0,
                 damping: float = 0.0) -> float:
    """The positive root v of S1 p_G − (R1 S1³ + R2 S2³) v² − b v − F = 0 [m/s] (0 if none)."""
    a = R1 * S1 ** 3 + R2 * S2 ** 3
    c = S1 * p_G - load
    if c <= 0.0:
        return 0.0
    return (-damping + math.sqrt(damping * damping + 4.0 * a * c)) / (2.0 * a)


class DifferentialCircuit(LinearCircuit):
    """MODEL.md §8's ``linear.circuit = "differential"``: source → cap (R1), rod → tank (R2).

    Same geometry, capacities and keys as :class:`~hydraulics.circuit.LinearCircuit`;
    only the extend paths differ.  Steps on the generic RK4 of
    :meth:`Circuit._stepper` (the regenerative circuit's fused stepper is its own).
    """

    def _stepper(self):
        return Circuit._stepper(self)

    def extend_conductances(self, t: float) -> tuple[float, ...]:
        # valve.PATHS order: source_1, source_2, 1_tank, 2_tank, 2_1
        return (conductance(self.orifice1.R), 0.0, 0.0, conductance(self.orifice2.R), 0.0)

    def _fused_rates(self):
        """The pressure equations of the module docstring as one closure over floats."""
        src, o1, o2, c1, c2 = self.source, self.orifice1, self.orifice2, self.chamber1, \
            self.chamber2
        p_mean, p_amp, w = src.p_mean, src.p_amp, 2.0 * math.pi * src.frequency
        k1, k2 = 1.0 / math.sqrt(o1.R), 1.0 / math.sqrt(o2.R)
        pcr2 = o1.p_cr * o1.p_cr
        S1, S2, p_T = self.S1, self.S2, self.tank_pressure
        C01, b1, C02, b2, h = c1.C0, c1.bLS, c2.C0, c2.bLS, c2.l0
        Z1, Z2, pv1, pv2 = c1.Z, c2.Z, c1.p_vap, c2.p_vap
        sqrt, sin = math.sqrt, math.sin

        def rates(t, x, v, p1, p2):
            """(dp1/dt, dp2/dt, Q_G, Q_G, Q_2)."""
            d_g = p_mean + p_amp * sin(w * t) - p1                    # eq. 15
            q_g = k1 * d_g / sqrt(sqrt(d_g * d_g + pcr2))             # eq. 13: source → cap
            d_2 = p2 - p_T
            q_2 = k2 * d_2 / sqrt(sqrt(d_2 * d_2 + pcr2))             # eq. 14: rod → tank
            C1 = C01 + b1 * x
            if C1 < C01:
                C1 = C01
            C2 = C02 + b2 * (h - x)
            if C2 < C02:
                C2 = C02
            dp1 = (q_g - S1 * v - Z1 * p1) / C1                      # eq. 10, no regeneration
            dp2 = (S2 * v - q_2 - Z2 * p2) / C2                      # eq. 11
            if p1 <= pv1 and dp1 < 0.0:
                dp1 = 0.0
            if p2 <= pv2 and dp2 < 0.0:
                dp2 = 0.0
            return dp1, dp2, q_g, q_g, q_2

        return rates
