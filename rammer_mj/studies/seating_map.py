"""The seating map (issue 8 item 7): where the shell seats, falls back or is not rammed.

A grid study over elevation × supply pressure (or × tray friction) for each
motor, run through the studies' executor and store like any sweep (Pool,
results.csv as trials finish, ``--resume``).  Each trial runs the whole cycle
(MODEL.md §7) and its ``outcome`` is the map's category: ``seated``,
``fell back``, ``not rammed`` — or ``failed`` for a trial that raised.  What
the map adds to the rows is the reading: per motor and elevation, the runs of
one category along the second axis, and the boundary, the lowest pressure from
which the shell seats at every grid point above.

Two settings differ from a sweep's: every trial takes ``solver.timestep =
"auto"`` and ``solver.duration = 12 s`` unless ``--set`` gives them, because at
a low supply the return stroke is slow (about 9.5 s for the whole cycle at
1 MPa, 0°) and a cycle cut short by ``solver.duration`` is suspect.  The
pressure switch's threshold follows each trial's supply (0.9 × p_mean) unless
``control.reverse_pressure`` is set.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from ..config import Config, ConfigError
from .study import Study, with_auto_step
from .vary import check_value

__all__ = ["AXES", "CATEGORIES", "DEFAULT_ELEVATION", "MAP_DURATION", "SeatingMap",
           "axis_values", "boundary", "category", "map_lines", "map_study", "seating_map"]

# The second axis: (key, people's scale from SI, unit, default values in people's units).
AXES: dict[str, tuple[str, float, str, str]] = {
    "pressure": ("source.pressure_mean", 1e-6, "MPa", "1:4:0.25"),
    "friction": ("mechanics.tray_friction", 1.0, "", "0.05:0.35:0.05"),
}
ELEVATION_KEY = "mechanics.elevation_deg"
DEFAULT_ELEVATION = "0:75:5"
MAP_DURATION = 12.0   # s: a cycle at 1 MPa needs about 9.5 s to bring the rammer home
MAX_MAP_TRIALS = 5000
CATEGORIES = ("seated", "fell back", "not rammed", "failed")
MOTORS = ("linear", "rotary")
_NUM = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"


def _option(axis: str) -> str:
    return "--elevation" if axis == "elevation" else f"--{axis}"


def axis_values(text: str, axis: str) -> list[float]:
    """The values of ``--elevation``/``--pressure``/``--friction`` in SI: ``a:b:step`` (end
    included) or ``v1,v2,...``, typed in people's units (°, MPa); ConfigError (one line,
    naming the option and the fix) for anything else."""
    key, scale, unit = ((ELEVATION_KEY, 1.0, "°") if axis == "elevation"
                        else AXES[axis][:3])
    opt = _option(axis)
    example = DEFAULT_ELEVATION if axis == "elevation" else AXES[axis][3]
    raw = text.strip()
    if re.fullmatch(rf"\s*{_NUM}\s*(-|\.\.|–|to)\s*{_NUM}\s*", raw):
        raise ConfigError(f"{opt} {text}: not a range; write start:end:step (end included), "
                          f"e.g. {opt} {example}")
    try:
        parts = [float(x) for x in raw.split(":" if ":" in raw else ",")]
    except ValueError:
        parts = []
    if not parts or not all(math.isfinite(x) for x in parts) or (":" in raw and len(parts) != 3):
        raise ConfigError(f"{opt} {text}: not numbers; write start:end:step or v1,v2,... "
                          f"in {unit or 'plain numbers'}, e.g. {opt} {example}")
    vals = parts
    if ":" in raw:
        a, b, step = parts
        if step <= 0 or b < a:
            raise ConfigError(f"{opt} {text}: give start ≤ end and a step > 0, "
                              f"e.g. {opt} {example}")
        n = int(math.floor((b - a) / step + 1e-9)) + 1
        if n > 200:
            raise ConfigError(f"{opt} {text}: {n} values; use a coarser step "
                              "(at most 200 a side)")
        vals = [a + k * step for k in range(n)]
    vals = sorted(dict.fromkeys(round(v, 12) for v in vals))
    out = []
    for v in vals:
        si = v / scale
        if axis == "pressure" and v > 100:   # 3900000 typed for 3.9: Pa where MPa belongs
            raise ConfigError(f"{opt} {text}: {v:g} MPa is too large; {opt} takes MPa "
                              f"({v:g} Pa is {v * 1e-6:g} MPa)")
        try:
            out.append(float(check_value(f"{key}={si:g}", key, si)))
        except ConfigError as err:
            why = str(err).split(": ", 1)[-1]
            raise ConfigError(f"{opt} {text}: {v:g}{' ' + unit if unit not in ('', '°') else unit}"
                              f" is out of range ({why})") from None
    return out


def map_study(base: Config, elevations: Sequence[float], ys: Sequence[float],
              axis: str = "pressure", motors: Sequence[str] = MOTORS) -> Study:
    """The study of a seating map: motors × elevations × the second axis (SI values)."""
    if base["control.mode"] != "cycle":
        raise ConfigError("control.mode = ram has no seating outcome; the seating map runs the "
                          "whole cycle (MODEL.md §7): drop --set control.mode=ram")
    key = AXES[axis][0]
    if axis == "pressure" and base["source.kind"] == "pump":
        raise ConfigError("source.kind = pump: the supply pressure is the pump's compensator "
                          "(MODEL.md §8), not source.pressure_mean; map over --friction, or "
                          "drop --set source.kind=pump")
    motors = list(dict.fromkeys(motors))
    for m in motors:
        if m not in MOTORS:
            raise ConfigError(f"--motors {','.join(motors)}: {m!r} is not a motor; use "
                              "linear, rotary or linear,rotary")
    n = len(motors) * len(elevations) * len(ys)
    if n > MAX_MAP_TRIALS:
        raise ConfigError(f"a map of {n} trials; use coarser steps (at most {MAX_MAP_TRIALS})")
    cfg = with_auto_step(base, [key, ELEVATION_KEY])
    if "solver.duration" not in cfg.given:
        cfg = cfg.replace({"solver.duration": MAP_DURATION})
    trials = [{"motor": m, ELEVATION_KEY: float(j), key: float(y)}
              for m in motors for j in elevations for y in ys]
    meta = {"map": {"axis": axis, "x": ELEVATION_KEY, "y": key, "motors": motors}}
    return Study(cfg, trials, "grid", meta)


def category(row: Mapping[str, Any]) -> str:
    """A row's place on the map: its outcome, or ``failed``."""
    if row.get("error"):
        return "failed"
    return row.get("outcome") or "failed"


