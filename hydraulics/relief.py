"""The relief valve that caps the supply pressure (MODEL.md §8)."""

from __future__ import annotations

from ._checks import real

__all__ = ["ReliefValve"]


class ReliefValve:
    """Q_rv = max(0, p − p_rv)/R_rv   (MODEL.md §8: linear above cracking).

    ``cracking_pressure`` p_rv [Pa] > 0 (gauge); ``resistance`` R_rv
    [Pa·s/m³] > 0, the override: the valve passes a flow q at p_rv + q·R_rv.
    A direct-acting valve's pressure–flow line above cracking is close to
    linear, which is why its law is linear rather than a square-root orifice.
    """

    __slots__ = ("p_rv", "R_rv")

    def __init__(self, cracking_pressure: float, resistance: float):
        self.p_rv = real("relief cracking pressure p_rv", cracking_pressure, low=0.0,
                         low_open=True, unit="Pa")
        self.R_rv = real("relief resistance R_rv", resistance, low=0.0, low_open=True,
                         unit="Pa·s/m³")

    def flow(self, p: float) -> float:
        """Flow to tank [m³/s] at the inlet pressure ``p`` [Pa]."""
        d = p - self.p_rv
        return d / self.R_rv if d > 0.0 else 0.0

    def conductance(self, p: float) -> float:
        """∂Q_rv/∂p [m³/(s·Pa)]: 1/R_rv when open, 0 when closed."""
        return 1.0 / self.R_rv if p > self.p_rv else 0.0

    @property
    def max_conductance(self) -> float:
        return 1.0 / self.R_rv

    def pressure_at(self, q: float) -> float:
        """The inlet pressure at which the open valve passes ``q`` ≥ 0: p_rv + q R_rv."""
        if q < 0.0:
            raise ValueError(f"relief flow {q:g} m³/s must be ≥ 0")
        return self.p_rv + q * self.R_rv
