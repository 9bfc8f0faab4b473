"""``rammer_mj.sweep(...)``: a study from Python, and the table it returns.

A sweep returns a :class:`Table` whatever is installed: a list of row dicts
(one per trial, in index order) that knows its columns and turns itself into
a pandas DataFrame on request (:meth:`Table.to_pandas`, or ``as_frame=True``),
and gives the reliability figures: the shares that fell back and were not rammed,
with their Wilson intervals, over the whole study and per group
(:meth:`Table.shares`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from ..config import Config, ConfigError, load_config
from .design import MonteCarloSamples, grid
from .stats import Share, groups, outcome_shares
from .study import Study, with_auto_step
from .vary import key_of

__all__ = ["Table", "sweep"]


class Table(list):
    """A study's rows: a list of dicts in trial order, with ``columns``."""

    def __init__(self, rows: Sequence[Mapping[str, Any]] = (), columns: Sequence[str] = ()):
        super().__init__(rows)
        self.columns = list(columns)

    def to_pandas(self):
        """The rows as a pandas DataFrame (needs pandas: pip install '.[study]')."""
        try:
            import pandas as pd
        except ImportError:
            raise ImportError("Table.to_pandas() needs pandas; install it with "
                              "pip install pandas (from a clone: pip install '.[study]')") \
                from None
        return pd.DataFrame(list(self), columns=self.columns)

    def column(self, name: str) -> list[Any]:
        """One column's values, in trial order."""
        return [r.get(name) for r in self]

    def shares(self, by: Sequence[str] | None = None) -> dict[Any, dict[str, Share]]:
        """The shares of trials that ``fell back`` and were ``not rammed`` (MODEL.md §7d),
        each a :class:`~rammer_mj.studies.stats.Share` (k, n, 95 % Wilson interval lo–hi).

        ``by=None``: ``{"fell back": Share, "not rammed": Share}`` over the whole study.
        ``by=["motor"]`` (any columns): ``{("linear",): {...}, ("rotary",): {...}}``, one
        entry per group, as the printed report gives them.
        """
        if by is None:
            return outcome_shares(self)
        return {g: outcome_shares(rows) for g, rows in groups(self, list(by)).items()}


def _study(base: Config, grid_or_samples) -> Study:
    if isinstance(grid_or_samples, Mapping):
        trials = grid(grid_or_samples)
        return Study(with_auto_step(base, list(grid_or_samples)), trials, "grid")
    trials = [dict(t) for t in grid_or_samples]
    for t in trials:
        for k in t:
            key_of(f"{k}=...", k)
    keys = {k for t in trials for k in t}
    base = with_auto_step(base, keys)
    if isinstance(grid_or_samples, MonteCarloSamples):
        meta = {"seed": grid_or_samples.seed, "samples": len(trials),
                "vary": [f"{k}={v}" for k, v in grid_or_samples.vary.items()]}
        if grid_or_samples.sampling != "random":
            meta["sampling"] = grid_or_samples.sampling
        return Study(base, trials, "monte-carlo", meta)
    return Study(base, trials, "list")


def sweep(config: Config | Mapping[str, Any] | None = None,
          grid_or_samples: Mapping[str, Any] | Sequence[Mapping[str, Any]] | None = None,
          executor=None, out: str | Path | None = None, *, workers: int | None = None,
          resume: bool = False, progress: bool | None = None, plot: bool = True,
          as_frame: bool | None = None, timestep_auto: bool = True):
    """Run a study and return its table.

    ``grid_or_samples`` is a mapping ``{key: values}`` (a grid; values a list
    or a spec string such as ``"0:70:5"``), or a sequence of trial inputs such
    as :func:`~rammer_mj.studies.monte_carlo` returns.  ``executor`` is any
    ``concurrent.futures`` executor (e.g. ``distributed.Client(...).get_executor()``;
    a ``distributed.Client`` works too); without one, trials run in a process pool
    of ``workers`` processes (default: the CPU count; 1 runs them in this process).
    ``out`` is a folder for results.csv, results.parquet, study.json and
    sweep.png; ``resume=True`` runs only the trials missing there.

    Unless the configuration sets ``solver.timestep`` (or the study varies it),
    trials take ``solver.timestep = "auto"`` (:func:`rammer_mj.stability.auto_timestep`;
    ``timestep_auto=False`` keeps the configuration's step); each row's
    ``timestep`` column is the step it used.

    Returns a :class:`Table` (a list of row dicts in index order; ``table.shares()``
    and ``table.shares(by=["motor"])`` the shares that fell back and were not rammed,
    with Wilson intervals); ``as_frame=True`` returns a pandas DataFrame instead.
    """
    if isinstance(config, Config) or config is None:
        base = config if config is not None else load_config()
    else:
        base = load_config(overrides=config)
    if grid_or_samples is None:
        raise ConfigError("give a grid {key: values} or a list of trial inputs")
    study = _study(base, grid_or_samples)
    if not timestep_auto:
        study.base = base
    from .runner import run_study

    rows = run_study(study, executor, out, workers=workers, resume=resume, progress=progress,
                     plot=plot)
    table = Table(rows, study.columns)
    return table.to_pandas() if as_frame else table
