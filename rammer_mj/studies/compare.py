"""The paper's design comparison: the linear motor against the rotary one, at each elevation.

Both drive trains run on the same shell, tray and source, through the studies'
executor (in parallel); the result is one row per motor and elevation, the
paper's claims judged at each elevation (:mod:`.claims`), and compare.csv,
compare.json and compare.png, written as one folder.
"""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path
from typing import Any

from ..config import Config
from ..output import jsonable, write_files
from ..results import TrialResult
from .claims import claims
from .executor import Pool
from .runner import evaluate
from .study import Study, check_trials
from .trial import run_result

__all__ = ["MOTORS", "ROW_KEYS", "compare", "table_lines", "write"]

MOTORS = ("linear", "rotary")

# Columns of compare.csv, after motor and elevation.
ROW_KEYS = ("rammed", "reason", "t_ram", "v_shell_end", "v_rammer_end", "p1_mean_steady",
            "p2_mean_steady", "p1_max", "p2_max", "q_supply_mean", "cavitation", "verdict",
            "timestep")


def compare(config: Config, elevations: list[float] | None = None, engine: str = "mujoco", *,
            workers: int | None = None, executor=None, pool: Pool | None = None,
            progress: bool | None = False) -> dict[str, Any]:
    """Run both motors at each elevation; return results, rows and claims.

    ``{"elevations": [...], "results": {(elevation, motor): TrialResult},
    "rows": [...], "claims": {elevation: [Claim, ...]}}``.  Every trial's
    configuration is checked before any runs.
    """
    elevations = list(elevations or [config["mechanics.elevation_deg"]])
    keys = [(j, m) for j in elevations for m in MOTORS]
    study = Study(config, [{"motor": m, "mechanics.elevation_deg": j} for j, m in keys], "list")
    check_trials(study, fix="change --elevation or --set")
    done = evaluate(config, study.trials, run_result, engine=engine, executor=executor,
                    workers=workers, pool=pool, progress=progress, desc="compare")
    results: dict[tuple[float, str], TrialResult] = dict(zip(keys, done, strict=True))
    rows = []
    for (j, m), r in results.items():
        row = {"motor": m, "elevation_deg": j}
        row.update({k: r.summary.get(k) for k in ROW_KEYS if k != "timestep"})
        row["timestep"] = r.config["solver.timestep"]
        rows.append(row)
    verdicts = {j: claims(results[(j, "linear")].summary, results[(j, "rotary")].summary)
                for j in elevations}
    return {"elevations": elevations, "results": results, "rows": rows, "claims": verdicts}


def table_lines(rows: list[dict[str, Any]], elevations: list[float]) -> list[str]:
    """One line per elevation: each figure for the linear motor, then the rotary."""
    by = {(r["elevation_deg"], r["motor"]): r for r in rows}

    def f(v, fmt, scale=1.0):
        return "—" if v is None else f"{v * scale:{fmt}}"

    cols = [  # (heading, cell)
        ("time to ram [s]", lambda r: f(r["t_ram"], ".3f")),
        ("v_end [m/s]", lambda r: f(r["v_shell_end"], ".3f")),
        ("steady p1/p2 [MPa]", lambda r: f"{r['p1_mean_steady'] / 1e6:.2f}/"
                                         f"{r['p2_mean_steady'] / 1e6:.2f}"),
        ("peak p1/p2 [MPa]", lambda r: f"{r['p1_max'] / 1e6:.2f}/{r['p2_max'] / 1e6:.2f}"),
        ("supply [L/s]", lambda r: f(r["q_supply_mean"], ".3f", 1e3)),
        ("Table 1", lambda r: r["verdict"] + ("*" if r["cavitation"] else "")),
    ]
    body = {j: [(cell(by[(j, "linear")]), cell(by[(j, "rotary")])) for _, cell in cols]
            for j in elevations}
    widths = []
    for k, (head, _) in enumerate(cols):
        w = max(6, *(len(c) for j in elevations for c in body[j][k]))
        w = max(w, (len(head) - 1 + 1) // 2)
        widths.append(w)
    heads = ["elevation", *(f"{h:^{2 * w + 1}s}" for (h, _), w in zip(cols, widths, strict=True))]
    subs = ["", *(f"{'linear':>{w}s} {'rotary':>{w}s}" for w in widths)]
    lines = ["  ".join(heads).rstrip(),
             "  ".join(f"{s:>{len(h)}s}" for h, s in zip(heads, subs, strict=True))]
    for j in elevations:
        cells = [f"{j:>8g}°"] + [f"{a:>{w}s} {b:>{w}s}"
                                 for (a, b), w in zip(body[j], widths, strict=True)]
        lines.append("  ".join(cells))
    if any(r["cavitation"] for r in rows):
        lines.append("  * a pressure reached the vapour floor (cavitation)")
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
    w = csv.DictWriter(buf, fieldnames=["motor", "elevation_deg", *ROW_KEYS],
                       lineterminator="\n")
    w.writeheader()
    w.writerows(rows)
    return buf.getvalue()


def write(report: dict[str, Any], out: Path) -> Path:
    """compare.csv, compare.json and compare.png as the whole folder ``out``."""
    from .plot_compare import plot_compare

    first = next(iter(report["results"].values()))
    doc = {
        "rows": report["rows"],
        "claims": {f"{j:g}": [c.__dict__ for c in cl] for j, cl in report["claims"].items()},
        "config": first.config.to_dict(),
    }
    res: dict[str, list[TrialResult]] = {m: [] for m in MOTORS}
    for (_, m), r in report["results"].items():
        res[m].append(r)
    return write_files(out, {
        "compare.csv": _csv(report["rows"]),
        "compare.json": json.dumps(jsonable(doc), indent=2) + "\n",
        "compare.png": plot_compare([res["linear"], res["rotary"]]),
    }, kind="compare")
