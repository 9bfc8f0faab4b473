"""A compressible oil volume: the pressure equation of one motor chamber."""

from __future__ import annotations

__all__ = ["Chamber"]


class Chamber:
    """dp/dt = (Q_in − Q_out − Z·p) / C(x)   (eqs. 10, 11, 25, 26).

    The capacity grows with the oil column the piston uncovers:
    C(x) = C0 + b_L·S·(l0 + s·x), with ``s = +1`` for the cap side (l0 = 0,
    eq. 10's C1 = C01 + b_L S1 x) and ``s = −1`` for the rod side (l0 = h,
    eq. 11's C2 = C02 + b_L S2 (h − x)).  A rotary motor's chambers have
    ``b_L·S = 0``: a constant capacity.

    The pressure never goes below the vapour pressure ``p_vap``: the oil
    cavitates and the pressure is held there while the net inflow is negative.
    """

    __slots__ = ("C0", "bLS", "l0", "sign", "Z", "p_vap")

    def __init__(self, C0: float, bLS: float = 0.0, l0: float = 0.0, sign: float = 1.0,
                 Z: float = 0.0, p_vap: float = -1e5):
        if not C0 > 0:
            raise ValueError("chamber needs C0 > 0")
        self.C0 = C0
        self.bLS = bLS
        self.l0 = l0
        self.sign = sign
        self.Z = Z
        self.p_vap = p_vap

    def capacity(self, x: float) -> float:
        """C(x) [m³/Pa]; never below C0 even if x strays past the stroke."""
        c = self.C0 + self.bLS * (self.l0 + self.sign * x)
        return c if c > self.C0 else self.C0

    def rate(self, p: float, q_net: float, x: float) -> float:
        """dp/dt [Pa/s] for a net inflow ``q_net`` [m³/s] at piston position ``x``."""
        dp = (q_net - self.Z * p) / self.capacity(x)
        if p <= self.p_vap and dp < 0.0:
            return 0.0
        return dp

    def floor(self, p: float) -> float:
        """The pressure after the vapour floor is applied."""
        return p if p > self.p_vap else self.p_vap
