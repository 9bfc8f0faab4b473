"""Reading a measured run: a CSV whose columns carry their units.

The file has one header line (after any ``#`` comment lines): one cell per
column, ``name [unit]`` or ``name (unit)``, or a bare name whose unit the
inspection file gives (``[run.units]``).  The time column ``t`` is on every
row and increases strictly; a signal may be sampled more slowly than others:
an empty cell means "not sampled at this time".  A literal NaN, a cell that is
no number, an unknown column, a unit that does not fit its signal — each is a
one-line :class:`~rammer_mj.config.ConfigError` that names the line or column
and the fix.  Everything returned is SI.
"""

from __future__ import annotations

import csv
import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..config import ConfigError
from .units import SIGNALS, unit_factor, unit_fix

__all__ = ["Channel", "Trace", "read_trace", "parse_header_cell", "MIN_ROWS", "MIN_SAMPLES"]

MIN_ROWS = 20      # a run needs this many time samples
MIN_SAMPLES = 5    # a signal needs this many samples to be fitted to

_CELL = re.compile(r"^\s*(?P<name>.*?)\s*(?:\[(?P<u1>[^\]]*)\]|\((?P<u2>[^)]*)\))?\s*$")


@dataclass
class Channel:
    """One measured signal: its sample times and values (SI), and how it was written."""

    signal: str
    t: np.ndarray
    y: np.ndarray
    unit: str
    column: str

    @property
    def rate(self) -> float:
        """Mean sample rate [Hz]."""
        n = len(self.t)
        return (n - 1) / (self.t[-1] - self.t[0]) if n > 1 and self.t[-1] > self.t[0] else 0.0


@dataclass
class Trace:
    path: Path
    t: np.ndarray                         # s, every row's time
    channels: dict[str, Channel] = field(default_factory=dict)

    @property
    def t_end(self) -> float:
        return float(self.t[-1])


def parse_header_cell(cell: str) -> tuple[str, str | None]:
    """``"p1 [MPa]"`` -> ``("p1", "MPa")``; ``"p1"`` -> ``("p1", None)``."""
    m = _CELL.match(cell)
    if m is None:  # pragma: no cover - the pattern matches every string
        return cell.strip(), None
    unit = m.group("u1") if m.group("u1") is not None else m.group("u2")
    return m.group("name"), (unit.strip() if unit is not None else None)


def _lines(path: Path, where: str) -> list[tuple[int, str]]:
    try:
        text = path.read_text(encoding="utf-8-sig")
    except FileNotFoundError:
        raise ConfigError(f"{where}: cannot read {path}: no such file; check the path") from None
    except (OSError, UnicodeDecodeError) as err:
        reason = getattr(err, "strerror", None) or type(err).__name__
        raise ConfigError(f"{where}: cannot read {path}: {reason}; check the file") from None
    out = []
    for no, line in enumerate(text.splitlines(), start=1):
        s = line.strip()
        if not s or s.startswith("#"):
            continue
        out.append((no, line))
    if not out:
        raise ConfigError(f"{where}: {path} has no header and no data; give the measured CSV")
    return out


def _number(text: str, where: str, line: int, column: str) -> float:
    s = text.strip()
    try:
        x = float(s)
    except ValueError:
        raise ConfigError(f"{where}: line {line}, column '{column}': {s!r} is not a number; "
                          "fix the cell (an empty cell means 'not sampled')") from None
    if not math.isfinite(x):
        raise ConfigError(f"{where}: line {line}, column '{column}': {s!r} is not a measured "
                          "value; delete the cell (an empty cell means 'not sampled') or the row")
    return x


