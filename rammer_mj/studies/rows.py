"""A study's rows: the columns, their types, and reading them back without trusting them.

One row per trial: ``index``, the varied inputs, the trial's summary figures
(:data:`SUMMARY_COLUMNS`, less the nested config), ``timestep`` (the step the
trial used, resolved if it was "auto"), ``warnings`` (the summary's warnings,
joined) and ``error`` (empty unless the trial failed: then every summary cell
is empty).

results.csv is written with one row a line, so a line is a row.  Reading it
back (:func:`read_results`) checks every line: UTF-8, no NUL, the number of
cells, every cell's type (an int where an int belongs, ``True``/``False``
where a bool does), the words a column can hold, the inputs equal to that
trial's in study.json, and the summary consistent with itself (a rammed row
has a time and a verdict; an error row has nothing else; the cycle's cells of
MODEL.md §7d agree with the ram's: an outcome other than "not rammed" only
beside rammed=True, with its depth and retention; no negative depth, force
peak or time; ``suspect`` exactly when there are warnings; a reversal time with
its cause; a cycle time only for a complete cycle).  A line that fails is
dropped and named; its trial runs again.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..config import PARAMS, param
from ..outcome import OUTCOMES
from ..table1 import VERDICTS

__all__ = ["ROW_TAIL", "SUMMARY_COLUMNS", "ReadResult", "csv_line", "input_cell",
           "parquet_bytes", "read_results", "read_rows", "row_columns", "table_csv"]

# The summary keys of a trial that become columns (results.make_result, less "config",
# "warnings" and "table1_band"), with their types: the paper's ram, then the cycle's
# (MODEL.md §7d; empty where they do not apply, e.g. in ram mode).
_SUMMARY_TYPES: dict[str, str] = {
    "engine": "str", "motor": "str", "rammed": "bool", "reason": "str", "verdict": "str",
    "t_ram": "float", "v_shell_end": "float", "v_rammer_end": "float", "t_engage": "float",
    "p1_max": "float", "p2_max": "float", "p1_mean_steady": "float", "p2_mean_steady": "float",
    "q_supply_mean": "float", "v_shell_max": "float", "cavitation": "bool", "t_end": "float",
    "steps": "int",
    "outcome": "str", "outcome_detail": "str", "s_max": "float", "f_band_max": "float",
    "f_retention": "float", "retention_margin": "float", "t_reverse": "float",
    "reverse_cause": "str", "f_held": "float", "cycle_time": "float", "oil_cycle": "float",
    "p1_max_cycle": "float", "p2_max_cycle": "float", "f_link_max": "float",
    "engaged_at_end": "bool", "gap_at_end": "float", "suspect": "bool",
    # MODEL.md §8, source.kind = "pump" only (empty for a pressure source)
    "p_s_min": "float", "p_s_mean_steady": "float", "q_pump_mean": "float",
}
SUMMARY_COLUMNS = tuple(_SUMMARY_TYPES)
# After the summary: the step used [s], the warnings (joined by " | "), the error.
ROW_TAIL = ("timestep", "warnings", "error")
_TYPES = {**_SUMMARY_TYPES, "index": "int", "timestep": "float", "warnings": "str",
          "error": "str"}
# Cells a normal (not failed) row must have; the rest may be empty (e.g. t_ram unrammed).
_REQUIRED = ("engine", "motor", "rammed", "reason", "verdict", "p1_max", "p2_max",
             "p1_mean_steady", "p2_mean_steady", "q_supply_mean", "v_shell_max", "cavitation",
             "t_end", "steps", "timestep", "oil_cycle", "p1_max_cycle", "p2_max_cycle",
             "f_link_max", "suspect")
# How a trial can end (simulation.py and reference/, CYCLE.md): a ram's ends, a cycle's.
REASONS = ("end position reached", "fell back", "stroke stop", "stalled", "duration exceeded",
           "cycle complete")
REVERSE_CAUSES = ("pressure switch", "position switch", "timeout")
_WORDS = {"engine": ("mujoco", "reference"), "verdict": VERDICTS,
          "motor": param("motor").choices, "reason": REASONS, "outcome": OUTCOMES,
          "reverse_cause": REVERSE_CAUSES}
# Figures that cannot be negative: a depth, a peak of a force that starts at 0, a time.
# (Not oil_cycle: a surging source can take oil back.)
_NON_NEGATIVE = ("s_max", "f_band_max", "f_retention", "retention_margin", "cycle_time",
                 "gap_at_end", "t_reverse")
_PARAM = {p.key: p for p in PARAMS}


def row_columns(keys: Sequence[str]) -> list[str]:
    """The columns of a study varying ``keys``."""
    return ["index", *keys, *(c for c in SUMMARY_COLUMNS if c not in keys), *ROW_TAIL]


def _fmt(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, float):
        return repr(v)
    return str(v)


def input_cell(trial: Mapping[str, Any], key: str) -> str:
    """The cell of an input: empty if the trial leaves the key at the base, ``none`` for an
    optional key set to none."""
    if key not in trial:
        return ""
    v = trial[key]
    if v is None:
        return "none"
    return _fmt(v)


def csv_line(cells: Sequence[str]) -> str:
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow(cells)
    return buf.getvalue()


def row_cells(row: Mapping[str, Any], trial: Mapping[str, Any] | None,
              columns: Sequence[str], keys: Sequence[str]) -> list[str]:
    keyset = set(keys)
    return [input_cell(trial, c) if (trial is not None and c in keyset) else _fmt(row.get(c))
            for c in columns]


def table_csv(rows: Sequence[Mapping[str, Any]], columns: Sequence[str],
              trials: Sequence[Mapping[str, Any]] | None = None,
              keys: Sequence[str] = ()) -> str:
    """CSV text of rows; with ``trials``, the input cells are written from the trials."""
    out = [csv_line(columns)]
    for r in rows:
        trial = trials[r["index"]] if trials is not None else None
        out.append(csv_line(row_cells(r, trial, columns, keys)))
    return "".join(out)


class BadCell(ValueError):
    pass


def _typed(column: str, text: str) -> Any:
    """A cell's value by its column's type; BadCell if it is not one."""
    if text == "":
        return None
    kind = _TYPES.get(column)
    p = _PARAM.get(column)
    if kind is None and p is not None:  # an input column
        low = text.lower()
        if p.kind == "optional" and low == "none":
            return None
        if low in p.words:
            return low
        kind = {"float": "float", "optional": "float", "bool": "bool"}.get(p.kind, "choice")
        if kind == "choice":
            if text not in p.choices:
                raise BadCell(f"{column!r} is {text!r}, not one of {', '.join(p.choices)}")
            return text
    if kind == "int":
        try:
            return int(text)
        except ValueError:
            raise BadCell(f"{column!r} is {text[:20]!r}, not a whole number") from None
    if kind == "bool":
        if text not in ("True", "False"):
            raise BadCell(f"{column!r} is {text[:20]!r}, not True/False")
        return text == "True"
    if kind == "float":
        try:
            x = float(text)
        except ValueError:
            raise BadCell(f"{column!r} is {text[:20]!r}, not a number") from None
        if not math.isfinite(x) and column in _TYPES:
            raise BadCell(f"{column!r} is {text!r}, not a finite number")
        return x
    if column in _WORDS and text not in _WORDS[column]:
        raise BadCell(f"{column!r} is {text[:20]!r}, not one of {', '.join(_WORDS[column])}")
    return text


def _consistent(row: Mapping[str, Any], inputs: set[str]) -> None:
    """A row's summary cells agree with each other (BadCell naming the first that does not)."""
    summary = [c for c in (*SUMMARY_COLUMNS, "timestep", "warnings")
               if c in row and c not in inputs]
    if row.get("error"):
        full = [c for c in summary if row.get(c) is not None]
        if full:
            raise BadCell(f"an error row with {full[0]!r} filled in")
        return
    for c in _REQUIRED:
        if c in row and c not in inputs and row[c] is None:
            raise BadCell(f"{c!r} is empty")
    if row.get("rammed"):
        if row.get("verdict") == "not rammed" or row.get("t_ram") is None \
                or row.get("v_shell_end") is None:
            raise BadCell("'rammed' is True without a time, velocity and verdict")
    elif "rammed" in row and row.get("verdict") != "not rammed":
        raise BadCell(f"'rammed' is False beside verdict {row.get('verdict')!r}")
    if "steps" in row and row["steps"] is not None and row["steps"] < 1:
        raise BadCell(f"'steps' is {row['steps']}")
    _consistent_cycle(row)


