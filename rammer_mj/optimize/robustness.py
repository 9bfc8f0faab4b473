"""The optimum's robustness: a Monte Carlo at the optimum over the tolerances.

An optimum found on a handful of cases may sit on a constraint's edge; a
designer needs to know how often it fails between and around them.
``[robustness]`` draws the tolerances (``samples``, ``seed``, ``sampling`` and
``KEY = "distribution"`` as in ``sweep --vary``); without distributions each
numeric case key is drawn uniformly over the span of the cases (elevation
0–75°, friction 0.10–0.20), the other case keys (the motor) crossed with the
draws.  For each constraint it reports the share of trials that fail it, with
its 95 % Wilson interval (:func:`~rammer_mj.studies.stats.share`); a trial
that failed (an error) is counted apart, not as a pass.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from ..config import param
from ..studies.design import monte_carlo
from ..studies.runner import run_trials
from ..studies.stats import Share, share
from .evaluate import Evaluation, case_violation
from .problem import Problem

__all__ = ["Robustness", "robustness", "robustness_plan"]


@dataclass
class Robustness:
    vary: dict[str, str]
    samples: int
    seed: int
    trials: list[dict[str, Any]]
    rows: list[dict[str, Any]]
    shares: dict[str, Share] = field(default_factory=dict)   # constraint -> failing share
    any_fail: Share | None = None
    errors: int = 0


def robustness_plan(problem: Problem) -> tuple[dict[str, Any], list[dict[str, Any]]] | None:
    """(the distributions, the cases without the drawn keys), or None if nothing to draw."""
    rob = problem.robustness
    if not rob:
        return None
    vary = dict(rob["vary"])
    if not vary:
        keys = dict.fromkeys(k for c in problem.cases for k in c)
        for k in keys:
            vals = {c[k] for c in problem.cases if k in c}
            if param(k).kind == "float" and len(vals) > 1 and \
                    all(isinstance(v, float) for v in vals):
                vary[k] = f"uniform({min(vals)!r},{max(vals)!r})"
    if not vary:
        return None
    rest = []
    for c in problem.cases:
        r = {k: v for k, v in c.items() if k not in vary}
        if r not in rest:
            rest.append(r)
    return vary, rest


def robustness(problem: Problem, best: Evaluation, store, pool, *,
               progress: bool | None = False) -> Robustness | None:
    """The Monte Carlo at design ``best`` (see the module doc); None if nothing to draw."""
    plan = robustness_plan(problem)
    if plan is None:
        return None
    vary, rest = plan
    rob = problem.robustness
    draws = monte_carlo(vary, rob["samples"], rob["seed"], rob["sampling"])
    cases = [{**r, **d} for r in rest for d in draws]
    trials = [problem.trial(best.x, c) for c in cases]
    rows = [dict(r) for r in run_trials(store, trials, pool, progress=progress, check=False)]
    kinds = [c.get("ammunition.kind", problem.base["ammunition.kind"]) for c in cases]
    out = Robustness({k: str(v) for k, v in draws.vary.items()}, rob["samples"], rob["seed"],
                     cases, rows)
    fails = [[case_violation(c, r, kd) > 0 for c in problem.constraints]
             for r, kd in zip(rows, kinds, strict=True)]
    idx = {id(r): i for i, r in enumerate(rows)}
    for j, c in enumerate(problem.constraints):
        out.shares[c.text()] = share(rows, lambda r, j=j: fails[idx[id(r)]][j])
    out.any_fail = share(rows, lambda r: any(fails[idx[id(r)]]))
    out.errors = sum(1 for r in rows if r.get("error"))
    return out
