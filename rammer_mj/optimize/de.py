"""The search: SciPy's differential evolution over the bounds, then a local polish.

Why constraints by a feasibility-rule energy (:func:`.evaluate.energy`) and not
``NonlinearConstraint``: the constraints here are outcomes of a simulation —
words (seated / fell back), values that do not exist for some designs (the
velocity of a shell that was never rammed), steps where the outcome flips.
Deb's rule needs only an ordering, so it is exact for all of these; it is
what SciPy's own constraint handling in DE does (Lampinen's rule), but as one
number it lets a whole generation go to the executor as one vectorised
batch, ranks the infeasible designs by how far they miss (so an infeasible
problem ends with its least-violating design), and leaves the polish free of
gradients that a piecewise simulation does not have.

The polish is a compass (pattern) search from DE's best: the 2·N points one
step either side along each variable, evaluated as one batch (in parallel),
ranked by the same energy; move to the best if it improves, else halve the
step, until every step is below ``polish_xtol`` of its range.  It needs no
derivative, respects the bounds, and converges onto an active constraint's
boundary (where optima of this kind sit) to the step's resolution.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .batch import Evaluator
from .evaluate import OFFSET, Evaluation, energy

__all__ = ["Search", "polish", "run_de", "search"]


@dataclass
class Search:
    """One minimisation's outcome: the best design and how it got there."""

    best: Evaluation
    history: list[dict] = field(default_factory=list)  # per generation / polish step
    message: str = ""


def _record(history: list[dict], ev: Evaluator, phase: str, best: Evaluation,
            k: int, eps: float | None) -> None:
    feasible = energy(best, k, eps) < OFFSET
    history.append({"phase": phase, "designs": len(ev.designs), "energy": energy(best, k, eps),
                    "objective": best.objectives[k], "violation": best.violation,
                    "feasible": feasible})
    what = f"J{k + 1} = {best.objectives[k]:.5g}" if feasible else \
        f"no feasible design yet (least violation {energy(best, k, eps) - OFFSET:.3g})"
    ev.note(f"{phase}: {what}; {len(ev.designs)} designs, {ev.computed} trials computed")


def run_de(ev: Evaluator, k: int = 0, eps: float | None = None, *, seed: int | None = None,
           phase: str = "de", x0=None) -> Search:
    """Differential evolution on objective ``k`` (``eps``: objective 1 ≤ eps as well)."""
    from scipy.optimize import differential_evolution

    p = ev.problem
    s = p.settings
    history: list[dict] = []
    gen = [0]
    best: list[Evaluation | None] = [None]

    def keep_best(evals: list[Evaluation]) -> None:
        for e in evals:
            if best[0] is None or energy(e, k, eps) < energy(best[0], k, eps):
                best[0] = e

    def energies(X):                     # vectorized: X is (N, S)
        evals = ev(np.atleast_2d(X).T, phase, gen[0])
        keep_best(evals)
        return np.array([energy(e, k, eps) for e in evals])

    def callback(intermediate_result):
        gen[0] += 1
        _record(history, ev, f"{phase} {gen[0]}", best[0], k, eps)

    lo = np.array([b[0] for b in p.bounds])
    hi = np.array([b[1] for b in p.bounds])
    if x0 is not None:
        x0 = np.asarray(x0, dtype=float)
        if np.any(x0 < lo) or np.any(x0 > hi):
            x0 = None
    res = differential_evolution(
        energies, p.bounds, maxiter=s["maxiter"], popsize=s["popsize"], tol=s["tol"],
        mutation=tuple(s["mutation"]) if isinstance(s["mutation"], list) else s["mutation"],
        recombination=s["recombination"], rng=s["seed"] if seed is None else seed,
        callback=callback, polish=False, init=s["init"], updating="deferred",
        vectorized=True, x0=x0)
    return Search(best[0], history, str(res.message))


def polish(ev: Evaluator, start: Evaluation, k: int = 0, eps: float | None = None, *,
           step=None, history: list[dict] | None = None, phase: str = "polish") -> Search:
    """Compass search from ``start`` (see the module doc)."""
    p = ev.problem
    s = p.settings
    lo = np.array([b[0] for b in p.bounds])
    hi = np.array([b[1] for b in p.bounds])
    span = hi - lo
    tol = s["polish_xtol"] * span
    h = np.clip(np.asarray(step, float) if step is not None else 0.05 * span, tol, 0.25 * span)
    best = start
    history = [] if history is None else history
    for n in range(s["polish_maxiter"]):
        x = np.array(best.x)
        cands = []
        for i in range(len(x)):
            for sgn in (1.0, -1.0):
                y = x.copy()
                y[i] = float(np.clip(x[i] + sgn * h[i], lo[i], hi[i]))
                if y[i] != x[i]:
                    cands.append(y)
        if not cands:
            break
        evals = ev(cands, phase)
        top = min(evals, key=lambda e: energy(e, k, eps))
        if energy(top, k, eps) < energy(best, k, eps):
            best = top
        else:
            h = h / 2.0
        _record(history, ev, f"{phase} {n + 1}", best, k, eps)
        if np.all(h < tol):
            break
    return Search(best, history, "polished")


def search(ev: Evaluator, k: int = 0, eps: float | None = None, *, seed: int | None = None,
           tag: str = "", x0=None) -> Search:
    """DE, then the polish (if the problem asks for it) from DE's best."""
    de = run_de(ev, k, eps, seed=seed, phase=f"de{tag}", x0=x0)
    if not ev.problem.settings["polish"]:
        return de
    # The polish starts from a step the size of DE's last spread over the designs near its best.
    xs = np.array([e.x for e in ev.designs[-max(5, len(ev.designs) // 4):]])
    step = xs.std(axis=0) if len(xs) > 1 else None
    out = polish(ev, de.best, k, eps, step=step, history=de.history, phase=f"polish{tag}")
    out.message = de.message
    return out
