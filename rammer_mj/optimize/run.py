"""``rammer_mj.optimize()``: the whole optimisation, from the problem to the files.

1. read and check the problem: every case of the defaults and of the bounds'
   two corners is built and its time step checked, so a problem no design
   could run is refused before anything is written;
2. open the folder's store (``Store.open(resume, grows=True)``): the trials a
   previous run finished are there and are not computed again;
3. evaluate the defaults, then DE + polish (one objective) or the ε-constraint
   sweep (two), every batch on one :class:`~rammer_mj.studies.Pool`;
4. feasible: the robustness Monte Carlo at the optimum, best.toml;
   infeasible: least_violating.toml and the report says so;
5. designs.csv (after every batch), cases.csv, optimize.json, convergence.png,
   pareto.png, robustness.csv — each written atomically.
"""

from __future__ import annotations

import os
import shutil
import tempfile
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..config import ConfigError
from ..output import fsync_dir, out_path, write_atomic
from ..studies.executor import Pool
from ..studies.store import STUDY_JSON, Store
from ..studies.study import Study, check_trials
from .batch import Evaluator
from .evaluate import Evaluation, energy
from .problem import Problem, load_problem, problem_from_dict

__all__ = ["OptimizeResult", "check_problem", "optimize"]


@dataclass
class OptimizeResult:
    problem: Problem
    feasible: bool
    best: Evaluation | None             # None when infeasible: never a result
    least_violating: Evaluation | None  # the infeasible problem's nearest design
    base: Evaluation                    # the defaults
    designs: list[Evaluation]
    history: list[dict] = field(default_factory=list)
    front: list[Evaluation] | None = None
    marked: list[Evaluation] = field(default_factory=list)      # the Pareto sweep's optima
    epsilon: list[tuple[float, Evaluation]] = field(default_factory=list)  # (ε, its optimum)
    robustness: Any = None
    counts: dict[str, int] = field(default_factory=dict)
    out: Path | None = None
    wall_time: float = 0.0
    files: list[str] = field(default_factory=list)

    @property
    def x(self) -> dict[str, float] | None:
        return None if self.best is None else self.problem.design(self.best.x)

    def config(self):
        """The optimum's configuration (None if infeasible)."""
        return None if self.best is None else self.problem.config(self.best.x)


def _as_problem(problem) -> Problem:
    if isinstance(problem, Problem):
        return problem
    if isinstance(problem, Mapping):
        return problem_from_dict(problem)
    return load_problem(problem)


def check_problem(p: Problem) -> None:
    """Refuse a problem whose defaults or bound corners cannot run in some case."""
    lo = [v.lo for v in p.variables]
    hi = [v.hi for v in p.variables]
    x0 = [min(max(x, a), b) for x, a, b in zip(p.base_x(), lo, hi, strict=True)]
    trials = [p.trial(x, c) for x in (x0, lo, hi) for c in p.cases]
    check_trials(Study(p.base, trials, "list"),
                 fix="change the [variables] bounds, the [cases] or [set]")


def _open_folder(out: Path, resume: bool) -> None:
    if out.exists() and not out.is_dir():
        raise ConfigError(f"--out {out}: exists and is not a folder; give a folder path")
    if resume:
        if not (out / STUDY_JSON).exists():
            raise ConfigError(f"--resume: {out} holds no optimisation ({STUDY_JSON} is missing);"
                              " give the --out of an earlier run")
    elif out.exists() and any(out.iterdir()):
        what = "an earlier optimisation" if (out / STUDY_JSON).exists() else "other files"
        raise ConfigError(f"--out {out}: holds {what}; add --resume to carry on, or give a new "
                          "or empty folder")


