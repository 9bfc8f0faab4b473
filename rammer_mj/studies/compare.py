"""The paper's design comparison: the linear motor against the rotary one, at each elevation.

Both drive trains run on the same shell, tray and source, through the studies'
executor (in parallel); the result is one row per column (a motor, by default)
and elevation, the paper's claims judged at each elevation (:mod:`.claims`),
the cycle's figures (MODEL.md §7d: outcome, seating depth, retention and its
margin, held thrust, cycle time, oil per cycle) and what the rotary motor's
smaller held thrust means for seating (:mod:`.held`), and compare.csv,
compare.json and compare.png, written as one folder.

The columns are a list of :class:`Column` (a name, a title, the inputs it sets
on the base configuration): :data:`MOTOR_COLUMNS` is the paper's pair; another
comparison passes its own (``compare(cfg, columns=[...])``).  The paper's claims
and the held-thrust note are judged when the columns are that pair.
"""

from __future__ import annotations

import csv
import io
import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..config import Config
from ..output import jsonable, write_files
from ..results import TrialResult
from .claims import claims
from .executor import Pool
from .held import held_thrust
from .runner import evaluate
from .study import Study, check_trials
from .trial import run_result

__all__ = ["MOTORS", "MOTOR_COLUMNS", "ROW_KEYS", "Column", "compare", "cycle_lines",
           "table_lines", "write"]

MOTORS = ("linear", "rotary")


@dataclass(frozen=True)
class Column:
    """One side of a comparison: its name (a row's ``design``), its title, its inputs."""

    name: str
    title: str
    inputs: Mapping[str, Any] = field(default_factory=dict)


MOTOR_COLUMNS = (Column("linear", "linear motor (regenerative cylinder)", {"motor": "linear"}),
                 Column("rotary", "rotary motor (pinion and rack)", {"motor": "rotary"}))

# Columns of compare.csv, after design, motor and elevation: the ram's (the paper's), then
# the cycle's (MODEL.md §7d; empty in ram mode).
ROW_KEYS = ("rammed", "reason", "t_ram", "v_shell_end", "v_rammer_end", "p1_mean_steady",
            "p2_mean_steady", "p1_max", "p2_max", "q_supply_mean", "cavitation", "verdict",
            "outcome", "s_max", "f_retention", "retention_margin", "f_held", "t_reverse",
            "reverse_cause", "cycle_time", "oil_cycle", "p1_max_cycle", "p2_max_cycle",
            "suspect", "warnings", "timestep")


def compare(config: Config, elevations: list[float] | None = None, engine: str = "mujoco", *,
            workers: int | None = None, executor=None, pool: Pool | None = None,
            progress: bool | None = False,
            columns: Sequence[Column] = MOTOR_COLUMNS) -> dict[str, Any]:
    """Run every column at each elevation; return results, rows, claims and held thrusts.

    ``{"elevations": [...], "columns": [Column, ...], "results": {(elevation, name):
    TrialResult}, "rows": [...], "claims": {elevation: [Claim, ...]}, "held":
    {elevation: {...} or None}}`` (claims and held thrusts for the paper's two motors
    only, else empty).  Every trial's configuration is checked before any runs.
    """
    elevations = list(elevations or [config["mechanics.elevation_deg"]])
    columns = list(columns)
    keys = [(j, c) for j in elevations for c in columns]
    study = Study(config, [{**c.inputs, "mechanics.elevation_deg": j} for j, c in keys], "list")
    check_trials(study, fix="change --elevation or --set")
    done = evaluate(config, study.trials, run_result, engine=engine, executor=executor,
                    workers=workers, pool=pool, progress=progress, desc="compare")
    results: dict[tuple[float, str], TrialResult] = {
        (j, c.name): r for (j, c), r in zip(keys, done, strict=True)}
    rows = [_row(c.name, j, results[(j, c.name)]) for j, c in keys]
    paper = [c.name for c in columns] == list(MOTORS)
    verdicts = {j: claims(results[(j, "linear")].summary, results[(j, "rotary")].summary)
                for j in elevations} if paper else {}
    held = {j: held_thrust(results[(j, "linear")].summary, results[(j, "rotary")].summary)
            for j in elevations} if paper else {}
    return {"elevations": elevations, "columns": columns, "results": results, "rows": rows,
            "claims": verdicts, "held": held}


def _row(name: str, j: float, r: TrialResult) -> dict[str, Any]:
    row: dict[str, Any] = {"design": name, "motor": r.summary["motor"], "elevation_deg": j}
    row.update({k: r.summary.get(k) for k in ROW_KEYS if k not in ("timestep", "warnings")})
    row["warnings"] = " | ".join(r.summary.get("warnings") or ()) or None
    row["timestep"] = r.config["solver.timestep"]
    return row


def _names(rows: list[dict[str, Any]]) -> list[str]:
    return list(dict.fromkeys(r.get("design", r["motor"]) for r in rows))


