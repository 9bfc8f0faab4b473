"""Two objectives: the Pareto front by the ε-constraint method.

Minimise J1 alone and J2 alone (the front's two ends, A and B); then, for
``pareto_points`` values ε between J2(B) and J2(A), minimise J1 subject to
J2 ≤ ε (the extra constraint ranks by the same feasibility rule,
:func:`.evaluate.energy`).  Each point is a whole DE + polish; the designs
they share (many, as the runs explore the same region) are evaluated once.
The front drawn is the non-dominated set of every feasible design evaluated,
the ε optima among them.  Unlike a weighted sum, the ε-constraint also finds
the points of a front that is not convex.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from .batch import Evaluator
from .de import Search, search
from .evaluate import Evaluation

__all__ = ["Front", "non_dominated", "pareto_sweep"]


@dataclass
class Front:
    ends: tuple[Search, Search]
    points: list[tuple[float, Search]] = field(default_factory=list)   # (ε, its optimum)

    @property
    def feasible(self) -> bool:
        return self.ends[0].best.feasible and self.ends[1].best.feasible

    def searches(self) -> list[Search]:
        return [*self.ends, *(s for _, s in self.points)]


def non_dominated(designs: list[Evaluation]) -> list[Evaluation]:
    """The feasible designs no other feasible design beats in both objectives, by J1."""
    pts = sorted((e for e in designs if e.feasible and None not in e.objectives[:2]),
                 key=lambda e: (e.objectives[0], e.objectives[1]))
    out: list[Evaluation] = []
    for e in pts:
        if not out or e.objectives[1] < out[-1].objectives[1]:
            out.append(e)
    return out


def pareto_sweep(ev: Evaluator, on_note=None) -> Front:
    """The front's ends and its ε points (see the module doc)."""
    p = ev.problem
    seed = p.settings["seed"]
    note = on_note or (lambda line: None)
    a = search(ev, 0, seed=seed, tag=" J1", x0=p.base_x())
    note(f"J1 alone: {_txt(a.best)}")
    b = search(ev, 1, seed=seed + 1, tag=" J2", x0=p.base_x())
    note(f"J2 alone: {_txt(b.best)}")
    front = Front((a, b))
    if not front.feasible:
        return front
    j2_a, j2_b = a.best.objectives[1], b.best.objectives[1]
    n = p.settings["pareto_points"]
    if j2_a <= j2_b:
        note("the objectives do not conflict: one design minimises both")
        return front
    for i in range(1, n + 1):
        eps = j2_a - i * (j2_a - j2_b) / (n + 1)
        s = search(ev, 0, eps, seed=seed + 1 + i, tag=f" ε{i}", x0=a.best.x)
        front.points.append((eps, s))
        note(f"ε {i}/{n}: J2 ≤ {eps:.4g}: {_txt(s.best)}")
    return front


def _txt(e: Evaluation) -> str:
    js = ", ".join("none" if j is None else f"{j:.4g}" for j in e.objectives)
    return f"J = ({js})" + ("" if e.feasible else f", infeasible (violation {e.violation:.3g})")
