"""The three-position distributor of the rotary drive (MODEL.md §3b)."""

from __future__ import annotations

import math

__all__ = ["Distributor"]


class Distributor:
    """Inlet and outlet resistances that fall from their start values to full opening.

    The opening area grows linearly in time over ``opening_time``, so the
    orifice conductance 1/√R (∝ area) is interpolated linearly:
    1/√R(t) = 1/√R_start + (1/√R_open − 1/√R_start)·min(t/t_open, 1).
    """

    __slots__ = ("R1_start", "R2_start", "R1_open", "R2_open", "opening_time",
                 "g1_start", "g2_start", "g1_gain", "g2_gain")

    def __init__(self, R1_start: float, R2_start: float, R1_open: float, R2_open: float,
                 opening_time: float):
        if min(R1_start, R2_start, R1_open, R2_open) <= 0 or opening_time < 0:
            raise ValueError("distributor needs R > 0 and opening_time ≥ 0")
        self.R1_start, self.R2_start = R1_start, R2_start
        self.R1_open, self.R2_open = R1_open, R2_open
        self.opening_time = opening_time
        # 1/√R at the start, and what the full opening adds to it
        self.g1_start = 1.0 / math.sqrt(R1_start)
        self.g2_start = 1.0 / math.sqrt(R2_start)
        self.g1_gain = 1.0 / math.sqrt(R1_open) - self.g1_start
        self.g2_gain = 1.0 / math.sqrt(R2_open) - self.g2_start

    def opening(self, t: float) -> float:
        """Opening fraction 0…1 at time t (1 at once if opening_time = 0)."""
        if t <= 0.0:
            return 0.0 if self.opening_time > 0 else 1.0
        if t >= self.opening_time:
            return 1.0
        return t / self.opening_time

    def conductances(self, t: float) -> tuple[float, float]:
        """(1/√R1(t), 1/√R2(t)) [m³/(s·Pa^½)]."""
        s = self.opening(t)
        return self.g1_start + self.g1_gain * s, self.g2_start + self.g2_gain * s

    def resistances(self, t: float) -> tuple[float, float]:
        """(R1(t), R2(t)) [Pa·s²/m⁶]."""
        g1, g2 = self.conductances(t)
        return 1.0 / (g1 * g1), 1.0 / (g2 * g2)
