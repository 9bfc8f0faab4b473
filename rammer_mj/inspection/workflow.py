"""The whole inspection: read, estimate, fit, judge, write (``rammer_mj.inspect``)."""

from __future__ import annotations

import datetime as _dt
import json
import math
import time
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from ..config import ConfigError
from .fit import FitResult, fit
from .identifiability import identifiability
from .parallel import default_workers, pool
from .parameters import FitParameter, default_keys, make_parameter, resolve_key
from .problems import build_problems
from .residuals import STEP_CAP, RunProblem
from .spec import Inspection, load_inspection
from .stage1 import Estimate, stage1
from .verdict import judge, predict

__all__ = ["inspect", "make_parameters", "INSPECTION_JSON", "FITTED_TOML", "REPORT_HTML",
           "VERDICT_PNG"]

INSPECTION_JSON = "inspection.json"
FITTED_TOML = "fitted.toml"
REPORT_HTML = "report.html"
VERDICT_PNG = "verdict.png"
RESIDUAL_SCALE_WARN = 4.0   # s² above this: the model does not reproduce the traces

# keys that act only when a shell is rammed, or only in the seating cycle
_SHELL_KEYS = ("mechanics.linkage_stiffness", "mechanics.linkage_damping", "mechanics.clearance",
               "mechanics.tray_friction", "ammunition.projectile_mass")


# make_result's plausibility warnings that mean nothing off load (no shell, linkage off)
_OFFLOAD_NOISE = ("the linkage compressed", "the rammer reached its front stop")
# a fitted run is simulated over the measured span only (residuals.config_for), so its
# trial ends on solver.duration by design
_SPAN_NOISE = ("the ram did not reach the end position within solver.duration",
               "the cycle did not complete within solver.duration")


def _where(insp: Inspection) -> str:
    return f"inspection {insp.path}" if insp.path else "inspection"


def _resolve(insp: Inspection, name: str, what: str) -> str:
    return resolve_key(name, insp.motors, f"{_where(insp)}: {what}")


def make_parameters(insp: Inspection, est: Mapping[str, Estimate]
                    ) -> tuple[list[FitParameter], list[str]]:
    """The fitted parameters with their start and bounds; notes on where starts came from."""
    where = _where(insp)
    kinds = {r.kind for r in insp.runs}
    names = insp.fit.keys or default_keys(kinds, insp.motors)
    keys = [_resolve(insp, n, "fit.parameters") for n in names]
    for k in keys:
        if keys.count(k) > 1:
            raise ConfigError(f"{where}: fit.parameters names {k} twice (as a key and a "
                              "symbol); name it once")
    for k in keys:
        if k.startswith("seating.") and "cycle" not in kinds:
            raise ConfigError(f"{where}: fit.parameters: {k} acts only in the seating cycle; "
                              "add a run of kind \"cycle\" or drop it")
        if k in _SHELL_KEYS and not kinds & {"ram", "cycle"}:
            raise ConfigError(f"{where}: fit.parameters: {k} acts only when a shell is rammed; "
                              "add a run of kind \"ram\" or drop it")
        for m in ("linear", "rotary"):
            if k.startswith(m + ".") and m not in insp.motors:
                raise ConfigError(f"{where}: fit.parameters: {k} belongs to the {m} motor and "
                                  f"no run uses it; drop it")
        for r in insp.runs:
            if k in r.config.given and k not in insp.base.given and k != "motor":
                raise ConfigError(f"{where}: {r.label} sets {k}, which is fitted (one value for "
                                  f"every run); drop it from that run's set")
    start = {_resolve(insp, k, f"fit.start.{k}"): v for k, v in insp.fit.start.items()}
    bounds = {_resolve(insp, k, f"fit.bounds.{k}"): v for k, v in insp.fit.bounds.items()}
    for table, name in ((start, "start"), (bounds, "bounds")):
        for k in table:
            if k not in keys:
                raise ConfigError(f"{where}: fit.{name}.{k}: {k} is not among fit.parameters; "
                                  f"add it there or drop fit.{name}.{k}")
    params, notes = [], []
    for k in keys:
        nominal = insp.base[k]
        cap = None
        if k in ("rotary.R1", "rotary.R2"):
            cap = (insp.base[f"{k}_start"], f"{k}_start")
        elif k == "mechanics.clearance":  # the end position must stay inside the stroke
            cap = (insp.base["linear.stroke"] - insp.base["mechanics.ram_length"],
                   "linear.stroke − mechanics.ram_length")
        e = est.get(k)
        if k in start:
            s0, given = start[k], True
        elif e is not None and e.value is not None:
            s0, given = e.value, False
            if k in bounds:
                lo, hi = bounds[k]
                if not lo <= s0 <= hi:
                    notes.append(f"the stage-1 estimate of {k}, {s0:.4g}, lies outside "
                                 f"fit.bounds.{k}; the fit starts at the nearest bound")
                    s0 = min(max(s0, lo), hi)
            if cap is not None and s0 > cap[0]:
                s0 = cap[0]
        else:
            s0, given = nominal, False
        params.append(make_parameter(k, float(s0), bounds.get(k), where, given,
                                     anchor=nominal if nominal > 0 else None, cap=cap))
    return params, notes


