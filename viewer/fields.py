"""The viewer's input boxes: exact parsing in people's units, and the viewer's own limits.

A box is a text input, not viser's number input: Mantine's number input
drops characters it does not expect and rounds to the precision of its step
(``1,5`` became 15, ``45abc`` 45, ``1e-9`` −19, ``0.02`` mm 0), and no
setting of viser's ``add_number`` turns that off.  Here the text the user
typed is either read exactly — as a decimal, multiplied by the unit's factor
in decimal arithmetic, then rounded once to the nearest float — or refused
with a sentence that names the box and speaks its unit.

The viewer runs each ram on the server while every tab waits for it, so it
takes less than the CLI does: a step of at least ``MIN_TIMESTEP``, a trial of
at most ``MAX_DURATION`` and at most ``MAX_STEPS`` steps.  Within those a ram
finishes in a few seconds and its recorded series stay a few tens of MB
(``bench/bench_viewer.py`` measures both).  ``rammer-mj trial`` takes the rest.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from decimal import Decimal, InvalidOperation

import rammer_mj
from rammer_mj import Config, ConfigError

__all__ = ["ADVANCED_FIELDS", "ALL_FIELDS", "CONTROL_FIELDS", "FIELDS", "Field", "FieldError",
           "MAX_DURATION", "MAX_STEPS", "MIN_TIMESTEP", "MODES", "MODE_HINT",
           "check_viewer_limits", "field_for_key", "explain"]

MIN_TIMESTEP = 1e-5      # s
MIN_TIMESTEP_MS = 0.01   # the same, as the box shows it
MAX_DURATION = 15.0      # s
MAX_STEPS = 150_000      # solver.duration / solver.timestep

_NUMBER = re.compile(r"[+-]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d+)?")
_PARAMS = {p.key: p for p in rammer_mj.PARAMS}


class FieldError(ConfigError):
    """A box's text refused: ``str(err)`` is the sentence shown in the page."""


def _plain(d: Decimal) -> str:
    """A decimal as people write it: no exponent for everyday sizes, no trailing zeros."""
    d = d.normalize()
    if d == 0:
        return "0"
    exp = d.adjusted()
    if -7 <= exp < 15:
        text = format(d, "f")
        return text.rstrip("0").rstrip(".") if "." in text else text
    return format(d, "g").replace("E", "e")


def _typed(text: str) -> str:
    """What was typed, as the message repeats it (a long paste is cut)."""
    s = str(text).strip()
    return s if len(s) <= 24 else s[:24] + "…"