def optimize(problem, out: str | os.PathLike | None = None, *, executor=None,
             workers: int | None = None, resume: bool = False, progress: bool | None = False,
             on_note: Callable[[str], None] | None = None, plot: bool = True
             ) -> OptimizeResult:
    """Optimise ``problem`` (an OPT.toml path, its parsed dict, or a :class:`Problem`).

    ``out``: the folder (None: a temporary one, removed at the end); ``resume=True``
    carries on in it without computing any trial it holds.  ``executor``: a
    ``distributed.Client`` or any Executor; else ``workers`` processes.
    """
    from .de import search
    from .outputs import designs_csv

    t0 = time.perf_counter()
    p = _as_problem(problem)
    check_problem(p)
    note = on_note or (lambda line: None)
    tmp = None
    if out is None:
        if resume:
            raise ConfigError("resume needs the output folder; give --out DIR")
        tmp = Path(tempfile.mkdtemp(prefix="rammer-optimize-"))
        folder = tmp
    else:
        folder = out_path(out)
        _open_folder(folder, resume)
    pool = Pool(executor, workers)
    study = Study(p.base, [p.trial(p.base_x(), c) for c in p.cases], "list",
                  {"optimize": True})
    store = Store(folder, study)
    try:
        store.open(resume, grows=True)
        on_disk = len(store.rows)
        for line in store.notes:
            note(line)
        if p.source:
            write_atomic(folder / "problem.toml", p.source)
        from .outputs import cases_csv

        write_atomic(folder / "cases.csv", cases_csv(p))

        def on_batch(ev: Evaluator) -> None:
            write_atomic(folder / "designs.csv", designs_csv(p, ev.designs))

        with pool:
            ev = Evaluator(p, store, pool, on_batch=on_batch, progress=progress, note=note)
            base = ev([p.base_x()], "base")[0]
            front = None
            marked: list[Evaluation] = []
            eps_points: list[tuple[float, Evaluation]] = []
            if len(p.objectives) == 1:
                s = search(ev, 0, x0=p.base_x())
                history, top = s.history, s.best
            else:
                from .pareto import non_dominated, pareto_sweep

                fr = pareto_sweep(ev, note)
                history = [h for s in fr.searches() for h in s.history]
                top = fr.ends[0].best
                marked = [s.best for s in fr.searches()]
                eps_points = [(eps, s.best) for eps, s in fr.points]
                front = non_dominated(ev.designs)
            feasible = top.feasible and None not in top.objectives
            if not feasible:    # the least violating of all designs met
                top = min(ev.designs, key=lambda e: energy(e, 0))
            rob = None
            if feasible:
                from .robustness import robustness

                rob = robustness(p, top, store, pool, progress=progress)
        result = OptimizeResult(p, feasible, top if feasible else None,
                                None if feasible else top, base, ev.designs, history, front,
                                marked, eps_points, rob, {"designs": len(ev.designs),
                                              "trials_on_disk": on_disk,
                                              "trials_computed": len(store.rows) - on_disk},
                                None if tmp else folder)
        store.finish([store.rows[i] for i in sorted(store.rows)], None)
        result.wall_time = time.perf_counter() - t0
        if tmp is None:
            result.files = _write(folder, result, plot)
        return result
    finally:
        store.close()
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)


def _write(folder: Path, r: OptimizeResult, plot: bool) -> list[str]:
    from .outputs import best_toml, designs_csv, optimize_json, robustness_csv

    p = r.problem
    e = r.best or r.least_violating
    files: dict[str, str | bytes] = {"designs.csv": designs_csv(p, r.designs)}
    name = "best.toml" if r.feasible else "least_violating.toml"
    files[name] = best_toml(p, e, r.feasible)
    stale = ["least_violating.toml" if r.feasible else "best.toml"]
    if r.robustness is not None:
        files["robustness.csv"] = robustness_csv(p, r.robustness)
    else:
        stale.append("robustness.csv")
    if r.front is not None:
        from .outputs import front_csv

        files["pareto.csv"] = front_csv(p, r.front)
    if plot:
        from .plots import plot_convergence, plot_pareto

        files["convergence.png"] = plot_convergence(p, r.designs)
        if r.front is not None:
            files["pareto.png"] = plot_pareto(p, r.designs, r.front, r.marked, r.base)
    files["optimize.json"] = optimize_json(p, r, r.wall_time)
    for n, content in files.items():
        write_atomic(folder / n, content)
    for n in stale:
        try:
            (folder / n).unlink()
        except FileNotFoundError:
            pass
    fsync_dir(folder)
    return sorted(files)