def read_trace(path: str | Path, *, where: str, columns: Mapping[str, str] | None = None,
               units: Mapping[str, str] | None = None, ignore: Sequence[str] = (),
               t_offset: float = 0.0, t_start: float = 0.0, t_end: float | None = None
               ) -> Trace:
    """Read one measured CSV (see the module docstring).

    ``columns`` maps a signal to its column name where they differ; ``units``
    gives the unit of a column whose header has none; ``ignore`` lists columns
    that are no signal.  ``t_offset`` is the file's time at which the
    distributor opened (it becomes t = 0; rows before it are dropped);
    ``t_start``, ``t_end`` drop rows before and after those times (a ram cut at the
    end position, a glitch at the start).
    ``where`` starts every error message (e.g. ``"inspection x.toml: run 1"``).
    """
    path = Path(path)
    columns = dict(columns or {})
    units = dict(units or {})
    for table, name in ((columns, "columns"), (units, "units")):
        for sig, val in table.items():
            if sig not in SIGNALS:
                raise ConfigError(f"{where}: {name}.{sig} is not a signal; use one of "
                                  f"{', '.join(SIGNALS)}")
            if not isinstance(val, str) or not val.strip():
                raise ConfigError(f"{where}: {name}.{sig} = {val!r} must be a column name in "
                                  "quotes" if name == "columns" else
                                  f"{where}: {name}.{sig} = {val!r} must be a unit in quotes, "
                                  "e.g. \"MPa\"")
    lines = _lines(path, where)
    head_no, head_line = lines[0]
    header = next(csv.reader([head_line]))
    cells = [parse_header_cell(c) for c in header]
    names = [n for n, _ in cells]
    for i, n in enumerate(names):
        if not n:
            raise ConfigError(f"{where}: {path.name} line {head_no}: header cell {i + 1} has no "
                              "name; name every column")
        if names.index(n) != i:
            raise ConfigError(f"{where}: {path.name}: column '{n}' appears twice in the header; "
                              "give each column its own name")
    # which column holds which signal
    index: dict[str, int] = {}
    ignored = set(ignore)
    for sig in SIGNALS:
        col = columns.get(sig, sig)
        if sig != "t" and sig not in columns and col in ignored:
            continue  # a signal column the inspector chose not to fit to
        if col in names:
            index[sig] = names.index(col)
        elif col in header:  # the mapping gave the full header text, unit and all
            index[sig] = header.index(col)
        elif sig in columns:
            raise ConfigError(f"{where}: {path.name} has no column '{col}' for {sig} "
                              f"(columns.{sig}); its header has: {', '.join(header)}")
    if "t" not in index:
        raise ConfigError(f"{where}: {path.name} has no time column 't'; name it 't [s]' in the "
                          "header or map it with columns.t = \"<column>\"")
    used = set(index.values())
    for i, (n, _) in enumerate(cells):
        if i not in used and n not in ignored and header[i] not in ignored:
            raise ConfigError(
                f"{where}: {path.name}: unknown column '{header[i]}'; map it to a signal with "
                f"columns.<signal> = \"{n}\" (signals: {', '.join(SIGNALS)}) or list it in "
                "ignore")
    for sig in units:
        if sig not in index:
            raise ConfigError(f"{where}: units.{sig} is given but {path.name} has no {sig} "
                              "column; drop it or map the column with columns." + sig)
    factor: dict[str, float] = {}
    unit_of: dict[str, str] = {}
    for sig, i in index.items():
        head_unit = cells[i][1]
        given = units.get(sig)
        if head_unit and given and head_unit != given.strip():
            raise ConfigError(f"{where}: column '{header[i]}' says {head_unit} but units.{sig} "
                              f"= \"{given}\"; drop one of them")
        unit = head_unit or given
        if not unit:
            raise ConfigError(f"{where}: column '{header[i]}' ({sig}) has no unit; write it in "
                              f"the header ('{names[i]} [unit]') or give units.{sig}")
        f = unit_factor(sig, unit)
        if f is None:
            raise ConfigError(f"{where}: column '{header[i]}' ({sig}): unit "
                              f"{unit_fix(sig, unit)}")
        factor[sig], unit_of[sig] = f, unit
    # the rows
    n_cols = len(header)
    t_rows: list[float] = []
    values: dict[str, list[tuple[int, float]]] = {s: [] for s in index if s != "t"}
    it = index["t"]
    prev = None
    for line_no, line in lines[1:]:
        row = next(csv.reader([line]))
        if len(row) != n_cols:
            raise ConfigError(f"{where}: {path.name} line {line_no} has {len(row)} cells, the "
                              f"header {n_cols}; fix the row")
        if not row[it].strip():
            raise ConfigError(f"{where}: {path.name} line {line_no}: the time cell is empty; "
                              "every row needs its time")
        t = _number(row[it], f"{where}: {path.name}", line_no, header[it]) * factor["t"]
        if prev is not None and not t > prev:
            raise ConfigError(
                f"{where}: {path.name} line {line_no}: time {t:g} s is not after the row before "
                f"({prev:g} s); the time column must increase strictly")
        prev = t
        k = len(t_rows)
        t_rows.append(t)
        for sig, ci in index.items():
            if sig == "t" or not row[ci].strip():
                continue
            values[sig].append((k, _number(row[ci], f"{where}: {path.name}", line_no,
                                           header[ci]) * factor[sig]))
    t_all = np.asarray(t_rows, dtype=float) - float(t_offset)
    keep = t_all >= max(t_start, 0.0) - 1e-12
    if t_end is not None:
        keep &= t_all <= t_end + 1e-12
    rows = np.flatnonzero(keep)
    if len(rows) < MIN_ROWS:
        span = "" if t_end is None else f" up to t_end = {t_end:g} s"
        raise ConfigError(f"{where}: {path.name} has only {len(rows)} samples{span}; a run needs "
                          f"at least {MIN_ROWS} rows")
    trace = Trace(path, t_all[rows])
    for sig, pairs in values.items():
        ks = np.array([k for k, _ in pairs], dtype=int)
        ys = np.array([y for _, y in pairs], dtype=float)
        sel = keep[ks] if ks.size else np.zeros(0, bool)
        ks, ys = ks[sel], ys[sel]
        if ks.size < MIN_SAMPLES:
            raise ConfigError(
                f"{where}: column '{header[index[sig]]}' ({sig}) has only {ks.size} samples; a "
                f"signal needs at least {MIN_SAMPLES}: measure longer or list it in ignore")
        trace.channels[sig] = Channel(sig, t_all[ks], ys, unit_of[sig], header[index[sig]])
    return trace
