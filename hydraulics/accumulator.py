"""The gas-charged (bladder) accumulator, polytropic gas law (MODEL.md §8)."""

from __future__ import annotations

from ._checks import real

__all__ = ["ATMOSPHERE", "Accumulator"]

ATMOSPHERE = 1e5   # Pa: gauge → absolute (MODEL.md §8: "a" marks p + 1e5)


class Accumulator:
    """A gas volume V_0 precharged to p_0 (gauge) that takes oil above p_0.

    The gas follows p_a·V_gas^n = p_0a·V_0^n (absolute pressures, n the
    polytropic exponent: 1 isothermal, 1.4 adiabatic nitrogen, 1.67 a
    monatomic gas), so above the precharge

        V_gas(p) = V_0 (p_0a / p_a)^(1/n),   V_oil(p) = V_0 − V_gas(p)
        C_acc(p) = dV_oil/dp = V_0 p_0a^(1/n) / (n p_a^(1/n + 1)) = V_gas/(n p_a)   (§8)

    and below it the bladder lies on the poppet: V_oil = 0, C_acc = 0.
    ``oil_volume`` is the state the supply node's conservation check uses.

    Parameters (SI): ``volume`` V_0 [m³] ≥ 0 (0: no accumulator), ``precharge``
    p_0 [Pa] > 0 gauge, ``exponent`` n in [1, 1.67].
    """

    __slots__ = ("V0", "p0", "n", "_p0a", "_inv_n")

    def __init__(self, volume: float, precharge: float, exponent: float = 1.4):
        self.V0 = real("accumulator volume V_0", volume, low=0.0, unit="m³")
        self.p0 = real("accumulator precharge p_0", precharge, low=0.0, low_open=True,
                       unit="Pa")
        self.n = real("accumulator polytropic exponent n", exponent, low=1.0, high=1.67)
        self._p0a = self.p0 + ATMOSPHERE
        self._inv_n = 1.0 / self.n

    def gas_volume(self, p: float) -> float:
        """V_gas [m³] at the oil pressure ``p`` [Pa gauge]."""
        pa = p + ATMOSPHERE
        if pa <= self._p0a:
            return self.V0
        return self.V0 * (self._p0a / pa) ** self._inv_n

    def oil_volume(self, p: float) -> float:
        """V_oil = V_0 − V_gas [m³]: the oil held at ``p``."""
        return self.V0 - self.gas_volume(p)

    def capacity(self, p: float) -> float:
        """C_acc = dV_oil/dp [m³/Pa] (MODEL.md §8); 0 at and below the precharge."""
        pa = p + ATMOSPHERE
        if pa <= self._p0a:
            return 0.0
        return self.V0 * (self._p0a / pa) ** self._inv_n * self._inv_n / pa

    def pressure_for_oil(self, v_oil: float) -> float:
        """The pressure [Pa gauge] at which the accumulator holds ``v_oil`` (0 ≤ v < V_0)."""
        if not 0.0 <= v_oil < self.V0:
            raise ValueError(f"oil volume {v_oil:g} m³ outside 0…{self.V0:g} m³")
        if v_oil == 0.0:
            return self.p0
        return self._p0a * (self.V0 / (self.V0 - v_oil)) ** self.n - ATMOSPHERE

    def delivered(self, p_high: float, p_low: float) -> float:
        """Oil [m³] the accumulator gives up as its pressure falls from p_high to p_low."""
        return self.oil_volume(p_high) - self.oil_volume(p_low)