@dataclass(frozen=True)
class Field:
    """One box: a configuration key shown in people's ``unit`` (SI = value × ``factor``).

    ``lo``/``hi`` are the viewer's own bounds (people's units) where they are
    tighter than the key's range; otherwise the key's range applies.
    """

    name: str
    label: str
    key: str
    unit: str
    factor: str          # decimal text, so the conversion is exact
    hint: str
    lo: float | None = None
    hi: float | None = None
    why: str = ""        # why the viewer's bound (said when it refuses)
    none: str = ""       # for a key that may be "none": what none means (the box takes "none")

    def show(self, si: float | None) -> str:
        """The text the box shows for an SI value (``none`` for None)."""
        if si is None:
            return "none"
        return _plain(Decimal(repr(float(si))) / Decimal(self.factor))

    def _unit(self) -> str:
        if not self.unit:
            return ""
        return self.unit if self.unit == "°" else f" {self.unit}"

    def number(self, text: str) -> Decimal:
        """The decimal the user typed (FieldError if it is not one, exactly)."""
        s = str(text).strip().replace("\u2212", "-")   # the minus sign of the hints, pasted
        shown = _typed(text)
        if not s:
            alt = f', or none ({self.none})' if self.none else ""
            raise FieldError(f"{self.label}: empty; type a number{alt}", self.key)
        if not _NUMBER.fullmatch(s):
            fix = ""
            if "," in s and _NUMBER.fullmatch(s.replace(",", ".", 1)) and s.count(",") == 1:
                fix = f"; write the decimal point as a point: {s.replace(',', '.')}"
            fix = fix or "; type digits, a point and an optional exponent, e.g. 1.5 or 2e-3"
            if self.none:
                fix += f", or none ({self.none})"
            raise FieldError(f"{self.label}: '{shown}' is not a number{fix}", self.key)
        try:
            return Decimal(s)
        except InvalidOperation:  # pragma: no cover - the pattern admits only decimals
            raise FieldError(f"{self.label}: '{shown}' is not a number", self.key) from None

    def parse(self, text: str) -> float | None:
        """SI value of the typed text, range-checked in the box's unit (None for "none")."""
        if self.none and str(text).strip() == "none":
            return None
        d = self.number(text)
        shown = _typed(text)
        x = float(d)
        if not math.isfinite(x):
            raise FieldError(f"{self.label}: {shown} is too large to be a number here", self.key)
        si_d = d * Decimal(self.factor)
        si = float(si_d)
        if si_d != 0 and si == 0.0:
            raise FieldError(f"{self.label}: {shown}{self._unit()} is too small to be told "
                             "from 0", self.key)
        if not math.isfinite(si):
            raise FieldError(f"{self.label}: {shown}{self._unit()} is too large", self.key)
        self._check_range(d, shown)
        return si

    def _bounds(self) -> tuple[Decimal | None, bool, Decimal | None, bool, str, str]:
        """(lo, lo_open, hi, hi_open, why_lo, why_hi) in the box's unit."""
        p = _PARAMS[self.key]
        f = Decimal(self.factor)
        lo = None if p.lo is None else Decimal(repr(float(p.lo))) / f
        hi = None if p.hi is None else Decimal(repr(float(p.hi))) / f
        lo_open, hi_open, why_lo, why_hi = p.lo_open, p.hi_open, "", ""
        if self.lo is not None and (lo is None or Decimal(repr(self.lo)) > lo):
            lo, lo_open, why_lo = Decimal(repr(self.lo)), False, self.why
        if self.hi is not None and (hi is None or Decimal(repr(self.hi)) < hi):
            hi, hi_open, why_hi = Decimal(repr(self.hi)), False, self.why
        return lo, lo_open, hi, hi_open, why_lo, why_hi

    def _check_range(self, d: Decimal, shown: str) -> None:
        lo, lo_open, hi, hi_open, why_lo, why_hi = self._bounds()
        u = self._unit()
        if lo is not None and (d < lo or (lo_open and d == lo)):
            word = "more than" if lo_open else "at least"
            raise FieldError(f"{self.label}: {shown}{u} is too small; use {word} "
                             f"{_plain(lo)}{u}{why_lo}{self._slip(d)}", self.key)
        if hi is not None and (d > hi or (hi_open and d == hi)):
            word = "less than" if hi_open else "at most"
            raise FieldError(f"{self.label}: {shown}{u} is too large; use {word} "
                             f"{_plain(hi)}{u}{why_hi}{self._slip(d)}", self.key)

    def _slip(self, d: Decimal) -> str:
        """A likely slip into SI (Pa into the MPa box, N/m into kN/m, s into ms …)."""
        f = Decimal(self.factor)
        if f == 1:
            return ""
        si_unit = _PARAMS[self.key].unit
        guess = d / f            # the number read as SI, in this box's unit
        try:
            self._check_bounds_only(guess)
        except FieldError:
            return ""
        return (f" (this box is in {self.unit}: {_plain(d)} {si_unit} is "
                f"{_plain(guess)} {self.unit})")

    def _check_bounds_only(self, d: Decimal) -> None:
        lo, lo_open, hi, hi_open, *_ = self._bounds()
        if (lo is not None and (d < lo or (lo_open and d == lo))) or \
                (hi is not None and (d > hi or (hi_open and d == hi))):
            raise FieldError("out of range", self.key)


_WHY_STEP = " (the viewer's limit, so a ram here finishes in seconds; `rammer-mj trial` takes more)"

