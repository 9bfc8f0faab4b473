"""What an optimisation writes and prints: designs.csv, cases.csv, best.toml, optimize.json,
robustness.csv, and the report in people's units.

Every file is written atomically (:func:`rammer_mj.output.write_atomic`);
designs.csv after every batch, so what a run has evaluated is on disk as it
goes (the trials' own rows are the store's results.csv).  An infeasible
problem writes ``least_violating.toml`` — never ``best.toml``.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from typing import Any

from ..output import jsonable
from ..studies.labels import display, name
from ..studies.rows import csv_line
from .evaluate import Evaluation
from .problem import Problem
from .quantities import label

__all__ = ["best_toml", "cases_csv", "designs_csv", "figures", "figures_text", "front_csv",
           "report_lines",
           "robustness_csv"]

# The figures over the cases a designer compares (key, how over the cases).
FIGURES = (("v_shell_end", "min"), ("v_shell_end", "max"), ("cycle_time", "max"),
           ("oil_cycle", "max"), ("f_link_max", "max"), ("p1_max", "max"), ("t_ram", "max"))


def _cell(v: Any) -> str:
    if v is None:
        return ""
    return repr(v) if isinstance(v, float) else str(v)


def _case_keys(problem: Problem) -> list[str]:
    keys = [c.key for c in problem.constraints]
    keys += [k for o in problem.objectives for k, _ in o.terms]
    return list(dict.fromkeys([*keys, "error"]))


def designs_csv(problem: Problem, designs: Sequence[Evaluation]) -> str:
    """One row per design evaluated: its variables, objectives, violation, what it fails,
    and each case's figures (``case<i>.<key>``, SI; the cases are cases.csv's)."""
    per = _case_keys(problem)
    js = [f"J{i + 1}" for i in range(len(problem.objectives))]
    head = ["design", "phase", "generation", *problem.keys, *js, "violation", "feasible",
            "fails", *(f"case{i}.{k}" for i in range(len(problem.cases)) for k in per)]
    out = [csv_line(head)]
    for e in designs:
        fails = "; ".join(f"{c} in case {','.join(map(str, v))}" for c, v in e.misses.items()
                          if v)
        cells = [str(e.index), e.phase, _cell(e.generation), *map(_cell, e.x),
                 *map(_cell, e.objectives), _cell(e.violation), str(e.feasible), fails]
        cells += [_cell(r.get(k)) for r in e.rows for k in per]
        out.append(csv_line(cells))
    return "".join(out)


def front_csv(problem: Problem, front: Sequence[Evaluation]) -> str:
    """The non-dominated designs, by J1: design number, variables, J1, J2."""
    lines = [csv_line(["design", *problem.keys, "J1", "J2"])]
    lines += [csv_line([str(e.index), *map(_cell, e.x), *map(_cell, e.objectives[:2])])
              for e in front]
    return "".join(lines)


def cases_csv(problem: Problem) -> str:
    keys = list(dict.fromkeys(k for c in problem.cases for k in c))
    lines = [csv_line(["case", *keys])]
    lines += [csv_line([str(i), *(_cell(c.get(k)) for k in keys)])
              for i, c in enumerate(problem.cases)]
    return "".join(lines)


def robustness_csv(problem: Problem, rob) -> str:
    from .evaluate import case_violation

    keys = list(dict.fromkeys(k for c in rob.trials for k in c))
    cons = problem.constraints
    lines = [csv_line(["trial", *keys, *(c.text() for c in cons), "error"])]
    for i, (c, r) in enumerate(zip(rob.trials, rob.rows, strict=True)):
        kind = c.get("ammunition.kind", problem.base["ammunition.kind"])
        holds = ["" if r.get("error") else str(case_violation(k, r, kind) == 0) for k in cons]
        lines.append(csv_line([str(i), *(_cell(c.get(k)) for k in keys), *holds,
                               _cell(r.get("error"))]))
    return "".join(lines)


def figures(e: Evaluation) -> dict[str, Any]:
    """The figures over the cases (FIGURES), and how many cases seated / within Table 1."""
    out: dict[str, Any] = {}
    for key, how in FIGURES:
        xs = [float(r[key]) for r in e.rows if r.get(key) is not None]
        out[f"{key}_{how}"] = (min(xs) if how == "min" else max(xs)) if xs else None
    n = len(e.rows)
    cycle = any(r.get("outcome") is not None for r in e.rows)   # None in ram mode
    out["seated"] = f"{sum(1 for r in e.rows if r.get('outcome') == 'seated')}/{n}" \
        if cycle else None
    out["within_table1"] = f"{sum(1 for r in e.rows if r.get('verdict') == 'within')}/{n}"
    return out


def _fig(key: str, v: float | None) -> str:
    if v is None:
        return "—"
    unit, sc = label(key)[1], label(key)[2]
    return f"{v * sc:.3g} {unit}".strip()


def figures_text(e: Evaluation) -> list[str]:
    f = figures(e)
    seated = f"seated {f['seated']} cases, " if f["seated"] is not None else ""
    return [f"  {seated}within Table 1 {f['within_table1']}; "
            f"shell velocity {_fig('v_shell_end', f['v_shell_end_min'])}–"
            f"{_fig('v_shell_end', f['v_shell_end_max'])}",
            f"  worst case: cycle {_fig('cycle_time', f['cycle_time_max'])}, oil "
            f"{_fig('oil_cycle', f['oil_cycle_max'])}, linkage force "
            f"{_fig('f_link_max', f['f_link_max_max'])}, p1 {_fig('p1_max', f['p1_max_max'])}, "
            f"t_ram {_fig('t_ram', f['t_ram_max'])}"]


def _var_text(key: str, v: float) -> str:
    sc, unit = display(key)
    return f"{v * sc:.4g} {unit}".strip()


def design_lines(problem: Problem, e: Evaluation, base: Evaluation | None) -> list[str]:
    lines = []
    for i, var in enumerate(problem.variables):
        was = f"{_var_text(var.key, base.x[i])} -> " if base is not None else ""
        lines.append(f"  {name(var.key):28s} {was}{_var_text(var.key, e.x[i])}  (bounds "
                     f"{_var_text(var.key, var.lo)} … {_var_text(var.key, var.hi)})")
    return lines


def best_toml(problem: Problem, e: Evaluation, feasible: bool) -> str:
    """The design's configuration, ready for ``rammer-mj trial --config``, with a header."""
    head = ["# rammer-mj optimize: " + ("the optimum" if feasible else
                                         "INFEASIBLE: the least-violating design, not a result"),
            *(f"# J{i + 1} = {'none' if j is None else f'{j:.6g}'}: {o.text()}"
              for i, (j, o) in enumerate(zip(e.objectives, problem.objectives, strict=True))),
            f"# over {len(problem.cases)} cases (cases.csv); constraints: " +
            ("; ".join(c.text() for c in problem.constraints) or "none")]
    if not feasible:
        head += [f"# fails: {c} in case {','.join(map(str, v))}" for c, v in e.misses.items()
                 if v]
    return "\n".join(head) + "\n" + problem.config(e.x).to_toml()


