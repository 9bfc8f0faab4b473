"""The paper's design remark, tested: the original cylinder, the regenerative one, the rotary motor.

The paper: "the linear hydraulic motor applied in the original ramming device
design has failed to achieve the ramming velocity at given pressures and
flows".  The original design is the plain differential cylinder
(``linear.circuit = "differential"``, MODEL.md §8), the regenerative one is §3a,
the rotary motor §3b.  ``rammer-mj compare --designs original,regenerative,rotary``:

1. the designs side by side on the configuration's own source (a row each, per
   elevation);
2. with the pump supply (``source.kind = "pump"``) a sweep over its flow limit
   ``supply.pump_flow`` for every design asked (the remark is about the two
   linear ones; the rotary motor draws a sixth of their oil), each trial judged
   *good* when it rams
   within Table 1's velocity band and (cycle mode) seats the shell;
3. for each design the flow limit at which it starts to fail — the smallest
   grid flow from which every larger one is good, bracketed by the largest
   failing flow below it and narrowed by a few bisection rounds (geometric);
4. the remark holds for the flow limits between the regenerative design's
   threshold and the original's: there the original fails and the
   regenerative does not.  Above both, both are good; below both, both fail.

Every trial runs on the studies' executor (:func:`.runner.evaluate`, one pool).
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from ..config import Config, ConfigError
from ..output import jsonable, write_files
from .executor import Pool
from .runner import evaluate
from .study import Study, check_trials
from .trial import one_line

__all__ = ["DESIGNS", "FLOWS", "add_design_options", "cmd_designs", "compare_designs",
           "design_row", "good", "parse_designs", "remark_lines", "table_lines", "write"]

# The designs as configuration keys (MODEL.md §3a, §3b, §8).
DESIGNS: dict[str, dict[str, Any]] = {
    "original": {"motor": "linear", "linear.circuit": "differential"},
    "regenerative": {"motor": "linear", "linear.circuit": "regenerative"},
    "rotary": {"motor": "rotary"},
}
LABELS = {"original": "original (differential cylinder)",
          "regenerative": "regenerative cylinder", "rotary": "rotary motor"}

# The default sweep of the pump's flow limit [m³/s]: geometric from below both linear
# designs' Table 1 limit (0.3 m/s needs (S1 − S2)·0.3 = 0.48 L/s, S1·0.3 = 0.59 L/s at
# the defaults) to the default pump, 4.5 L/s.
FLOWS = tuple(float(q) for q in np.geomspace(0.3e-3, 4.5e-3, 10))
REFINE_ROUNDS = 3

# What a design row keeps from a trial's summary.
ROW_KEYS = ("rammed", "reason", "verdict", "outcome", "t_ram", "v_shell_end", "v_rammer_end",
            "p1_mean_steady", "p2_mean_steady", "p_s_mean_steady", "p_s_min", "q_supply_mean",
            "q_pump_mean", "oil_cycle", "cycle_time", "s_max", "cavitation", "suspect")


def parse_designs(text: str) -> tuple[str, ...]:
    """``"original,regenerative,rotary"`` → the names, checked, in the order given."""
    names = tuple(dict.fromkeys(n.strip() for n in text.split(",") if n.strip()))
    bad = [n for n in names if n not in DESIGNS]
    if bad or not names:
        raise ConfigError(f"--designs {text!r}: unknown design {', '.join(bad) or '(none)'}; "
                          f"use a comma-separated list of {', '.join(DESIGNS)}")
    return names


def design_row(base: Mapping[str, Any], inputs: Mapping[str, Any],
               engine: str = "mujoco") -> dict[str, Any]:
    """One trial (a worker's job): the summary cells of :data:`ROW_KEYS`, or ``{"error"}``."""
    from ..simulation import run_trial
    from ..stability import resolve_timestep

    try:
        s = run_trial(resolve_timestep(Config({**base, **inputs})), engine=engine).summary
    except Exception as err:   # the trial's failure is its row; interrupts are not caught
        return {"error": one_line(err)}
    return {k: s.get(k) for k in ROW_KEYS} | {"error": None}


def good(row: Mapping[str, Any], cycle: bool, v_min: float | None = None) -> bool:
    """Rammed within Table 1's band (and at ``v_min`` at least, if given), and (a cycle)
    the shell seated."""
    if row.get("error") or not row.get("rammed") or row.get("verdict") != "within":
        return False
    if v_min is not None and row["v_shell_end"] < v_min:
        return False
    return row.get("outcome") == "seated" if cycle else True


def _threshold(points: Sequence[tuple[float, bool]]) -> tuple[float | None, float | None]:
    """(largest failing flow below the good range, smallest flow of it) over sorted points.

    The good range is the flows from which every larger one is good; (None, q) when
    all are good, (q, None) when the largest is not.
    """
    pts = sorted(points)
    if not pts or not pts[-1][1]:
        return (pts[-1][0] if pts else None), None
    k = len(pts) - 1
    while k > 0 and pts[k - 1][1]:
        k -= 1
    return (pts[k - 1][0] if k > 0 else None), pts[k][0]


def compare_designs(config: Config, designs: Sequence[str], elevations: list[float] | None = None,
                    flows: Sequence[float] | None = None, engine: str = "mujoco", *,
                    workers: int | None = None, executor=None, pool: Pool | None = None,
                    progress: bool | None = False, refine: int = REFINE_ROUNDS,
                    v_min: float | None = None) -> dict[str, Any]:
    """The designs on the configuration's source, and the pump sweep (module docstring).

    ``v_min``: a design velocity [m/s] a good trial must reach at the end position too
    (the paper's "ramming velocity"; None: Table 1's band alone).
    """
    designs = list(designs)
    elevations = list(elevations or [config["mechanics.elevation_deg"]])
    flows = sorted(float(q) for q in (flows or FLOWS))
    cycle = config["control.mode"] == "cycle"
    swept = designs
    base_trials = [{**DESIGNS[d], "mechanics.elevation_deg": j}
                   for j in elevations for d in designs]
    pump = {"source.kind": "pump"}
    sweep_trials = [{**DESIGNS[d], **pump, "mechanics.elevation_deg": j, "supply.pump_flow": q}
                    for j in elevations for d in swept for q in flows]
    check_trials(Study(config, base_trials + sweep_trials, "list"),
                 fix="change --elevation, --flows or --set")
    own = pool is None
    pool = pool if pool is not None else Pool(executor, workers)
    try:
        done = evaluate(config, base_trials + sweep_trials, design_row, engine=engine,
                        pool=pool, progress=progress, desc="designs")
        points: dict[tuple[float, str], list[tuple[float, bool]]] = {}
        sweep = []
        for trial, row in zip(sweep_trials, done[len(base_trials):], strict=True):
            key = (trial["mechanics.elevation_deg"], _name(trial))
            points.setdefault(key, []).append((trial["supply.pump_flow"], good(row, cycle, v_min)))
            sweep.append(_sweep_row(trial, row, cycle, v_min))
        for _ in range(refine):   # bisect each bracket, all of them in one round
            todo = []
            for (j, d), pts in points.items():
                lo, hi = _threshold(pts)
                if lo is not None and hi is not None and hi / lo > 1.02:
                    todo.append({**DESIGNS[d], **pump, "mechanics.elevation_deg": j,
                                 "supply.pump_flow": math.sqrt(lo * hi)})
            if not todo:
                break
            rows = evaluate(config, todo, design_row, engine=engine, pool=pool,
                            progress=progress, desc="refine")
            for trial, row in zip(todo, rows, strict=True):
                key = (trial["mechanics.elevation_deg"], _name(trial))
                points[key].append((trial["supply.pump_flow"], good(row, cycle, v_min)))
                sweep.append(_sweep_row(trial, row, cycle, v_min))
    finally:
        if own:
            pool.close()
    rows = [{"design": d, "elevation_deg": j, **row}
            for (j, d), row in zip(((j, d) for j in elevations for d in designs),
                                   done[:len(base_trials)], strict=True)]
    thresholds = {(j, d): _threshold(points[(j, d)]) for j in elevations for d in swept}
    sweep.sort(key=lambda r: (r["elevation_deg"], r["design"], r["pump_flow"]))
    return {"designs": designs, "elevations": elevations, "cycle": cycle, "v_min": v_min,
            "rows": rows,
            "sweep": sweep, "thresholds": thresholds, "flows": flows, "config": config}


def _name(trial: Mapping[str, Any]) -> str:
    for name, keys in DESIGNS.items():
        if all(trial.get(k) == v for k, v in keys.items()):
            return name
    raise ValueError(f"no design for {trial}")   # pragma: no cover


def _sweep_row(trial, row, cycle: bool, v_min: float | None) -> dict[str, Any]:
    return {"design": _name(trial), "elevation_deg": trial["mechanics.elevation_deg"],
            "pump_flow": trial["supply.pump_flow"], "good": good(row, cycle, v_min), **row}


# -- words ------------------------------------------------------------------------------

def _ls(q: float | None) -> str:
    return "—" if q is None else f"{q * 1e3:.2f} L/s"


def remark_lines(report: dict[str, Any]) -> list[str]:
    """Where the paper's remark holds, per elevation, in words."""
    out = []
    for j in report["elevations"]:
        th = report["thresholds"]
        if (j, "original") not in th or (j, "regenerative") not in th:
            continue
        (o_lo, o_hi), (r_lo, r_hi) = th[(j, "original")], th[(j, "regenerative")]
        if o_hi is None and r_hi is None:
            out.append(f"  {j:g}°: neither linear design is good at any pump flow swept")
            continue
        if o_hi is None:
            out.append(f"  {j:g}°: the original never is good up to {_ls(report['flows'][-1])}, "
                       f"the regenerative from {_ls(r_hi)}: the remark holds above {_ls(r_hi)}")
            continue
        if r_hi is None:
            out.append(f"  {j:g}°: the regenerative is never good, the original from {_ls(o_hi)}:"
                       " the remark does not hold")
            continue
        if r_hi < o_hi:
            out.append(f"  {j:g}°: the remark holds for a pump flow limit between {_ls(r_hi)} "
                       f"(regenerative good from here; fails at {_ls(r_lo)}) and {_ls(o_hi)} "
                       f"(original good from here; fails at {_ls(o_lo)}); above {_ls(o_hi)} "
                       "both are good")
        else:
            out.append(f"  {j:g}°: the original is good from {_ls(o_hi)}, no later than the "
                       f"regenerative ({_ls(r_hi)}): the remark does not hold here")
    return out


def table_lines(report: dict[str, Any]) -> list[str]:
    """The designs on the configuration's source, one line each."""
    src = "pump supply" if report["config"]["source.kind"] == "pump" else "eq. 15 source"
    lines = [f"The designs on the {src}" + (" (a whole cycle: its outcome)" if report["cycle"]
                                            else ""),
             f"  {'elevation':>9s}  {'design':34s} {'t_ram [s]':>9s} {'v_end [m/s]':>11s} "
             f"{'p1/p2 [MPa]':>11s} {'supply [L/s]':>12s}  verdict / outcome"]
    for r in report["rows"]:
        if r.get("error"):
            lines.append(f"  {r['elevation_deg']:>8g}°  {LABELS[r['design']]:34s} "
                         f"failed: {r['error']}")
            continue
        t = "—" if r["t_ram"] is None else f"{r['t_ram']:.3f}"
        v = "—" if r["v_shell_end"] is None else f"{r['v_shell_end']:.3f}"
        lines.append(f"  {r['elevation_deg']:>8g}°  {LABELS[r['design']]:34s} {t:>9s} {v:>11s} "
                     f"{r['p1_mean_steady'] / 1e6:5.2f}/{r['p2_mean_steady'] / 1e6:<5.2f} "
                     f"{r['q_supply_mean'] * 1e3:12.3f}  {r['verdict']}"
                     + (f" / {r['outcome']}" if r.get("outcome") else ""))
    return lines


def sweep_lines(report: dict[str, Any]) -> list[str]:
    what = "rams within Table 1" + (f" at {report['v_min']:g} m/s or more"
                                    if report["v_min"] is not None else "") \
        + (" and seats the shell" if report["cycle"] else "")
    lines = [f"With the pump supply: the flow limit supply.pump_flow below which a design no "
             f"longer {what}"]
    for (j, d), (lo, hi) in report["thresholds"].items():
        if hi is None:
            text = f"not good at any flow swept, up to {_ls(report['flows'][-1])}"
        elif lo is None:
            text = f"good at every flow swept, from {_ls(hi)}"
        else:
            text = f"good from {_ls(hi)}, fails at {_ls(lo)}"
        lines.append(f"  {j:>8g}°  {LABELS[d]:34s} {text}")
    lines.append("The paper's remark (the original design fails where the regenerative does "
                 "not):")
    return lines + remark_lines(report)


# -- files ------------------------------------------------------------------------------

def _csv(rows: list[dict[str, Any]], first: Sequence[str]) -> str:
    buf = io.StringIO()
    names = [*first, *(k for k in rows[0] if k not in first)] if rows else list(first)
    w = csv.DictWriter(buf, fieldnames=names, lineterminator="\n", extrasaction="ignore")
    w.writeheader()
    w.writerows(rows)
    return buf.getvalue()


def write(report: dict[str, Any], out) -> Any:
    """compare.csv (the designs), compare.json (rows, sweep, thresholds), compare.png (sweep)."""
    from .plot_designs import plot_designs

    doc = {"rows": report["rows"], "sweep": report["sweep"],
           "thresholds": [{"elevation_deg": j, "design": d, "fails_at": lo, "good_from": hi}
                          for (j, d), (lo, hi) in report["thresholds"].items()],
           "remark": remark_lines(report), "config": report["config"].to_dict()}
    return write_files(out, {
        "compare.csv": _csv(report["rows"], ("design", "elevation_deg")),
        "compare.json": json.dumps(jsonable(doc), indent=2) + "\n",
        "compare.png": plot_designs(report),
    }, kind="compare")


# -- the command's hook (rammer-mj compare --designs …) ---------------------------------

def _flows(text: str) -> list[float]:
    try:
        vals = [float(x) * 1e-3 for x in text.split(",") if x.strip()]
    except ValueError:
        vals = []
    if not vals or not all(math.isfinite(v) and v > 0 for v in vals):
        raise argparse.ArgumentTypeError(
            f"{text!r}: give pump flow limits in L/s, comma-separated, e.g. 0.5,1,2,4.5")
    return vals


def add_design_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--designs", metavar="LIST",
                   help="compare designs instead of motors: original (differential cylinder), "
                        "regenerative, rotary, comma-separated; with a pump flow sweep")
    p.add_argument("--flows", type=_flows, metavar="L/S",
                   help="--designs: pump flow limits to sweep [L/s], comma-separated "
                        "(default 0.3 … 4.5 L/s, 10 geometric steps)")
    p.add_argument("--velocity", type=float, metavar="M/S",
                   help="--designs: a design ramming velocity the shell must reach at the "
                        "end position too (default: Table 1's band alone)")


def cmd_designs(args: argparse.Namespace, cfg: Config, elevations, out) -> int:
    designs = parse_designs(args.designs)
    v = args.velocity
    if v is not None and not (math.isfinite(v) and v > 0):
        raise ConfigError(f"--velocity {v:g}: give a velocity > 0 in m/s, e.g. --velocity 1.9")
    report = compare_designs(cfg, designs, elevations, args.flows, workers=args.workers,
                             progress=False if args.quiet else None, v_min=v)
    write(report, out)
    if not args.quiet:
        print("\n".join(table_lines(report)))
        print()
        print("\n".join(sweep_lines(report)))
        print(f"\nwritten {out}/compare.csv, compare.json, compare.png")
    return 0
