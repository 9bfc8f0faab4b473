"""The paper's design comparison: the linear motor against the rotary one (MODEL.md §6 items 5, 6).

``rammer-mj compare`` runs both drive trains on the same shell, tray and
source, prints the comparison table and a line per paper claim saying
whether this configuration bears it out, and writes compare.csv,
compare.json and compare.png (the paper's Figs. 5–8 side by side).
"""

from __future__ import annotations

import argparse
import csv
import io
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .config import Config
from .results import TrialResult, _jsonable, check_out_dir, write_files

__all__ = ["Claim", "claims", "compare", "register", "ROW_KEYS"]

MOTORS = ("linear", "rotary")

# Columns of compare.csv, after motor and elevation.
ROW_KEYS = ("rammed", "reason", "t_ram", "v_shell_end", "v_rammer_end", "p1_mean_steady",
            "p2_mean_steady", "p1_max", "p2_max", "q_supply_mean", "cavitation", "verdict")

# The paper's figures (MODEL.md §6): supply 3e-3 against 0.5e-3 m³/s.
PAPER_SUPPLY = {"linear": 3e-3, "rotary": 0.5e-3}
SIMILAR_TIME = 0.15      # "after a similar time interval": within 15 %
SAME_VELOCITY = 0.10     # "the velocities are same": within 10 %


@dataclass
class Claim:
    item: str
    claim: str
    holds: bool
    detail: str

    def line(self) -> str:
        mark = "yes" if self.holds else "NO "
        return f"  [{mark}] {self.item}: {self.claim} — {self.detail}"


def _rel(a: float, b: float) -> float:
    return (a - b) / b


def claims(linear: dict[str, Any], rotary: dict[str, Any]) -> list[Claim]:
    """Whether two summaries (same elevation) bear out the paper's claims."""
    out: list[Claim] = []
    if not (linear["rammed"] and rotary["rammed"]):
        who = [m for m, s in (("linear", linear), ("rotary", rotary)) if not s["rammed"]]
        detail = f"not rammed: {', '.join(who)}"
        for item, text in (("§6.5", "similar time to the end position"),
                           ("§6.5", "the same shell velocities"),
                           ("§6.5", "lower pressures with the rotary motor"),
                           ("§6.6", "supply about 3e-3 against 0.5e-3 m³/s")):
            out.append(Claim(item, text, False, detail))
        return out
    dt = _rel(rotary["t_ram"], linear["t_ram"])
    out.append(Claim("§6.5", "similar time to the end position", abs(dt) <= SIMILAR_TIME,
                     f"rotary {rotary['t_ram']:.3f} s vs linear {linear['t_ram']:.3f} s "
                     f"({dt:+.1%}; within ±{SIMILAR_TIME:.0%} counts as similar)"))
    dv = _rel(rotary["v_shell_end"], linear["v_shell_end"])
    out.append(Claim("§6.5", "the same shell velocities", abs(dv) <= SAME_VELOCITY,
                     f"rotary {rotary['v_shell_end']:.3f} m/s vs linear "
                     f"{linear['v_shell_end']:.3f} m/s ({dv:+.1%}; ±{SAME_VELOCITY:.0%})"))
    d1 = _rel(rotary["p1_mean_steady"], linear["p1_mean_steady"])
    d2 = _rel(rotary["p2_mean_steady"], linear["p2_mean_steady"])
    out.append(Claim("§6.5", "lower pressures with the rotary motor", d1 < 0 and d2 < 0,
                     f"steady p1 {rotary['p1_mean_steady'] / 1e6:.2f} vs "
                     f"{linear['p1_mean_steady'] / 1e6:.2f} MPa ({d1:+.0%}), p2 "
                     f"{rotary['p2_mean_steady'] / 1e6:.2f} vs "
                     f"{linear['p2_mean_steady'] / 1e6:.2f} MPa ({d2:+.0%})"))
    ql, qr = linear["q_supply_mean"], rotary["q_supply_mean"]
    ratio = ql / qr if qr > 0 else float("inf")
    paper_ratio = PAPER_SUPPLY["linear"] / PAPER_SUPPLY["rotary"]
    near = all(abs(_rel(q, PAPER_SUPPLY[m])) <= 0.25 for m, q in (("linear", ql), ("rotary", qr)))
    out.append(Claim("§6.6", "supply about 3e-3 against 0.5e-3 m³/s (a sixth of the oil)",
                     near and ratio > 3,
                     f"{ql:.2e} vs {qr:.2e} m³/s, the rotary needs 1/{ratio:.1f} of the "
                     f"linear's oil (paper 1/{paper_ratio:.0f}; each within ±25 % of the "
                     "paper's figure counts)"))
    return out


