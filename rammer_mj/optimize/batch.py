"""Evaluating designs in batches: every case of every design as one batch of trials.

A generation of DE (or a polish step) is ``S`` designs × ``C`` cases; all
``S·C`` trials go to the studies' executor at once (:class:`~rammer_mj.studies.Pool`
via :func:`~rammer_mj.studies.run_trials`), so both workers stay busy across
designs, not only within one.  The trials are kept in the optimisation's
folder (a :class:`~rammer_mj.studies.Store` opened with ``grows=True``): each
row is on disk as it finishes, and a design met again — in a later
generation, the polish, another ε of the Pareto sweep, or a resumed run — is
read from there, never computed twice.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

from ..studies.runner import run_trials
from .evaluate import Evaluation, judge
from .problem import Problem

__all__ = ["Evaluator"]


def _key(x: Sequence[float]) -> tuple[float, ...]:
    return tuple(float(v) for v in x)


class Evaluator:
    """Designs → :class:`~.evaluate.Evaluation`, through the store (see the module doc)."""

    def __init__(self, problem: Problem, store, pool, *,
                 on_batch: Callable[[Evaluator], None] | None = None,
                 progress: bool | None = False, note: Callable[[str], None] | None = None):
        self.problem = problem
        self.note = note or (lambda line: None)
        self.store = store
        self.pool = pool
        self.on_batch = on_batch
        self.progress = progress
        self.designs: list[Evaluation] = []           # in the order first evaluated
        self._by_x: dict[tuple[float, ...], Evaluation] = {}
        self.computed = 0      # trials this run computed
        self.reused = 0        # trials found on disk (or earlier in this run)
        self.batches = 0

    def __call__(self, xs: Sequence[Sequence[float]], phase: str,
                 generation: int | None = None) -> list[Evaluation]:
        """The evaluations of designs ``xs`` (each a vector in the problem's variable order)."""
        p = self.problem
        keys = [_key(x) for x in xs]
        fresh = list(dict.fromkeys(k for k in keys if k not in self._by_x))
        if fresh:
            trials = [p.trial(x, case) for x in fresh for case in p.cases]
            before = len(self.store.rows)
            rows = run_trials(self.store, trials, self.pool, progress=self.progress,
                              check=False)
            ran = len(self.store.rows) - before
            self.computed += ran
            self.reused += len({id(r) for r in rows}) - ran
            n = len(p.cases)
            for j, x in enumerate(fresh):
                mine = [dict(r) for r in rows[j * n:(j + 1) * n]]
                objectives, violation, misses = judge(p, mine)
                e = Evaluation(len(self.designs), x, phase, mine, objectives, violation,
                               misses, generation)
                self.designs.append(e)
                self._by_x[x] = e
            self.batches += 1
            if self.on_batch is not None:
                self.on_batch(self)
        return [self._by_x[k] for k in keys]

    def feasible(self) -> list[Evaluation]:
        return [e for e in self.designs if e.feasible and None not in e.objectives]

    def summary(self) -> dict[str, Any]:
        return {"designs": len(self.designs), "trials_computed": self.computed,
                "trials_from_disk": self.reused, "batches": self.batches}
