"""Parameter checks shared by the supply parts: a clear ValueError naming the parameter."""

from __future__ import annotations

import math

__all__ = ["real"]


def real(name: str, value, *, low: float | None = None, high: float | None = None,
         low_open: bool = False, unit: str = "") -> float:
    """``value`` as a float, or ValueError if it is not a finite real in the range.

    ``low``/``high`` are inclusive bounds (``low_open=True``: the low bound is
    excluded).  The message names the parameter, its value and the range, so the
    config layer can turn it into a ConfigError that names the key.
    """
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"{name} must be a number, not {value!r}")
    v = float(value)
    u = f" {unit}" if unit else ""
    if not math.isfinite(v):
        raise ValueError(f"{name} = {v!r} must be finite")
    if low is not None and (v <= low if low_open else v < low):
        raise ValueError(f"{name} = {v:g}{u} must be {'>' if low_open else '≥'} {low:g}{u}")
    if high is not None and v > high:
        raise ValueError(f"{name} = {v:g}{u} must be ≤ {high:g}{u}")
    return v