def _consistent_cycle(row: Mapping[str, Any]) -> None:
    """The cycle's cells (MODEL.md §7d) agree with each other and with the ram's."""
    for c in _NON_NEGATIVE:
        if row.get(c) is not None and row[c] < 0:
            raise BadCell(f"{c!r} is {row[c]!r}, below 0")
    if "suspect" in row and row["suspect"] is not None and \
            row["suspect"] != bool(row.get("warnings")):
        raise BadCell(f"'suspect' is {row['suspect']} beside "
                      f"{'warnings' if row.get('warnings') else 'no warnings'}")
    outcome = row.get("outcome")
    if outcome is not None and "rammed" in row:
        if (outcome == "not rammed") == bool(row["rammed"]):
            raise BadCell(f"'outcome' is {outcome!r} beside rammed={row['rammed']}")
        if row["rammed"] and (row.get("s_max") is None or row.get("f_retention") is None):
            raise BadCell(f"'outcome' is {outcome!r} without a seating depth and retention")
    if (row.get("t_reverse") is None) != (row.get("reverse_cause") is None) \
            and "t_reverse" in row and "reverse_cause" in row:
        raise BadCell("'t_reverse' and 'reverse_cause' are not both filled in or both empty")
    if row.get("cycle_time") is not None and row.get("reason") not in (None, "cycle complete"):
        raise BadCell(f"a 'cycle_time' beside reason {row.get('reason')!r}")
    if row.get("rammed") and "engaged_at_end" in row and row["engaged_at_end"] is None:
        raise BadCell("'rammed' is True without 'engaged_at_end'")