def compare(config: Config, elevations: list[float] | None = None,
            engine: str = "mujoco") -> dict[str, Any]:
    """Run both motors at each elevation; return results, rows and claims."""
    from .simulation import run_trial
    from .stability import check_timestep

    elevations = elevations or [config["mechanics.elevation_deg"]]
    configs = {(j, m): config.replace({"motor": m, "mechanics.elevation_deg": j})
               for j in elevations for m in MOTORS}
    for cfg in configs.values():
        check_timestep(cfg)  # every refusal before any work
    results = {key: run_trial(cfg, engine=engine) for key, cfg in configs.items()}
    rows = []
    for (j, m), r in results.items():
        row = {"motor": m, "elevation_deg": j}
        row.update({k: r.summary[k] for k in ROW_KEYS})
        rows.append(row)
    verdicts = {j: claims(results[(j, "linear")].summary, results[(j, "rotary")].summary)
                for j in elevations}
    return {"elevations": elevations, "results": results, "rows": rows, "claims": verdicts}


def _table(rows: list[dict[str, Any]], elevations: list[float]) -> str:
    spec = [
        ("time to ram", "t_ram", lambda v: "—" if v is None else f"{v:.3f} s"),
        ("shell velocity at end", "v_shell_end", lambda v: "—" if v is None else f"{v:.3f} m/s"),
        ("steady p1", "p1_mean_steady", lambda v: f"{v / 1e6:.2f} MPa"),
        ("steady p2", "p2_mean_steady", lambda v: f"{v / 1e6:.2f} MPa"),
        ("peak p1", "p1_max", lambda v: f"{v / 1e6:.2f} MPa"),
        ("peak p2", "p2_max", lambda v: f"{v / 1e6:.2f} MPa"),
        ("mean supply flow", "q_supply_mean", lambda v: f"{v * 1e3:.3f} L/s"),
        ("", "q_supply_mean", lambda v: f"{v:.2e} m³/s"),
        ("Table 1 verdict", "verdict", str),
        ("cavitation", "cavitation", lambda v: "yes" if v else "no"),
    ]
    by = {(r["elevation_deg"], r["motor"]): r for r in rows}
    heads = [f"{m} {j:g}°" for j in elevations for m in MOTORS]
    width = max(14, *(len(h) for h in heads))
    lines = [f"{'':24s}" + "".join(f"{h:>{width}s}" for h in heads)]
    for label, key, fmt in spec:
        cells = [fmt(by[(j, m)][key]) for j in elevations for m in MOTORS]
        lines.append(f"{label:24s}" + "".join(f"{c:>{width}s}" for c in cells))
    return "\n".join(lines)


def _csv(rows: list[dict[str, Any]]) -> str:
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=["motor", "elevation_deg", *ROW_KEYS],
                       lineterminator="\n")
    w.writeheader()
    w.writerows(rows)
    return buf.getvalue()


def write(report: dict[str, Any], out: Path) -> Path:
    """compare.csv, compare.json and compare.png into ``out`` (all or nothing)."""
    from .plots import plot_compare

    doc = {
        "rows": report["rows"],
        "claims": {f"{j:g}": [c.__dict__ for c in cl] for j, cl in report["claims"].items()},
        "config": next(iter(report["results"].values())).config.to_dict(),
    }
    res: dict[str, list[TrialResult]] = {m: [] for m in MOTORS}
    for (_, m), r in report["results"].items():
        res[m].append(r)
    return write_files(out, {
        "compare.csv": _csv(report["rows"]),
        "compare.json": json.dumps(_jsonable(doc), indent=2) + "\n",
        "compare.png": plot_compare([res["linear"], res["rotary"]]),
    })


def cmd_compare(args: argparse.Namespace) -> int:
    from .cli import config_from_args, default_out

    cfg = config_from_args(args)
    elevations = list(dict.fromkeys(args.elevation)) if args.elevation else None
    for j in elevations or ():
        cfg.replace({"mechanics.elevation_deg": j})  # validates each
    out = check_out_dir(args.out if args.out else default_out("compare"))
    report = compare(cfg, elevations)
    write(report, out)
    if not args.quiet:
        print("Linear (regenerative cylinder) against rotary (motor, pinion and rack), "
              "same shell, tray and source\n")
        print(_table(report["rows"], report["elevations"]))
        for j, cl in report["claims"].items():
            print(f"\nPaper's claims at {j:g}°:")
            for c in cl:
                print(c.line())
        print(f"\nwritten {out}/compare.csv, compare.json, compare.png")
    return 0


def _elevation(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"{text!r} is not a number of degrees; give them apart, e.g. --elevation 0 30 60"
        ) from None


def register(sub) -> None:
    from .cli import add_config_options

    p = sub.add_parser("compare", help="linear against rotary motor (the paper's comparison)")
    add_config_options(p)
    p.add_argument("--elevation", nargs="+", type=_elevation, metavar="DEG",
                   help="elevations to compare at (default: the configuration's)")
    p.add_argument("--out", metavar="DIR",
                   help="output folder (default rammer-runs/compare-<time>)")
    p.add_argument("--quiet", "-q", action="store_true", help="write the files only")
    p.set_defaults(func=cmd_compare)