def _check_cycle(insp: Inspection) -> None:
    """A run of kind "cycle" needs the seating cycle (MODEL.md §7) in this build."""
    runs = [r for r in insp.runs if r.kind == "cycle"]
    if not runs:
        return
    from ..simulation import run_trial

    cfg = runs[0].config.replace({"solver.duration": 0.01})
    if "outcome" not in run_trial(cfg).summary:
        raise ConfigError(f"{_where(insp)}: {runs[0].label}: kind = \"cycle\" needs the seating "
                          "cycle (MODEL.md §7), which this build of rammer-mj does not simulate; "
                          "use kind = \"ram\" with the trace cut at the end position (t_end)")


def _split(res: FitResult, problems: list[RunProblem]) -> dict[str, dict[str, np.ndarray]]:
    out, k = {}, 0
    for prob in problems:
        out[prob.name] = {}
        for s in prob.signals:
            out[prob.name][s.name] = res.residual[k:k + len(s.t)]
            k += len(s.t)
    return out


def _runs_json(insp: Inspection, problems: list[RunProblem]) -> list[dict[str, Any]]:
    out = []
    for run, prob in zip(insp.runs, problems, strict=True):
        sigs = {}
        for s in prob.signals:
            ch = run.trace.channels[s.name]
            sigs[s.name] = {"samples": int(len(ch.t)), "used": int(len(s.t)),
                            "rate_hz": ch.rate, "unit": ch.unit, "column": ch.column,
                            "noise": s.sigma, "noise_source": s.sigma_source, "lag_s": s.lag}
        out.append({"name": run.name, "kind": run.kind, "file": str(run.file),
                    "elevation_deg": run.elevation_deg, "motor": run.motor,
                    "t_end": run.trace.t_end, "fitted_until": prob.t_end, "signals": sigs})
    return out


