"""``rammer-mj inspect`` and the ``trial --measure`` hook."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

from ..config import ConfigError
from .display import ci_text, shown, symbol, value_text

__all__ = ["register", "cmd_inspect", "measure_writer", "format_inspection"]


def measure_writer(path: str | None) -> Callable[..., dict[str, str]] | None:
    """``trial --measure SENSORS.toml``: read the sensors now (a bad file stops the trial before
    anything is written); return what renders measured.csv from the trial, or None.  The
    trial writes it with its other files, so the folder stays one trial's output."""
    if not path:
        return None
    from .sensors import MEASURED_CSV, load_sensors, render_measured

    sensors = load_sensors(path)

    def render(result, out, quiet: bool = False) -> dict[str, str]:
        if not quiet:
            print(f"  measured           {Path(out) / MEASURED_CSV} ("
                  + "; ".join(s.describe() for s in sensors.sensors.values()) + ")")
        return {MEASURED_CSV: render_measured(result, sensors)}

    return render


_WORD = {"pass": "PASS", "fail": "FAIL", "incomplete": "INCOMPLETE"}


def format_inspection(doc: dict[str, Any]) -> str:
    """The printed summary of an inspection (people's units)."""
    runs = ", ".join(f"{r['name']} ({r['kind']}, {r['elevation_deg']:g}°)" for r in doc["runs"])
    lines = [f"inspection: {doc['title']}", f"  runs               {runs}"]
    lines.append(f"  {'parameter':34s} {'fitted':>10s}  {'95 % interval':>22s} "
                 f"{'stage 1':>10s}  unit")
    for key, p in doc["parameters"].items():
        unit, _ = shown(key)
        lo, hi = (float("inf") if x is None else x for x in p["ci95"])
        mark = "" if p["identifiable"] else "  NOT SETTLED"
        lines.append(f"  {symbol(key):6s} {key:27s} {value_text(key, p['value']):>10s}  "
                     f"{ci_text(key, lo, hi, p['value']):>22s} "
                     f"{value_text(key, p['stage1']):>10s}  {unit}{mark}")
    fit = doc["fit"]
    lines.append(f"  residual scale     s² = {fit['residual_scale']:.3g} (1: the traces fit to "
                 f"their noise), {fit['evaluations']} evaluations, step "
                 f"{fit['timestep_s'] * 1e3:.3g} ms, {doc['timing_s']['total']:.1f} s")
    v = doc["verdict"]
    for r in v["elevations"]:
        vend = "not rammed" if r["v_end"] is None else f"{r['v_end']:.3f} m/s"
        span = "" if r["v_end_p2_5"] is None else \
            f" (95 %: {r['v_end_p2_5']:.3f}–{r['v_end_p97_5']:.3f})"
        seat = "" if r.get("outcome") is None else f", {r['outcome']}" + (
            "" if r.get("retention_margin") is None else
            f", margin {r['retention_margin']:.2f}")
        lines.append(f"  at {r['elevation_deg']:>5g}°          {vend}{span}, {r['verdict']}, "
                     f"P(in band) {r['p_inside']:.2f}{seat}")
    for w in doc["warnings"]:
        lines.append(f"  warning            {w}")
    word = _WORD[doc["status"]]
    if doc["status"] == "pass" and doc["warnings"]:
        word = "PASS, WITH WARNINGS"
    lines.append(f"  verdict            {word}: {doc['reason']}")
    return "\n".join(lines)


def cmd_inspect(args: argparse.Namespace) -> int:
    from ..cli import default_out
    from .workflow import inspect

    if args.workers is not None and args.workers < 1:
        raise ConfigError(f"--workers {args.workers}: use a whole number ≥ 1")
    out = Path(args.out) if args.out else default_out("inspect")
    tty = sys.stderr.isatty() and not args.quiet

    def progress(msg: str) -> None:
        if tty:
            print(f"\r\033[Krammer-mj inspect: {msg}", end="", file=sys.stderr, flush=True)

    try:
        doc = inspect(args.inspection, out, workers=args.workers, progress=progress)
    finally:
        if tty:
            print("\r\033[K", end="", file=sys.stderr, flush=True)
    if not args.quiet:
        print(format_inspection(doc))
        print(f"  written            {out}/" + ", ".join(doc["outputs"]))
    if args.strict and doc["status"] != "pass":
        return 1
    return 0


def register(subparsers) -> None:
    """Add ``rammer-mj inspect`` to the command line."""
    p = subparsers.add_parser(
        "inspect", help="identify a gun's parameters from measured traces and judge its rammer",
        description="Fit the model to measured runs (off-load, ram, cycle) of one gun: the\n"
                    "paper's closed-form estimates (stage 1), a least-squares fit with 95 %\n"
                    "intervals (stage 2), which sensor would settle what is not identifiable,\n"
                    "and the verdict over elevation. Writes inspection.json, fitted.toml,\n"
                    "the plots and report.html into --out.",
        epilog="example:\n  rammer-mj inspect examples/inspection/inspection.toml --out runs/insp\n"
               "exit status: 0 the inspection ran (whatever its verdict; --strict: only when it "
               "passes), 1 --strict and not passed, 2 bad input",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("inspection", metavar="INSPECTION.toml",
                   help="the inspection file (runs, fit, verdict; see the README)")
    p.add_argument("--out", metavar="DIR",
                   help="output folder (default rammer-runs/inspect-<time>)")
    p.add_argument("--workers", type=int, metavar="N",
                   help="parallel processes for the trials (default the CPU count; 1: this "
                        "process)")
    p.add_argument("--strict", action="store_true", help="exit 1 unless the inspection passes")
    p.add_argument("--quiet", "-q", action="store_true", help="print nothing")
    p.set_defaults(func=cmd_inspect)