@dataclass
class SeatingMap:
    """A finished map: its study, rows, and per motor the grid of categories."""

    study: Study
    rows: list[dict[str, Any]]
    axis: str = "pressure"
    elevations: list[float] = field(default_factory=list)
    ys: list[float] = field(default_factory=list)
    motors: list[str] = field(default_factory=list)

    @classmethod
    def of(cls, study: Study, rows: Sequence[Mapping[str, Any]]) -> SeatingMap:
        m = study.meta["map"]
        key = m["y"]
        return cls(study, [dict(r) for r in rows], m["axis"],
                   sorted({t[ELEVATION_KEY] for t in study.trials}),
                   sorted({t[key] for t in study.trials}), list(m["motors"]))

    @property
    def key(self) -> str:
        return AXES[self.axis][0]

    def row(self, motor: str, elevation: float, y: float) -> dict[str, Any] | None:
        for r in self.rows:
            if r["motor"] == motor and r[ELEVATION_KEY] == elevation and r[self.key] == y:
                return r
        return None

    def cells(self, motor: str) -> list[list[str | None]]:
        """``cells[i][k]``: the category at ``ys[i]``, ``elevations[k]`` (None: no trial)."""
        at = {(r[ELEVATION_KEY], r[self.key]): category(r) for r in self.rows
              if r["motor"] == motor}
        return [[at.get((j, y)) for j in self.elevations] for y in self.ys]

    def suspect(self, motor: str) -> list[list[bool]]:
        at = {(r[ELEVATION_KEY], r[self.key]): bool(r.get("suspect")) for r in self.rows
              if r["motor"] == motor}
        return [[at.get((j, y), False) for j in self.elevations] for y in self.ys]

    def boundary(self, motor: str) -> dict[float, float | None]:
        """Per elevation: the lowest supply pressure from which every higher one is seated
        (a friction map: the highest tray friction up to which every lower one is)."""
        return boundary(self.cells(motor), self.elevations, self.ys,
                        from_top=self.axis == "pressure")


