"""The parameters an inspection can fit: names, symbols, scales, defaults and bounds.

A fitted parameter is a configuration key (MODEL.md §5, §7) that holds a
number; the paper's symbols (``b_D``, ``R1``, ``k_RAM``, ...) are accepted as
aliases and resolved for the motor of the runs.  A parameter whose lower bound
is positive is fitted in log scale (its uncertainty is then relative, and the
optimiser cannot make it negative); one that may be 0 is fitted as its place
between its bounds, 0 … 1 (so every fitted coordinate is of order one).
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Iterable
from dataclasses import dataclass

from ..config import PARAMS, ConfigError

__all__ = ["FitParameter", "ALIASES", "SYMBOLS", "default_keys", "resolve_key", "fittable",
           "DEFAULT_SPAN", "make_parameter"]

# paper symbol -> {motor: key}
ALIASES: dict[str, dict[str, str]] = {
    "b_D": {"linear": "linear.damping"},
    "b_DM": {"rotary": "rotary.damping"},
    "R1": {"linear": "linear.R1", "rotary": "rotary.R1"},
    "R2": {"linear": "linear.R2", "rotary": "rotary.R2"},
    "C01": {"linear": "linear.C01"},
    "C02": {"linear": "linear.C02"},
    "C1": {"rotary": "rotary.C1"},
    "C2": {"rotary": "rotary.C2"},
    "k_RAM": {"linear": "mechanics.linkage_stiffness", "rotary": "mechanics.linkage_stiffness"},
    "c_RAM": {"linear": "mechanics.linkage_damping", "rotary": "mechanics.linkage_damping"},
    "dx": {"linear": "mechanics.clearance", "rotary": "mechanics.clearance"},
    "f": {"linear": "mechanics.tray_friction", "rotary": "mechanics.tray_friction"},
    "k_e": {"linear": "seating.engraving_stiffness", "rotary": "seating.engraving_stiffness"},
    "eta": {"linear": "seating.retention_ratio", "rotary": "seating.retention_ratio"},
}

# key -> the symbol the report prints
SYMBOLS: dict[str, str] = {
    "linear.damping": "b_D", "rotary.damping": "b_DM",
    "linear.R1": "R1", "linear.R2": "R2", "rotary.R1": "R1", "rotary.R2": "R2",
    "linear.C01": "C01", "linear.C02": "C02", "rotary.C1": "C1", "rotary.C2": "C2",
    "mechanics.linkage_stiffness": "k_RAM", "mechanics.linkage_damping": "c_RAM",
    "mechanics.clearance": "δx", "mechanics.tray_friction": "f",
    "seating.engraving_stiffness": "k_e", "seating.retention_ratio": "η",
    "mechanics.rammer_mass": "m_r", "ammunition.projectile_mass": "m_s",
    "source.pressure_mean": "p_mean", "source.pressure_amplitude": "p_amp",
    "hydraulics.loss_Z1": "Z1", "hydraulics.loss_Z2": "Z2",
}

# Not fittable: the solver's, the run's own setting, the drive's choice, and the end
# position (a ram run is simulated past it, see residuals.py).
_NOT_FITTABLE = ("solver.", "mechanics.elevation_deg", "mechanics.ram_length", "motor",
                 "ammunition.preset", "ammunition.kind", "control.mode",
                 "control.reverse_position")

# Default bounds: start / DEFAULT_SPAN ... start × DEFAULT_SPAN, within the key's range.
DEFAULT_SPAN = 10.0


def fittable() -> dict[str, object]:
    return {p.key: p for p in PARAMS
            if p.kind == "float" and not any(p.key == n or (n.endswith(".") and
                                                            p.key.startswith(n))
                                             for n in _NOT_FITTABLE)}


def resolve_key(name: str, motors: Iterable[str], where: str) -> str:
    """A configuration key for ``name`` (a key or a paper symbol), or a ConfigError."""
    table = fittable()
    if name in table:
        return name
    motors = sorted(set(motors))
    if name in ALIASES:
        keys = {ALIASES[name][m] for m in motors if m in ALIASES[name]}
        if len(keys) == 1:
            return keys.pop()
        if not keys:
            raise ConfigError(f"{where}: {name} is a parameter of the "
                              f"{' or '.join(ALIASES[name])} motor, and the runs use the "
                              f"{' and '.join(motors)} motor; drop it")
        raise ConfigError(f"{where}: {name} means {' or '.join(sorted(keys))} for runs of both "
                          "motors; write the key itself")
    all_keys = [p.key for p in PARAMS]
    if name in all_keys:
        raise ConfigError(f"{where}: {name} is a setting, not a parameter that can be fitted; "
                          "set it in the configuration instead")
    near = difflib.get_close_matches(name, list(table) + list(ALIASES), n=1, cutoff=0.5)
    hint = f"did you mean {near[0]}?" if near else \
        "use a configuration key (see `rammer-mj keys`) or a symbol such as b_D, R1, k_RAM"
    raise ConfigError(f"{where}: {name} is not a parameter; {hint}")


def default_keys(kinds: Iterable[str], motors: Iterable[str]) -> list[str]:
    """The parameters fitted when ``[fit]`` names none, from the runs given (issue 11 §3)."""
    kinds, motors = set(kinds), set(motors)
    keys: list[str] = []
    for m in sorted(motors):
        if m == "linear":
            keys += ["linear.damping", "linear.R1", "linear.R2", "linear.C01", "linear.C02"]
        else:
            keys += ["rotary.damping", "rotary.R1", "rotary.R2", "rotary.C1", "rotary.C2"]
    if kinds & {"ram", "cycle"}:
        keys += ["mechanics.linkage_stiffness", "mechanics.clearance", "mechanics.tray_friction"]
    if "cycle" in kinds:
        keys += ["seating.engraving_stiffness", "seating.retention_ratio"]
    return keys


@dataclass(frozen=True)
class FitParameter:
    """One fitted parameter; ``log``: fitted as ln(value), else as (value − lo)/(hi − lo)."""

    key: str
    start: float
    lo: float
    hi: float
    log: bool
    unit: str

    @property
    def symbol(self) -> str:
        return SYMBOLS.get(self.key, self.key.rsplit(".", 1)[-1])

    def to_fit(self, value: float) -> float:
        return math.log(value) if self.log else (value - self.lo) / (self.hi - self.lo)

    def from_fit(self, z: float) -> float:
        return math.exp(z) if self.log else self.lo + z * (self.hi - self.lo)

    @property
    def fit_bounds(self) -> tuple[float, float]:
        return self.to_fit(self.lo), self.to_fit(self.hi)


def make_parameter(key: str, start: float, bounds: tuple[float, float] | None,
                   where: str, start_given: bool, anchor: float | None = None,
                   cap: tuple[float, str] | None = None) -> FitParameter:
    """Check a parameter's start and bounds against each other and the key's range.

    Default bounds span DEFAULT_SPAN either side of both ``start`` and ``anchor``
    (the configuration's value, when the start is a stage-1 estimate); ``cap``
    = (value, key) is an upper limit another key sets (rotary.R1 ≤ rotary.R1_start).
    """
    p = fittable()[key]
    lo_ok = p.lo if p.lo is not None else -math.inf
    hi_ok = p.hi if p.hi is not None else math.inf
    if cap is not None and cap[0] < hi_ok:
        hi_ok = cap[0]

    def inside(x: float) -> bool:
        return (x > lo_ok or (x == lo_ok and not p.lo_open)) and \
            (x < hi_ok or (x == hi_ok and not p.hi_open))

    if bounds is None:
        if start <= 0:
            raise ConfigError(f"{where}: {key} starts at {start:g}, so it has no default bounds; "
                              f"give fit.bounds.{key} = [lo, hi] ({p.unit or 'no unit'})")
        ref = [start] + ([anchor] if anchor is not None and anchor > 0 else [])
        lo, hi = min(ref) / DEFAULT_SPAN, max(ref) * DEFAULT_SPAN
        if not inside(lo):
            lo = lo_ok if not p.lo_open else (lo_ok + start) / 2 if lo_ok > 0 else start / 2
        if not inside(hi):
            hi = hi_ok if not p.hi_open else (hi_ok + start) / 2
    else:
        lo, hi = bounds
        for b, name in ((lo, "lower"), (hi, "upper")):
            if not inside(b):
                allowed = p.range_text() if cap is None or b <= cap[0] else \
                    f"at most {cap[1]} = {cap[0]:g}"
                raise ConfigError(f"{where}: fit.bounds.{key}: the {name} bound {b:g} is outside "
                                  f"what the key allows ({allowed})")
        if not lo < hi:
            raise ConfigError(f"{where}: fit.bounds.{key} = [{lo:g}, {hi:g}]: the lower bound "
                              "must be below the upper one")
    if not lo <= start <= hi:
        if start_given or bounds is None:
            raise ConfigError(f"{where}: fit.bounds.{key} = [{lo:g}, {hi:g}] exclude the start "
                              f"{start:g}; widen the bounds or move fit.start.{key} inside them")
        raise ConfigError(f"{where}: fit.bounds.{key} = [{lo:g}, {hi:g}] exclude the start "
                          f"{start:g} (the configuration's value); widen the bounds or give "
                          f"fit.start.{key}")
    return FitParameter(key, float(start), float(lo), float(hi), lo > 0, p.unit)
