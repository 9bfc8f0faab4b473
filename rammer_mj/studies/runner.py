"""Running a study: check it, run what is missing on the executor, keep every row.

:func:`run_study` is the whole of it for a :class:`.study.Study` in a folder:
refuse a study no trial could run (:func:`.study.check_trials`), open the
folder (:class:`.store.Store`: lock, study.json, the rows already there, each
checked), run the missing trials on a :class:`.executor.Pool` with a progress
bar, append each row as it finishes, and write the final files.

:func:`evaluate` is the same without a folder, for callers that want results
in order (the comparison, a fit's Jacobian columns): any module-level function
of ``(base, inputs)`` over a list of trials.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Mapping, Sequence
from functools import partial
from pathlib import Path
from typing import Any

from ..config import ConfigError
from .executor import Pool
from .study import Study, base_inputs, check_trials
from .trial import run_row

__all__ = ["StudyInterrupted", "evaluate", "make_progress", "run_study", "run_trials"]


class StudyInterrupted(KeyboardInterrupt):
    """Ctrl-C (or SIGTERM) during a study: ``saved`` of ``total`` rows are on disk."""

    def __init__(self, saved: int, total: int, out: Path | None):
        super().__init__(f"{saved} of {total} trials saved")
        self.saved, self.total, self.out = saved, total, out


def make_progress(total: int, initial: int, enabled: bool | None, desc: str = "sweep"):
    """A tqdm bar on a terminal (stderr), or None."""
    if enabled is None:
        enabled = sys.stderr.isatty()
    if not enabled:
        return None
    from tqdm import tqdm

    class _Bar(tqdm):
        monitor_interval = 0  # no monitor thread: the bar starts before the pool forks

    return _Bar(total=total, initial=initial, desc=desc, unit="trial", file=sys.stderr,
                dynamic_ncols=True, smoothing=0.1)


def _pool(executor, workers: int | None, pool: Pool | None) -> Pool:
    return pool if pool is not None else Pool(executor, workers)


def evaluate(base: Mapping[str, Any], trials: Sequence[Mapping[str, Any]],
             fn: Callable[..., Any] = run_row, *args: Any, executor=None,
             workers: int | None = None, pool: Pool | None = None,
             progress: bool | None = False, desc: str = "trials", **kwargs: Any) -> list[Any]:
    """``fn(base, trial, *args, **kwargs)`` for every trial, in parallel; the results in
    trial order.  ``fn`` is a module-level function (it crosses process boundaries); it gets
    the keys the base sets (a Config's given keys), so what follows from a trial's inputs
    follows them."""
    base = base_inputs(base)
    p = _pool(executor, workers, pool)
    out: list[Any] = [None] * len(trials)
    bar = make_progress(len(trials), 0, progress, desc) if trials else None

    def keep(k: int, res: Any) -> None:
        out[k] = res
        if bar is not None:
            bar.update(1)

    try:
        call = fn if not kwargs else partial(fn, **kwargs)
        p.run(call, [(base, dict(t), *args) for t in trials], keep)
    finally:
        if bar is not None:
            bar.close()
    return out


def _run(study: Study, todo: Sequence[int], done: dict[int, dict[str, Any]], pool: Pool,
         store, progress: bool | None, out: Path | None) -> None:
    """Run trials ``todo`` of ``study`` on ``pool``; each row into ``done`` (and the store)."""
    keys, columns = study.keys, study.columns
    bar = make_progress(len(study.trials), len(done), progress) if todo else None
    n_err = 0

    def on_row(k: int, res: dict[str, Any]) -> None:
        nonlocal n_err
        i = todo[k]
        trial = study.trials[i]
        row: dict[str, Any] = {"index": i, **{c: trial.get(c) for c in keys}}
        for c in columns[1 + len(keys):]:
            row[c] = res.get(c)
        done[i] = row
        if store is not None:
            store.append(row)
        if row["error"]:
            n_err += 1
        if bar is not None:
            if n_err:
                bar.set_postfix_str(f"{n_err} failed", refresh=False)
            bar.update(1)

    base = study.base_inputs()
    try:
        pool.run(run_row, [(base, study.trials[i]) for i in todo], on_row)
    except KeyboardInterrupt:
        raise StudyInterrupted(len(done), len(study.trials), out) from None
    finally:
        if bar is not None:
            bar.close()


def run_trials(store, trials: Sequence[Mapping[str, Any]], pool: Pool, *,
               progress: bool | None = False, check: bool = True) -> list[dict[str, Any]]:
    """Rows for ``trials`` (inputs): from the store where it has them, else run and stored.

    For a study that grows as it goes (an optimiser's generations, a fit's
    iterations): a trial not yet in the store's study is appended to it
    (study.json rewritten), the missing ones run on ``pool``, each row appended
    as it finishes; the rows come back in the order of ``trials``.  Opened with
    ``resume=True``, a store finds what an earlier run finished, so nothing on
    disk is computed again.  ``check=False``: a trial no engine would run is not a refusal
    of the whole batch but its own row's ``error`` (an optimiser's design out of reach of
    the step checks is a failed design, not the end of the run).
    """
    idx = store.extend(trials)
    todo = [i for i in dict.fromkeys(idx) if i not in store.rows]
    if check:
        check_trials(store.study, todo)
    _run(store.study, todo, store.rows, pool, store, progress, store.out)
    return [store.rows[i] for i in idx]


def run_study(study: Study, executor=None, out: str | Path | None = None, *,
              workers: int | None = None, resume: bool = False, progress: bool | None = None,
              plot: bool = True, on_start: Callable[[int, int], None] | None = None,
              on_note: Callable[[str], None] | None = None, pool: Pool | None = None,
              plot_file: tuple[str, Callable[[Study, list], bytes]] | None = None,
              ) -> list[dict[str, Any]]:
    """Run the missing trials of ``study``; return all its rows in index order.

    ``out``: the study's folder (see :mod:`.store`); ``resume=True`` runs only
    the trials missing there.  ``on_start(n_done, n_todo)`` is called once the
    folder is read; ``on_note(line)`` with each thing found and done (a
    dropped row, a rewritten study.json).  Ctrl-C raises
    :class:`StudyInterrupted` with the count of rows saved.  ``plot_file = (name,
    fn(study, rows) -> PNG bytes)`` draws another plot than sweep.png (the seating map).
    """
    from .store import Store

    n = len(study.trials)
    p = _pool(executor, workers, pool)
    if out is None:
        if resume:
            raise ConfigError("resume needs the output folder; give --out DIR")
        check_trials(study)
        store, done = None, {}
    else:
        from ..output import out_path

        out = out_path(out)
        check_trials(study)        # before the folder is touched: a refusal writes nothing
        store = Store(out, study)
        done = store.open(resume)
        for line in store.notes:
            if on_note is not None:
                on_note(line)
    try:
        todo = [i for i in range(n) if i not in done]
        if on_start is not None:
            on_start(len(done), len(todo))
        _run(study, todo, done, p, store, progress, out)
        rows = [done[i] for i in range(n)]
        if store is not None:
            from .plot_sweep import plot_study

            name, draw = plot_file if plot_file is not None else ("sweep.png", plot_study)
            store.finish(rows, (lambda: draw(study, rows)) if plot else None, name)
        return rows
    finally:
        if store is not None:
            store.close()
