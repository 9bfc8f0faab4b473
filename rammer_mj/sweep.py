"""Compatibility: the sweep machinery moved to the package :mod:`rammer_mj.studies`.

``import rammer_mj.sweep`` (through importlib: ``rammer_mj.sweep`` is the
function) keeps the names it had.
"""

from .studies import (  # noqa: F401
    SUMMARY_COLUMNS,
    Choice,
    MonteCarloSamples,
    Normal,
    Study,
    SweepError,
    Table,
    Uniform,
    grid,
    monte_carlo,
    outside_share,
    parse_vary,
    read_rows,
    run_study,
    study_from_vary,
    sweep,
    table_csv,
    wilson_interval,
)
from .studies.cli import _register_sweep as register  # noqa: F401
from .studies.cli import cmd_sweep  # noqa: F401
from .studies.plot_sweep import plot_study  # noqa: F401
from .studies.trial import default_workers  # noqa: F401
from .studies.trial import worker_init as _worker_init  # noqa: F401

__all__ = ["SUMMARY_COLUMNS", "Choice", "Normal", "Study", "SweepError", "Uniform", "grid",
           "monte_carlo", "parse_vary", "register", "sweep", "wilson_interval"]
