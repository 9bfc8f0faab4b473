"""The signals an inspection measures, and the units people write them in.

A measured CSV carries people's units (ms, mm, MPa, bar, L/min); everything
inside is SI.  Each signal has one physical dimension, and a unit is accepted
only for its own dimension: "p1 [mm]" is refused, not converted.
"""

from __future__ import annotations

import difflib

__all__ = ["SIGNALS", "DIMENSIONS", "SI_UNIT", "to_si", "unit_factor", "dimension_of",
           "LABELS"]

# signal -> dimension.  ``t`` is the time column of every file.
SIGNALS: dict[str, str] = {
    "t": "time",
    "x_rammer": "position",
    "v_rammer": "velocity",
    "p1": "pressure",
    "p2": "pressure",
    "q_supply": "flow",
    "x_shell": "position",
    "v_shell": "velocity",
}

# What the report calls each signal (MODEL.md §3's symbols).
LABELS: dict[str, str] = {
    "t": "time",
    "x_rammer": "rammer position x_r",
    "v_rammer": "rammer velocity v_r",
    "p1": "pressure p1",
    "p2": "pressure p2",
    "q_supply": "supply flow",
    "x_shell": "shell position x_s",
    "v_shell": "shell velocity v_s",
}

# dimension -> {unit as written: factor to SI}
DIMENSIONS: dict[str, dict[str, float]] = {
    "time": {"s": 1.0, "ms": 1e-3},
    "position": {"m": 1.0, "mm": 1e-3},
    "velocity": {"m/s": 1.0, "mm/s": 1e-3},
    "pressure": {"Pa": 1.0, "kPa": 1e3, "MPa": 1e6, "bar": 1e5},
    "flow": {"m³/s": 1.0, "m3/s": 1.0, "L/s": 1e-3, "l/s": 1e-3, "L/min": 1e-3 / 60.0,
             "l/min": 1e-3 / 60.0},
}

SI_UNIT = {"time": "s", "position": "m", "velocity": "m/s", "pressure": "Pa", "flow": "m³/s"}


def dimension_of(signal: str) -> str:
    return SIGNALS[signal]


def unit_factor(signal: str, unit: str) -> float | None:
    """The factor from ``unit`` to SI for ``signal``; None if the unit does not fit it."""
    return DIMENSIONS[SIGNALS[signal]].get(unit.strip())


def unit_fix(signal: str, unit: str) -> str:
    """The end of an error message about a unit: what to write instead."""
    dim = SIGNALS[signal]
    allowed = [u for u in DIMENSIONS[dim] if u != "m3/s"]
    near = [u for u in DIMENSIONS[dim] if u.lower() == unit.strip().lower()]
    if not near:
        near = difflib.get_close_matches(unit.strip(), list(DIMENSIONS[dim]), n=1, cutoff=0.6)
    hint = f" (did you mean {near[0]}?)" if near else ""
    other = [d for d, table in DIMENSIONS.items() if unit.strip() in table and d != dim]
    what = f" is a {other[0]} unit, not a {dim} unit" if other else f" is not a {dim} unit"
    return f"'{unit}'{what}{hint}; use one of {', '.join(allowed)}"


def to_si(signal: str, unit: str, values):
    """Values in ``unit`` converted to SI (raises KeyError for a unit that does not fit)."""
    f = unit_factor(signal, unit)
    if f is None:
        raise KeyError(unit)
    return values * f
