"""The pressure-compensated axial piston pump with flow ripple (MODEL.md §8)."""

from __future__ import annotations

import math

from ._checks import ParameterError, real

__all__ = ["CompensatedPump"]


class CompensatedPump:
    """Q_p = Q_max·(1 + a_p sin 2π f_p t)·clip((p_c + Δp_c − p)/Δp_c, 0, 1)   (MODEL.md §8).

    Below the compensator setting ``p_c`` the swash plate is at full angle and
    the pump delivers Q_max; over the band ``Δp_c`` the compensator swivels it
    back linearly, to zero delivery at the cut-off (dead-head) pressure
    p_c + Δp_c.  The ripple ``a_p`` modulates whatever the swash plate gives,
    so a pump held at cut-off is quiet.  The compensator is taken as
    instantaneous (no swash-plate dynamics): its band is a conductance
    Q_max/Δp_c that the supply node sees as a resistance to tank.

    Parameters (SI): ``q_max`` [m³/s] > 0, ``p_c`` [Pa] ≥ 0, ``dp_c`` [Pa] > 0,
    ``ripple`` a_p in [0, 1] (1: the delivery touches zero once a period),
    ``frequency`` f_p [Hz] ≥ 0 (> 0 when a_p > 0).
    """

    __slots__ = ("q_max", "p_c", "dp_c", "ripple", "frequency", "_w")

    def __init__(self, q_max: float, p_c: float, dp_c: float, ripple: float = 0.0,
                 frequency: float = 0.0):
        self.q_max = real("pump q_max", q_max, low=0.0, low_open=True, unit="m³/s")
        self.p_c = real("pump compensator setting p_c", p_c, low=0.0, unit="Pa")
        self.dp_c = real("pump compensator band Δp_c", dp_c, low=0.0, low_open=True, unit="Pa")
        self.ripple = real("pump ripple a_p", ripple, low=0.0, high=1.0)
        self.frequency = real("pump ripple frequency f_p", frequency, low=0.0, unit="Hz")
        if self.ripple > 0.0 and self.frequency == 0.0:
            raise ParameterError(f"pump ripple a_p = {self.ripple:g} needs a ripple frequency "
                                 f"f_p > 0", "pump ripple frequency f_p")
        self._w = 2.0 * math.pi * self.frequency

    @property
    def cutoff_pressure(self) -> float:
        """p_c + Δp_c [Pa]: the dead-head pressure, where the delivery reaches zero."""
        return self.p_c + self.dp_c

    def fraction(self, p: float) -> float:
        """The swash-plate fraction clip((p_c + Δp_c − p)/Δp_c, 0, 1)."""
        s = (self.p_c + self.dp_c - p) / self.dp_c
        return 0.0 if s <= 0.0 else (1.0 if s >= 1.0 else s)

    def modulation(self, t: float) -> float:
        """1 + a_p sin 2π f_p t: the ripple factor."""
        return 1.0 + self.ripple * math.sin(self._w * t)

    def flow(self, t: float, p: float) -> float:
        """Delivery Q_p [m³/s] at time ``t`` against the outlet pressure ``p`` [Pa]."""
        return self.q_max * self.modulation(t) * self.fraction(p)

    def mean_flow(self, p: float) -> float:
        """Q_max·clip(…): the delivery averaged over a ripple period at constant ``p``."""
        return self.q_max * self.fraction(p)

    def conductance(self, t: float, p: float) -> float:
        """−∂Q_p/∂p [m³/(s·Pa)]: Q_max(1 + a_p sin)/Δp_c inside the band, 0 outside."""
        if self.p_c < p < self.p_c + self.dp_c:
            return self.q_max * self.modulation(t) / self.dp_c
        return 0.0

    @property
    def max_conductance(self) -> float:
        """Q_max(1 + a_p)/Δp_c: the stiffest the compensator makes the node."""
        return self.q_max * (1.0 + self.ripple) / self.dp_c

    def pressure_for(self, q: float) -> float:
        """The pressure at which the ripple-free delivery is ``q`` (0 ≤ q ≤ Q_max)."""
        if not 0.0 <= q <= self.q_max:
            raise ValueError(f"flow {q:g} m³/s outside the pump's 0…{self.q_max:g} m³/s")
        return self.p_c + self.dp_c * (1.0 - q / self.q_max)