def _jsonable(x: Any) -> Any:
    if isinstance(x, dict):
        return {k: _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return _jsonable(x.tolist())
    if isinstance(x, (np.floating, float)):
        return float(x) if math.isfinite(float(x)) else None
    if isinstance(x, np.integer):
        return int(x)
    if isinstance(x, np.bool_):
        return bool(x)
    return x


def inspect(inspection: str | Path | Mapping[str, Any], out: str | Path | None = None, *,
            workers: int | None = None, executor=None, base_dir: str | Path | None = None,
            progress: Callable[[str], None] | None = None) -> dict[str, Any]:
    """Run an inspection (a file, or its parsed content) and return what inspection.json holds.

    ``out``: also write inspection.json, fitted.toml, the plots and report.html
    there (atomically: all of them, or nothing).  ``workers``: processes for
    the trials (default: the CPU count); ``executor``: any
    ``concurrent.futures`` executor (or a ``distributed.Client``) instead.
    """
    t_start = time.perf_counter()
    say = progress or (lambda _msg: None)
    insp = load_inspection(inspection, base_dir)
    if out is not None:
        from ..output import check_out_dir

        out = check_out_dir(out, kind="inspect")
    _check_cycle(insp)
    est = stage1(insp)
    params, notes = make_parameters(insp, est)
    problems = build_problems(insp)
    cap = STEP_CAP if insp.fit.timestep == "auto" else float(insp.fit.timestep)
    n_workers = "executor" if executor is not None else (workers or default_workers())
    say(f"stage 1 done; fitting {len(params)} parameters to {sum(p.n for p in problems)} "
        f"samples of {len(problems)} run(s)")
    with pool(workers, executor) as ex:
        res = fit(problems, params, cap=cap, max_iterations=insp.fit.max_iterations,
                  executor=ex, progress=say)
        say(f"fit done in {res.wall:.1f} s; judging at {len(insp.verdict.elevations)} "
            "elevations")
        flags = identifiability(res, problems)
        t_v = time.perf_counter()
        pred = predict(insp, res, ex) if insp.verdict.elevations else \
            {"elevations": [], "sets": [], "trials": []}
        t_verdict = time.perf_counter() - t_v
    verdict = judge(insp, pred)
    doc = _document(insp, est, params, res, flags, problems, verdict, notes, cap)
    doc["fit"]["workers"] = n_workers
    doc["timing_s"] = {"fit": res.wall, "verdict": t_verdict,
                       "total": time.perf_counter() - t_start}
    doc = _jsonable(doc)
    if out is not None:
        files = _render(insp, doc, res, problems)
        doc["outputs"] = sorted(files) + [INSPECTION_JSON]
        files[INSPECTION_JSON] = json.dumps(doc, indent=2, ensure_ascii=False) + "\n"
        from ..output import write_files

        write_files(out, files, kind="inspect")
    return doc


def _document(insp: Inspection, est, params, res: FitResult, flags, problems, verdict, notes,
              cap) -> dict[str, Any]:
    values = res.values
    cis = res.ci95()
    flagged = {f.key for f in flags if f.problem != "correlated"}
    flagged |= {k for f in flags if f.problem == "correlated" and f.severity == "warning"
                for k in (f.key, f.partner)}
    parameters = {}
    for p, (lo, hi) in zip(params, cis, strict=True):
        e = est.get(p.key)
        parameters[p.key] = {
            "value": values[p.key], "ci95": [lo, hi], "start": p.start,
            "stage1": e.value if e is not None else None,
            "symbol": p.symbol, "unit": p.unit, "bounds": [p.lo, p.hi],
            "scale": "log" if p.log else "linear", "identifiable": p.key not in flagged}
    split = _split(res, problems)
    rms = {}
    for prob in problems:
        rms[prob.name] = {}
        for s in prob.signals:
            r = split[prob.name][s.name]
            rr = float(np.sqrt(np.mean(r * r))) if r.size else None
            rms[prob.name][s.name] = {"rms": None if rr is None else rr * s.sigma,
                                      "rms_over_sigma": rr, "noise": s.sigma,
                                      "noise_source": s.sigma_source, "samples": int(r.size)}
    warnings = [f.message for f in flags if f.severity == "warning"]
    if not res.success:
        warnings.append(f"the fit stopped after {res.nfev} evaluations without converging "
                        f"({res.status}); raise fit.max_iterations")
    if res.s2 > RESIDUAL_SCALE_WARN:
        warnings.append(f"the residuals are {math.sqrt(res.s2):.1f}× the measurement noise: the "
                        "model with these parameters does not reproduce the traces (a fixed "
                        "parameter off, a wrong configuration, or the noise underestimated); "
                        "the intervals are widened by it, not explained")
    for prob, o in zip(problems, res.base["runs"], strict=True):
        for w in (o.get("summary") or {}).get("warnings") or []:
            if prob.kind == "offload" and w.startswith(_OFFLOAD_NOISE):
                continue  # make_result judges an off-load run as a ram: no shell, no linkage
            if w.startswith(_SPAN_NOISE):
                continue
            warnings.append(f"run '{prob.name}' fitted: {w}")
    warnings += verdict["warnings"]
    cr = res.correlation
    return {
        "title": insp.title,
        "inspection": str(insp.path) if insp.path else None,
        "created": _dt.datetime.now().astimezone().isoformat(timespec="seconds"),
        "rammer_mj": _version(),
        "status": verdict["status"],
        "reason": verdict["reason"],
        "runs": _runs_json(insp, problems),
        "stage1": {k: e.to_json() for k, e in est.items()},
        "parameters": parameters,
        "correlation": {"keys": [p.key for p in params], "matrix": cr.tolist()},
        "residual_rms": rms,
        "identifiability": [f.to_json() for f in flags],
        "fit": {"timestep_s": res.dt, "step_cap_s": cap, "evaluations": res.nfev,
                "jacobians": res.njev, "cost": 0.5 * float(res.residual @ res.residual),
                "residual_scale": res.s2, "samples": int(len(res.residual)),
                "status": res.status, "success": res.success, "wall_s": res.wall,
                "notes": notes},
        "verdict": verdict,
        "warnings": warnings,
        "fitted_config": insp.base.replace(values).to_dict(),
    }


def _version() -> str:
    try:
        from importlib.metadata import version

        return version("rammer-mj")
    except Exception:  # noqa: BLE001 - not installed, a source tree
        return "0.1.0"


def _render(insp: Inspection, doc: dict[str, Any], res: FitResult,
            problems: list[RunProblem]) -> dict[str, str | bytes]:
    from .plots import plot_run, plot_verdict
    from .report import render_report

    files: dict[str, str | bytes] = {}
    figures: dict[str, bytes] = {}
    for i, (prob, o) in enumerate(zip(problems, res.base["runs"], strict=True)):
        run = insp.runs[i]
        title = f"run {run.index} '{run.name}': {run.kind}, {run.elevation_deg:g}°, {run.motor}"
        files[f"fit_{run.index}_{_slug(run.name)}.png"] = plot_run(prob, o, title)
        figures[f"fit_{run.index}"] = plot_run(prob, o, title, width=6.2, row=1.25)
    v = doc["verdict"]
    if v["elevations"]:
        kind = v["kind"]
        title = f"{doc['title']}: the fitted gun ({kind})"
        files[VERDICT_PNG] = plot_verdict(v, title)
        figures[VERDICT_PNG] = plot_verdict(v, f"fitted gun, {kind}", width=4.6, height=3.0)
    files[FITTED_TOML] = fitted_toml(insp, doc, res)
    files[REPORT_HTML] = render_report(doc, figures)
    return files


def fitted_toml(insp: Inspection, doc: dict[str, Any], res: FitResult) -> str:
    """The base configuration with the fitted values, each marked with its interval."""
    fitted = insp.base.replace(res.values)
    head = (f"# fitted by rammer-mj inspect from {insp.path or 'an inspection'} "
            f"({doc['created']}), status {doc['status']}\n"
            "# use: rammer-mj trial --config fitted.toml\n")
    lines, section = [], ""
    for line in fitted.to_toml().splitlines():
        if line.startswith("["):
            section = line.strip("[]")
        name = line.split("=", 1)[0].strip()
        key = f"{section}.{name}" if section else name
        p = doc["parameters"].get(key)
        if p is not None and "=" in line:
            lo, hi = p["ci95"]
            ci = "not determined" if lo is None or hi is None else f"95 % [{lo:.4g}, {hi:.4g}]"
            line = f"{name} = {float(p['value'])!r}  # {p['unit'] or '-'}, fitted, {ci}"
        lines.append(line)
    return head + "\n".join(lines) + "\n"


def _slug(name: str) -> str:
    return "".join(c if c.isalnum() or c in "-_" else "-" for c in name).strip("-") or "run"