def report_lines(problem: Problem, result) -> list[str]:
    """What ``rammer-mj optimize`` prints at the end."""
    e, base = result.best or result.least_violating, result.base
    js = ", ".join(f"J{i + 1} = {'none' if j is None else f'{j:.4g}'}"
                   + (f" {o.unit}" if o.unit and j is not None else "")
                   for i, (j, o) in enumerate(zip(e.objectives, problem.objectives,
                                                  strict=True)))
    if result.feasible:
        lines = [f"optimum: {js} (design #{e.index})"]
    else:
        lines = ["INFEASIBLE: no design evaluated meets every constraint in every case",
                 f"least-violating design #{e.index}: {js}, violation {e.violation:.3g}"]
        lines += [f"  fails {c} in case {','.join(map(str, v))}" for c, v in e.misses.items()
                  if v]
    if result.front is not None:
        lines.append(f"Pareto front: {len(result.front)} non-dominated designs (pareto.csv, "
                     f"pareto.png); the optimum above is its J1 end")
    lines += design_lines(problem, e, base)
    lines += figures_text(e)
    if base is not None:
        bj = ", ".join("none" if j is None else f"{j:.4g}" for j in base.objectives)
        lines.append(f"the defaults (#{base.index}): J = {bj}" +
                     ("" if base.feasible else f", infeasible (violation {base.violation:.3g})"))
        lines += figures_text(base)
    rob = result.robustness
    if rob is not None:
        lines.append(f"robustness at the optimum: {len(rob.rows)} trials "
                     f"({', '.join(f'{k} ~ {v}' for k, v in rob.vary.items())}; seed {rob.seed})")
        for c, s in rob.shares.items():
            lines.append(f"  fails {c}: {s.text()}")
        if rob.any_fail is not None:
            lines.append(f"  fails any constraint: {rob.any_fail.text()}")
        if rob.errors:
            lines.append(f"  {rob.errors} trials failed to run (see robustness.csv)")
    return lines


def optimize_json(problem: Problem, result, wall: float) -> str:
    def ev(e: Evaluation | None):
        if e is None:
            return None
        return {"design": e.index, "x": dict(zip(problem.keys, e.x, strict=True)),
                "objectives": e.objectives, "violation": e.violation, "feasible": e.feasible,
                "fails": {c: v for c, v in e.misses.items() if v}, "figures": figures(e)}

    rob = result.robustness
    doc = {"format": "rammer-mj optimize 1", "feasible": result.feasible,
           "best": ev(result.best), "least_violating": ev(result.least_violating),
           "defaults": ev(result.base),
           "objectives": [o.text() for o in problem.objectives],
           "constraints": [c.text() for c in problem.constraints],
           "cases": len(problem.cases), "wall_time_s": round(wall, 2), **result.counts,
           "history": result.history,
           "pareto": [ev(e) for e in result.front] if result.front else None,
           "robustness": None if rob is None else {
               "vary": rob.vary, "samples": rob.samples, "seed": rob.seed,
               "trials": len(rob.rows), "errors": rob.errors,
               "fail_share": {c: {"k": s.k, "n": s.n, "wilson95": [s.lo, s.hi]}
                              for c, s in rob.shares.items()},
               "fail_any": None if rob.any_fail is None else {
                   "k": rob.any_fail.k, "n": rob.any_fail.n,
                   "wilson95": [rob.any_fail.lo, rob.any_fail.hi]}}}
    return json.dumps(jsonable(doc), indent=1) + "\n"
