"""convergence.png and pareto.png.

convergence.png: every design evaluated, in the order evaluated — its
objective if feasible (dots), the best so far (a line); beneath, the
violation of the infeasible ones and the least so far (log scale), so a run
that never became feasible shows it at a glance.  pareto.png: J1 against J2 of
every feasible design (grey), the non-dominated front (line), the ε-constraint
optima and the two ends (marked), and the defaults if feasible.
"""

from __future__ import annotations

import io
import math
from collections.abc import Sequence

from .evaluate import Evaluation
from .problem import Problem

__all__ = ["plot_convergence", "plot_pareto"]


def _fig(w: float, h: float, rows: int = 1):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(w, h), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(rows, 1, sharex=True, squeeze=False)[:, 0]
    return fig, axes


def _png(fig) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    return buf.getvalue()


def plot_convergence(problem: Problem, designs: Sequence[Evaluation], k: int = 0) -> bytes:
    """convergence.png's bytes (objective ``k``)."""
    fig, (ax, av) = _fig(7.5, 5.5, 2)
    obj = problem.objectives[k]
    n = [e.index for e in designs]
    feas = [(e.index, e.objectives[k]) for e in designs if e.feasible and
            e.objectives[k] is not None]
    phases = sorted({e.phase.split(" ")[0] for e in designs})
    colours = dict(zip(phases, ["tab:gray", "tab:blue", "tab:orange", "tab:green",
                                "tab:purple", "tab:brown"] * 4, strict=False))
    for ph in phases:
        pts = [(e.index, e.objectives[k]) for e in designs if e.phase.split(" ")[0] == ph
               and e.feasible and e.objectives[k] is not None]
        if pts:
            ax.plot(*zip(*pts, strict=True), ".", ms=4, color=colours[ph], label=ph)
    if feas:
        xs, best, b = [], [], math.inf
        for i, j in feas:
            b = min(b, j)
            xs.append(i)
            best.append(b)
        ax.step(xs, best, where="post", color="k", lw=1.5, label="best so far")
        ax.legend(fontsize=8, loc="upper right")
    else:
        ax.text(0.5, 0.5, "no feasible design", transform=ax.transAxes, ha="center",
                color="tab:red")
    ax.set_ylabel(f"J{k + 1}" + (f" [{obj.unit}]" if obj.unit else ""))
    ax.set_title(f"J{k + 1} = {obj.text()}", fontsize=9)
    ax.grid(alpha=0.3)
    inf = [(e.index, e.violation) for e in designs if not e.feasible]
    if inf:
        av.semilogy(*zip(*inf, strict=True), ".", ms=4, color="tab:red", label="infeasible")
        least, b = [], math.inf
        for _, v in inf:
            b = min(b, v)
            least.append(b)
        av.step([i for i, _ in inf], least, where="post", color="tab:red", lw=1,
                label="least so far")
        av.legend(fontsize=8, loc="upper right")
    av.set_ylabel("violation (infeasible)")
    av.set_xlabel("design evaluated (#)")
    av.grid(alpha=0.3)
    if n:
        av.set_xlim(min(n) - 0.5, max(n) + 0.5)
    return _png(fig)


def plot_pareto(problem: Problem, designs: Sequence[Evaluation], front: Sequence[Evaluation],
                marked: Sequence[Evaluation], base: Evaluation | None) -> bytes:
    """pareto.png's bytes."""
    fig, (ax,) = _fig(6.5, 5.0)
    o1, o2 = problem.objectives[:2]
    feas = [e for e in designs if e.feasible and None not in e.objectives[:2]]
    if feas:
        ax.plot([e.objectives[0] for e in feas], [e.objectives[1] for e in feas], ".",
                color="0.7", ms=4, label=f"feasible designs ({len(feas)})")
    if front:
        ax.plot([e.objectives[0] for e in front], [e.objectives[1] for e in front], "-o",
                color="tab:blue", ms=3, lw=1.2, label="non-dominated front")
    m = [e for e in marked if e.feasible]
    if m:
        ax.plot([e.objectives[0] for e in m], [e.objectives[1] for e in m], "D",
                color="tab:orange", ms=6, mfc="none", label="ε-constraint optima and ends")
    if base is not None and base.feasible:
        ax.plot([base.objectives[0]], [base.objectives[1]], "*", color="tab:red", ms=10,
                label="the defaults")
    if not feas:
        ax.text(0.5, 0.5, "no feasible design", transform=ax.transAxes, ha="center",
                color="tab:red")
    ax.set_xlabel(f"J1 = {o1.text()}", fontsize=8)
    ax.set_ylabel(f"J2 = {o2.text()}", fontsize=8)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return _png(fig)