@dataclass
class ReadResult:
    """The rows that passed, by trial index, and the lines dropped (line number, reason)."""

    rows: dict[int, dict[str, Any]] = field(default_factory=dict)
    dropped: list[tuple[int, str]] = field(default_factory=list)

    def note(self, name: str = "results.csv") -> str | None:
        """The one line that names the dropped lines (None if none was)."""
        if not self.dropped:
            return None
        shown = "; ".join(f"line {n}: {why}" for n, why in self.dropped[:3])
        more = f"; and {len(self.dropped) - 3} more" if len(self.dropped) > 3 else ""
        return (f"{name}: dropped {len(self.dropped)} bad line"
                f"{'s' if len(self.dropped) > 1 else ''}, their trials run again ({shown}{more})")


def _lines(data: bytes):
    """(line number, bytes) of each complete line; a last line without its newline is torn."""
    parts = data.split(b"\n")
    tail = parts.pop()   # b"" if the file ends with a newline
    for n, raw in enumerate(parts, start=1):
        yield n, raw, False
    if tail:
        yield len(parts) + 1, tail, True


def read_results(path: str | Path, columns: Sequence[str],
                 trials: Sequence[Mapping[str, Any]], keys: Sequence[str]) -> ReadResult:
    """Every row of a results.csv that is a right row of this study (see the module doc)."""
    out = ReadResult()
    try:
        data = Path(path).read_bytes()
    except FileNotFoundError:
        return out
    keyset = set(keys)
    n_trials = len(trials)
    for n, raw, torn in _lines(data):
        if torn:
            out.dropped.append((n, "cut short (the sweep stopped while writing it)"))
            continue
        try:
            text = raw.decode("utf-8")
        except UnicodeDecodeError:
            out.dropped.append((n, "not valid UTF-8"))
            continue
        if "\x00" in text:
            out.dropped.append((n, "holds a NUL byte"))
            continue
        text = text.removesuffix("\r")
        try:
            cells = next(csv.reader([text]), [])
        except csv.Error as err:
            out.dropped.append((n, f"not CSV ({err})"))
            continue
        if n == 1:
            if cells != list(columns):
                out.dropped.append((n, "the header is not this study's columns (read by "
                                    "position)"))
            continue
        if len(cells) != len(columns):
            out.dropped.append((n, f"{len(cells)} cells, not {len(columns)}"))
            continue
        try:
            row = {c: _typed(c, s) for c, s in zip(columns, cells, strict=True)}
            i = row["index"]
            if i is None or not 0 <= i < n_trials:
                raise BadCell(f"'index' is {cells[0][:20]!r}, not a trial of this study "
                              f"(0–{n_trials - 1})")
            for c, s in zip(columns, cells, strict=True):
                if c in keyset and s != input_cell(trials[i], c):
                    raise BadCell(f"trial {i}'s {c} is {s[:20]!r}, study.json says "
                                  f"{input_cell(trials[i], c)!r}")
            _consistent(row, keyset)
        except BadCell as err:
            out.dropped.append((n, str(err)))
            continue
        if i in out.rows:
            out.dropped.append((n, f"trial {i} again (the first one is kept)"))
            continue
        out.rows[i] = row
    return out


def read_rows(path: str | Path) -> list[dict[str, Any]]:
    """The rows of a results.csv (typed by their header), in file order; lines that are
    not rows of it (torn, wrong cells) are skipped.  For studies, :func:`read_results`."""
    data = Path(path).read_bytes()
    header: list[str] | None = None
    rows = []
    for _, raw, torn in _lines(data):
        if torn:
            continue
        try:
            cells = next(csv.reader([raw.decode("utf-8")]), [])
        except (UnicodeDecodeError, csv.Error):
            continue
        if header is None:
            header = cells
            continue
        if len(cells) != len(header):
            continue
        try:
            rows.append({c: _typed(c, s) for c, s in zip(header, cells, strict=True)})
        except BadCell:
            continue
    return rows


def parquet_bytes(rows: Sequence[Mapping[str, Any]], columns: Sequence[str]) -> bytes | None:
    """results.parquet's bytes, or None without pyarrow."""
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        return None
    arrays = {}
    for c in columns:
        vals = [r.get(c) for r in rows]
        kinds = {type(v) for v in vals if v is not None}
        if kinds == {int, float}:
            vals = [None if v is None else float(v) for v in vals]
        elif len(kinds) > 1:
            vals = [None if v is None else str(v) for v in vals]
        arrays[c] = pa.array(vals)
    sink = pa.BufferOutputStream()
    pq.write_table(pa.table(arrays), sink)
    return sink.getvalue().to_pybytes()
