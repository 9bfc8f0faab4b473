"""The orifice law with a laminar core (MODEL.md §3; eqs. 13, 14, 27, 28)."""

from __future__ import annotations

import math

__all__ = ["Orifice", "orifice_flow"]


def orifice_flow(dp: float, R: float, p_cr: float) -> float:
    """q = Δp / (√R (Δp² + p_cr²)^¼).

    For |Δp| ≫ p_cr this is the paper's sgn(Δp)·√(|Δp|/R); near Δp = 0 it is
    linear with the finite slope 1/(√R √p_cr), so the pressure equations stay
    Lipschitz where the square root law has an infinite slope.
    """
    return dp / (math.sqrt(R) * math.sqrt(math.sqrt(dp * dp + p_cr * p_cr)))


class Orifice:
    """A fixed resistance R [Pa·s²/m⁶] with the regularised law."""

    __slots__ = ("R", "p_cr", "_k", "_pcr2")

    def __init__(self, R: float, p_cr: float):
        if not (R > 0 and p_cr > 0):
            raise ValueError("orifice needs R > 0 and p_cr > 0")
        self.R = R
        self.p_cr = p_cr
        self._k = 1.0 / math.sqrt(R)
        self._pcr2 = p_cr * p_cr

    def flow(self, dp: float) -> float:
        """Volume flow [m³/s] driven by the pressure drop ``dp`` [Pa]."""
        return self._k * dp / math.sqrt(math.sqrt(dp * dp + self._pcr2))

    def conductance(self, dp: float) -> float:
        """dq/dΔp [m³/(s·Pa)], the linearised conductance at ``dp``."""
        s = dp * dp + self._pcr2
        # d/dΔp [Δp s^(-1/4)] = s^(-1/4) - Δp² s^(-5/4) / 2
        return self._k * (s - 0.5 * dp * dp) / (s * math.sqrt(math.sqrt(s)))

    @property
    def max_conductance(self) -> float:
        """The slope at Δp = 0, the largest the law has (sets the stiffest rate)."""
        return self._k / math.sqrt(self.p_cr)
