"""Parameters in people's units, for the printed summary and the report."""

from __future__ import annotations

import math

from ..config import param
from .parameters import SYMBOLS

__all__ = ["shown", "value_text", "ci_text", "symbol"]

# key -> (unit shown, factor from SI)
_SHOWN = {
    "mechanics.linkage_stiffness": ("kN/m", 1e-3),
    "seating.engraving_stiffness": ("kN/m", 1e-3),
    "mechanics.clearance": ("mm", 1e3),
    "source.pressure_mean": ("MPa", 1e-6),
    "source.pressure_amplitude": ("MPa", 1e-6),
    "control.reverse_pressure": ("MPa", 1e-6),
    "control.arm_position": ("mm", 1e3),
}


def shown(key: str) -> tuple[str, float]:
    if key in _SHOWN:
        return _SHOWN[key]
    return param(key).unit, 1.0


def symbol(key: str) -> str:
    return SYMBOLS.get(key, key.rsplit(".", 1)[-1])


def value_text(key: str, v: float | None, digits: int = 4) -> str:
    if v is None or not math.isfinite(v):
        return "—"
    _, f = shown(key)
    x = v * f
    return f"{x:.{digits}g}" if 1e-3 <= abs(x) < 1e5 or x == 0 else f"{x:.{digits - 1}e}"


def ci_text(key: str, lo: float, hi: float, v: float) -> str:
    """'[lo, hi]', or '±x %' when the interval is nearly symmetric and narrow."""
    if not (math.isfinite(lo) and math.isfinite(hi)):
        return "not determined"
    if v > 0 and lo > 0 and (hi - lo) / v < 0.2:
        return f"±{50 * (hi - lo) / v:.2g} %"
    return f"[{value_text(key, lo, 3)}, {value_text(key, hi, 3)}]"
