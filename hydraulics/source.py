"""The pump and accumulator as a pulsating pressure source (eq. 15)."""

from __future__ import annotations

import math

__all__ = ["PulsatingSource"]


class PulsatingSource:
    """p_G(t) = p_mean + p_amp·sin(2π f_p t)  (eq. 15; the paper's "30pt" is 30πt)."""

    __slots__ = ("p_mean", "p_amp", "frequency", "_w")

    def __init__(self, p_mean: float, p_amp: float = 0.0, frequency: float = 0.0):
        self.p_mean = p_mean
        self.p_amp = p_amp
        self.frequency = frequency
        self._w = 2.0 * math.pi * frequency

    def pressure(self, t: float) -> float:
        return self.p_mean + self.p_amp * math.sin(self._w * t)
