"""A design's figures over its cases: the objectives, and how far it misses each constraint.

A design is judged from its trials' rows (one per case).  Each constraint gives
a *violation* per case, 0 where it holds, else how far it misses relative to
its limit (``(value − max)/|max|``, the distance outside Table 1's band over
the band's width, 1 for a wrong word).  What a missing (None) value means:

- the trial failed (its row's ``error``): every constraint misses by 1;
- ``retention_margin`` of a seated shell at j ≤ 0: nothing pulls the shell
  out of the cone (m_s g sin j ≤ 0), so the margin is unbounded: it meets any
  minimum; any other None margin (not rammed) misses by 1;
- any other None (``v_shell_end`` of a shell that was not rammed, ``cycle_time``
  of a cycle that did not complete): the quantity does not exist, the
  constraint misses by 1, and an objective over it is undefined, which counts
  as a violation of 1 per case (a design whose cycle does not complete is no
  design with a short cycle).

The scalar DE minimises (:func:`energy`) is Deb's feasibility rule in one
number: a feasible design scores its objective; an infeasible one
``OFFSET + violation``, so every feasible design ranks before every
infeasible one, and among the infeasible the least violating first.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from ..table1 import band
from .problem import Constraint, Objective, Problem
from .quantities import scale

__all__ = ["OFFSET", "Evaluation", "case_violation", "energy", "judge", "objective_value"]

# Objectives are in people's units (|J| ≪ 1e6); doubles keep 1e-10 of a violation beside it.
OFFSET = 1.0e6


def _value(key: str, row: Mapping[str, Any]) -> Any:
    v = row.get(key)
    if v is None and key == "retention_margin" and row.get("rammed") \
            and row.get("outcome") is not None:
        return math.inf          # j ≤ 0: gravity does not pull the shell out (module doc)
    return v


def case_violation(c: Constraint, row: Mapping[str, Any], kind: str = "projectile") -> float:
    """How far one case's row misses constraint ``c`` (0: it holds)."""
    if row.get("error"):
        return 1.0
    v = _value(c.key, row)
    if c.equals is not None:
        return 0.0 if v == c.equals else 1.0
    if v is None:
        return 1.0
    v = float(v)
    if c.table1:
        lo, hi = band(kind).safe
        width = hi - lo
        lo, hi = lo + c.margin, hi - c.margin
        return max(0.0, lo - v, v - hi) / width
    unit = 1.0 / scale(c.key)       # one people's unit in SI: the scale of a limit at 0
    out = 0.0
    if c.lo is not None and v < c.lo:
        out += (c.lo - v) / max(abs(c.lo), unit)
    if c.hi is not None and v > c.hi:
        out += (v - c.hi) / max(abs(c.hi), unit)
    return out


def objective_value(obj: Objective, rows: Sequence[Mapping[str, Any]]
                    ) -> tuple[float | None, int]:
    """(J in people's units, or None; the number of cases where a term has no value)."""
    total, missing = 0.0, 0
    for key, w in obj.terms:
        vals = [r.get(key) for r in rows]
        gone = sum(1 for r, v in zip(rows, vals, strict=True) if v is None or r.get("error"))
        missing += gone
        if gone:
            continue
        xs = [float(v) * scale(key) for v in vals]
        total += w * (max(xs) if obj.over == "max" else sum(xs) / len(xs))
    return (None if missing else total), missing


@dataclass
class Evaluation:
    """One design over all the cases."""

    index: int                         # its row in designs.csv
    x: tuple[float, ...]
    phase: str                         # base, de, polish, pareto-k
    rows: list[dict[str, Any]]         # one per case, in the problem's case order
    objectives: list[float | None]
    violation: float                   # the sum over constraints and cases
    misses: dict[str, list[int]] = field(default_factory=dict)  # constraint -> failing cases
    generation: int | None = None

    @property
    def feasible(self) -> bool:
        return self.violation == 0.0


def judge(problem: Problem, rows: Sequence[Mapping[str, Any]]
          ) -> tuple[list[float | None], float, dict[str, list[int]]]:
    """(objectives, total violation, the cases failing each constraint) of a design."""
    kinds = [c.get("ammunition.kind", problem.base["ammunition.kind"]) for c in problem.cases]
    total = 0.0
    misses: dict[str, list[int]] = {}
    for c in problem.constraints:
        bad = []
        for i, (row, kind) in enumerate(zip(rows, kinds, strict=True)):
            v = case_violation(c, row, kind)
            if v > 0.0:
                total += v
                bad.append(i)
        misses[c.text()] = bad
    objectives = []
    for o in problem.objectives:
        j, missing = objective_value(o, rows)
        objectives.append(j)
        if missing:
            total += float(missing)
            bad = [i for i, r in enumerate(rows) if r.get("error") or
                   any(r.get(k) is None for k, _ in o.terms)]
            misses[f"{o.terms[0][0]} has a value"] = bad
    return objectives, total, misses


def energy(e: Evaluation, k: int = 0, eps: float | None = None, eps_k: int = 1) -> float:
    """What DE minimises: objective ``k`` if feasible (and objective ``eps_k`` ≤ ``eps``),
    else OFFSET + the violation (module doc)."""
    v = e.violation
    if eps is not None:
        j2 = e.objectives[eps_k]
        if j2 is not None and j2 > eps:
            v += (j2 - eps) / max(abs(eps), 1e-9)
    if v > 0.0 or e.objectives[k] is None:
        return OFFSET + v
    return float(e.objectives[k])