def _grid(rows: list[dict[str, Any]], elevations: list[float], cols, names: list[str]
          ) -> list[str]:
    """Aligned lines: per elevation, each figure of ``cols`` for every column side by side."""
    by = {(r["elevation_deg"], r.get("design", r["motor"])): r for r in rows}
    body = {j: [tuple(cell(by[(j, n)]) for n in names) for _, cell in cols] for j in elevations}
    widths = []
    for k, (head, _) in enumerate(cols):
        w = max(6, *(len(c) for j in elevations for c in body[j][k]), *(len(n) for n in names))
        w = max(w, -(-(len(head) - len(names) + 1) // len(names)))  # heading fits
        widths.append(w)
    span = [len(names) * w + len(names) - 1 for w in widths]
    heads = ["elevation", *(f"{h:^{s}s}" for (h, _), s in zip(cols, span, strict=True))]
    subs = ["", *(" ".join(f"{n:>{w}s}" for n in names) for w in widths)]
    lines = ["  ".join(heads).rstrip(),
             "  ".join(f"{s:>{len(h)}s}" for h, s in zip(heads, subs, strict=True))]
    for j in elevations:
        cells = [f"{j:>8g}°"] + [" ".join(f"{c:>{w}s}" for c in cs)
                                 for cs, w in zip(body[j], widths, strict=True)]
        lines.append("  ".join(cells))
    return lines


def _f(v, fmt, scale=1.0):
    return "—" if v is None else f"{v * scale:{fmt}}"


def table_lines(rows: list[dict[str, Any]], elevations: list[float]) -> list[str]:
    """The ram (the paper's figures): one line per elevation, each figure for every column."""
    cols = [  # (heading, cell)
        ("time to ram [s]", lambda r: _f(r["t_ram"], ".3f")),
        ("v_end [m/s]", lambda r: _f(r["v_shell_end"], ".3f")),
        ("steady p1/p2 [MPa]", lambda r: f"{r['p1_mean_steady'] / 1e6:.2f}/"
                                         f"{r['p2_mean_steady'] / 1e6:.2f}"),
        ("peak p1/p2 [MPa]", lambda r: f"{r['p1_max'] / 1e6:.2f}/{r['p2_max'] / 1e6:.2f}"),
        ("supply [L/s]", lambda r: _f(r["q_supply_mean"], ".3f", 1e3)),
        ("Table 1", lambda r: r["verdict"] + ("*" if r["cavitation"] else "")
         + ("!" if r.get("suspect") else "")),
    ]
    lines = _grid(rows, elevations, cols, _names(rows))
    if any(r["cavitation"] for r in rows):
        lines.append("  * a pressure reached the vapour floor (cavitation)")
    if any(r.get("suspect") for r in rows):
        lines.append("  ! suspect: the trial carries warnings (compare.csv's warnings column)")
    return lines


def cycle_lines(rows: list[dict[str, Any]], elevations: list[float]) -> list[str]:
    """The cycle (MODEL.md §7d): outcome, seating depth, retention/margin, held thrust,
    cycle time and oil per cycle; nothing for a ram-mode comparison."""
    if all(r.get("outcome") is None for r in rows):
        return []

    def margin(r):
        if r.get("f_retention") is None:
            return "—"
        m = r.get("retention_margin")
        return f"{r['f_retention'] / 1e3:.2f}/" + ("—" if m is None else f"{m:.1f}")

    cols = [
        ("outcome", lambda r: (r.get("outcome") or "—") + ("!" if r.get("suspect") else "")),
        ("depth [mm]", lambda r: _f(r.get("s_max"), ".1f", 1e3)),
        ("retention [kN]/margin", margin),
        ("held [kN]", lambda r: _f(r.get("f_held"), ".2f", 1e-3)),
        ("cycle [s]", lambda r: _f(r.get("cycle_time"), ".2f")),
        ("oil [L]", lambda r: _f(r.get("oil_cycle"), ".2f", 1e3)),
    ]
    lines = _grid(rows, elevations, cols, _names(rows))
    lines.append("  margin: (retention + tray friction) / weight along the tray, — at 0° "
                 "(§7d); cycle — : not complete")
    return lines


def claims_lines(report: dict[str, Any]) -> list[str]:
    """The claims, one line per elevation, after a line saying how they are judged."""
    from .claims import SAME_VELOCITY, SIMILAR_TIME, SUPPLY_NEAR
    from .claims import claims_lines as lines

    out = [f"Paper's claims (MODEL.md §6.5, §6.6), rotary against linear: similar time "
           f"(±{SIMILAR_TIME:.0%}), the same",
           f"velocity (±{SAME_VELOCITY:.0%}), lower pressures (steady and peak, p1 and p2), "
           f"oil within ±{SUPPLY_NEAR:.0%} of 3e-3, 0.5e-3 m³/s:"]
    return out + lines(report["claims"])


def _csv(rows: list[dict[str, Any]]) -> str:
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=["design", "motor", "elevation_deg", *ROW_KEYS],
                       lineterminator="\n")
    w.writeheader()
    w.writerows(rows)
    return buf.getvalue()


def write(report: dict[str, Any], out: Path) -> Path:
    """compare.csv, compare.json and compare.png as the whole folder ``out``."""
    from .plot_compare import plot_compare

    first = next(iter(report["results"].values()))
    columns = report.get("columns") or list(MOTOR_COLUMNS)
    doc = {
        "rows": report["rows"],
        "claims": {f"{j:g}": [c.__dict__ for c in cl] for j, cl in report["claims"].items()},
        "held_thrust": {f"{j:g}": h for j, h in report.get("held", {}).items()},
        "config": first.config.to_dict(),
    }
    res: dict[str, list[TrialResult]] = {c.name: [] for c in columns}
    for (_, name), r in report["results"].items():
        res[name].append(r)
    return write_files(out, {
        "compare.csv": _csv(report["rows"]),
        "compare.json": json.dumps(jsonable(doc), indent=2) + "\n",
        "compare.png": plot_compare([res[c.name] for c in columns],
                                    [c.title for c in columns]),
    }, kind="compare")
