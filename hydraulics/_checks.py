"""Parameter checks shared by the supply parts: a clear ValueError naming the parameter."""

from __future__ import annotations

import math

__all__ = ["ParameterError", "real"]


class ParameterError(ValueError):
    """A bad part parameter.  ``param`` is the part's label for it (as in the
    message), ``key`` the config key once a ``from_config`` has named it."""

    def __init__(self, message: str, param: str, key: str | None = None):
        super().__init__(message)
        self.param = param
        self.key = key


def real(name: str, value, *, low: float | None = None, high: float | None = None,
         low_open: bool = False, unit: str = "") -> float:
    """``value`` as a float, or ParameterError if it is not a finite real in the range.

    ``low``/``high`` are inclusive bounds (``low_open=True``: the low bound is
    excluded).  The message names the parameter, its value and the range, so the
    config layer can turn it into a ConfigError that names the key.
    """
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParameterError(f"{name} must be a number, not {value!r}", name)
    v = float(value)
    u = f" {unit}" if unit else ""
    if not math.isfinite(v):
        raise ParameterError(f"{name} = {v!r} must be finite", name)
    if low is not None and (v <= low if low_open else v < low):
        raise ParameterError(f"{name} = {v:g}{u} must be {'>' if low_open else '≥'} {low:g}{u}",
                             name)
    if high is not None and v > high:
        raise ParameterError(f"{name} = {v:g}{u} must be ≤ {high:g}{u}", name)
    return v