def boundary(cells: Sequence[Sequence[str | None]], elevations: Sequence[float],
             ys: Sequence[float], from_top: bool = True) -> dict[float, float | None]:
    """Per elevation, the lowest ``y`` such that it and every higher ``y`` are seated
    (None: the highest is not); ``from_top=False``: the highest ``y`` such that it and
    every lower one are."""
    out: dict[float, float | None] = {}
    order = range(len(ys) - 1, -1, -1) if from_top else range(len(ys))
    for k, j in enumerate(elevations):
        edge = None
        for i in order:
            if cells[i][k] != "seated":
                break
            edge = ys[i]
        out[j] = edge
    return out


def _y_text(axis: str, y: float) -> str:
    scale, unit = AXES[axis][1], AXES[axis][2]
    return f"{y * scale:g}" + (f" {unit}" if unit else "")


def map_lines(m: SeatingMap) -> list[str]:
    """The map in words: per motor and elevation, the runs of each category along the axis,
    then the boundary."""
    scale, unit = AXES[m.axis][1], AXES[m.axis][2]
    what = "supply pressure" if m.axis == "pressure" else "tray friction"
    out = []
    for motor in m.motors:
        cells, sus = m.cells(motor), m.suspect(motor)
        out.append(f"  {motor} motor, {what} from {_y_text(m.axis, m.ys[0])} to "
                   f"{_y_text(m.axis, m.ys[-1])}:")
        for k, j in enumerate(m.elevations):
            runs: list[tuple[str | None, list[float]]] = []
            for i, y in enumerate(m.ys):
                c = cells[i][k]
                if runs and runs[-1][0] == c:
                    runs[-1][1].append(y)
                else:
                    runs.append((c, [y]))
            parts = []
            for c, ys in runs:
                span = f"{ys[0] * scale:g}" if len(ys) == 1 else \
                    f"{ys[0] * scale:g}–{ys[-1] * scale:g}"
                parts.append(f"{c or 'missing'} {span}")
            n_sus = sum(sus[i][k] for i in range(len(m.ys)))
            tail = f"  ({n_sus} suspect)" if n_sus else ""
            out.append(f"    {j:>5g}°  " + ", ".join(parts) + (f" {unit}" if unit else "")
                       + tail)
        b = m.boundary(motor)
        seated_from = [f"{j:g}° {'—' if y is None else f'{y * scale:g}'}" for j, y in b.items()]
        how = "from (and above)" if m.axis == "pressure" else "up to (and below)"
        out.append(f"    seated {how}, by elevation: {'; '.join(seated_from)}"
                   + (f" {unit}" if unit else ""))
    return out


def seating_map(config: Config, elevations: Sequence[float] | None = None,
                ys: Sequence[float] | None = None, axis: str = "pressure",
                motors: Sequence[str] = MOTORS, out=None, *, resume: bool = False,
                workers: int | None = None, executor=None, progress: bool | None = None,
                plot: bool = True, on_start=None, on_note=None) -> SeatingMap:
    """Run (or complete, ``resume=True``) a seating map; ``out`` is its folder (results.csv,
    study.json, seating_map.png).  Values in SI; None takes the defaults
    (:data:`DEFAULT_ELEVATION` degrees, :data:`AXES`' values)."""
    if axis not in AXES:
        raise ConfigError(f"axis {axis!r}: use one of {', '.join(AXES)}")
    elevations = list(elevations) if elevations is not None else \
        axis_values(DEFAULT_ELEVATION, "elevation")
    ys = list(ys) if ys is not None else axis_values(AXES[axis][3], axis)
    return run_map(map_study(config, elevations, ys, axis, motors), out, resume=resume,
                   workers=workers, executor=executor, progress=progress, plot=plot,
                   on_start=on_start, on_note=on_note)


def run_map(study: Study, out=None, *, resume: bool = False, workers: int | None = None,
            executor=None, pool=None, progress: bool | None = None, plot: bool = True,
            on_start=None, on_note=None) -> SeatingMap:
    """Run a map's study (see :func:`map_study`) through :func:`.runner.run_study`."""
    from .plot_seating_map import plot_seating_map
    from .runner import run_study

    def draw(s: Study, rows) -> bytes:
        return plot_seating_map(SeatingMap.of(s, rows))

    rows = run_study(study, executor, out, workers=workers, resume=resume, progress=progress,
                     plot=plot, plot_file=("seating_map.png", draw), on_start=on_start,
                     on_note=on_note, pool=pool)
    return SeatingMap.of(study, rows)