FIELDS = (
    Field("elevation", "Elevation (°)", "mechanics.elevation_deg", "°", "1",
          "elevation j of the cradle and tray, −5…75°"),
    Field("friction", "Tray friction (–)", "mechanics.tray_friction", "", "1",
          "shell–tray friction coefficient f, 0…1 (assumed 0.15)"),
    Field("stiffness", "Linkage stiffness (kN/m)", "mechanics.linkage_stiffness", "kN/m", "1e3",
          "k_RAM of the flexible linkage, kN/m (assumed 200 kN/m)"),
    Field("clearance", "Clearance (mm)", "mechanics.clearance", "mm", "1e-3",
          "δx between the rammer head and the shell base, mm (paper: 20 mm)"),
    Field("pressure", "Source pressure (MPa)", "source.pressure_mean", "MPa", "1e6",
          "mean source pressure p_mean, MPa (paper: 3.9 MPa)"),
)
ADVANCED_FIELDS = (
    Field("timestep", "Time step (ms)", "solver.timestep", "ms", "1e-3",
          f"Δt of the simulation, ms (paper: 0.1 ms); eq. 16 bounds it; the viewer takes "
          f"≥ {MIN_TIMESTEP_MS:g} ms", lo=MIN_TIMESTEP_MS, why=_WHY_STEP),
    Field("duration", "Longest trial (s)", "solver.duration", "s", "1",
          f"t_max: a trial that has not ended by then stops there; the viewer takes "
          f"≤ {MAX_DURATION:g} s and ≤ {MAX_STEPS:,} steps", hi=MAX_DURATION, why=_WHY_STEP),
)
# The cycle's control (MODEL.md §7b); the mode itself is a dropdown (cycle / ram).
CONTROL_FIELDS = (
    Field("flick", "Flick at rammer (m)", "control.reverse_position", "m", "1",
          "flick ramming: reverse the distributor when the rammer reaches this position, m "
          "(e.g. 1.4); none: the pressure switch reverses it once the shell is in",
          none="the pressure switch"),
)
ALL_FIELDS = (*FIELDS, *CONTROL_FIELDS, *ADVANCED_FIELDS)
MODES = ("cycle", "ram")
MODE_HINT = ("cycle: ram, seat the band in the cone, reverse and return (MODEL.md §7); "
             "ram: stop at the end position (the paper's scope)")
_BY_KEY = {f.key: f for f in ALL_FIELDS}


def field_for_key(key: str | None) -> Field | None:
    return _BY_KEY.get(key or "")


def check_viewer_limits(cfg: Config) -> None:
    """Refuse (ConfigError, naming the boxes and the limit) what the viewer will not run."""
    dt, dur = cfg["solver.timestep"], cfg["solver.duration"]
    step, longest = _BY_KEY["solver.timestep"], _BY_KEY["solver.duration"]
    if dt < MIN_TIMESTEP:
        raise ConfigError(f"{step.label} (solver.timestep): {step.show(dt)} ms is too small; "
                          "use at least "
                          f"{MIN_TIMESTEP_MS:g} ms{_WHY_STEP}", "solver.timestep")
    if dur > MAX_DURATION:
        raise ConfigError(f"{longest.label} (solver.duration): {longest.show(dur)} s is too "
                          "large; use at most "
                          f"{MAX_DURATION:g} s{_WHY_STEP}", "solver.duration")
    steps = dur / dt
    if steps > MAX_STEPS * (1 + 1e-9):
        raise ConfigError(
            f"{longest.label} {longest.show(dur)} s (solver.duration) at {step.label} "
            f"{step.show(dt)} ms (solver.timestep) is "
            f"{steps:,.0f} steps; the viewer runs at most {MAX_STEPS:,}: use a step of at least "
            f"{_round(dur / MAX_STEPS * 1e3, up=True)} ms or a trial of at most "
            f"{_round(MAX_STEPS * dt, up=False)} s{_WHY_STEP}", "solver.duration")


def _round(x: float, *, up: bool) -> str:
    """``x`` to 3 significant digits, rounded so that the limit it states holds."""
    if x <= 0:
        return "0"
    scale = 10 ** (math.floor(math.log10(x)) - 2)
    n = x / scale
    n = math.ceil(n - 1e-9) if up else math.floor(n + 1e-9)
    return _plain(Decimal(n) * Decimal(repr(scale)).normalize())


def _in_box_units(text: str, box: Field) -> str:
    """Repeat each SI quantity of the box's kind in the box's unit: '0.000667 s (0.667 ms)'."""
    si_unit = _PARAMS[box.key].unit
    if Decimal(box.factor) == 1 or not si_unit:
        return text
    pattern = re.compile(r"(?<![\w.])([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?) "
                         + re.escape(si_unit) + r"(?![\w/·²³⁶])")
    return pattern.sub(lambda m: f"{m.group(0)} ({box.show(float(m.group(1)))} {box.unit})",
                       text)


def explain(err: ConfigError, typed: Field | None = None) -> str:
    """A configuration error in the words of the box it concerns.

    The CLI's line stays whole (it names the key and the fix); in front of it
    goes the box's name, and each quantity in the box's SI unit is repeated in
    the box's unit (Pa as MPa, m as mm, s as ms …).  ``typed`` is the box last
    typed in, for an error that names a key without a box of its own.
    """
    text = str(err)
    if isinstance(err, FieldError) or text.startswith(tuple(
            f.label for f in ALL_FIELDS)):
        return text
    box = field_for_key(err.key) or typed
    if box is None:
        return text
    return f"{box.label}: {_in_box_units(text, box)}"
