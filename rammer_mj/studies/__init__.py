"""Studies: many trials over configuration keys — sweeps, Monte Carlo, the motor comparison.

One idea a file (see "Where things are" in the README):

- :mod:`.vary` reads ``--vary KEY=SPEC``; :mod:`.distributions` the distributions
  (scipy.stats by name); :mod:`.design` makes the trials (grids, Monte Carlo with
  random, Sobol or Latin hypercube samples);
- :mod:`.study` holds a study and study.json, and refuses a study no trial could run;
- :mod:`.trial` is what a worker runs; :mod:`.executor` where it runs (this process,
  a process pool, Dask); :mod:`.runner` runs a study (or any list of trials) on it;
- :mod:`.rows` the row schema and the distrustful reading of results.csv;
  :mod:`.store` the study folder (resume); :mod:`.lock` one process per folder;
- :mod:`.stats` shares, Wilson intervals, summaries per group; :mod:`.labels`
  people's names and units; :mod:`.report` what a sweep prints;
  :mod:`.plot_sweep` sweep.png, :mod:`.plot_compare` compare.png;
- :mod:`.claims`, :mod:`.held` and :mod:`.compare` the paper's comparison of the motors;
- :mod:`.seating_map` (with :mod:`.plot_seating_map`, :mod:`.map_cli`) the seating map;
- :mod:`.api` ``sweep()`` and its :class:`Table`; :mod:`.cli` the commands.

Python::

    from rammer_mj.studies import sweep, monte_carlo
    table = sweep(cfg, {"mechanics.elevation_deg": "0:70:5", "motor": ["linear", "rotary"]},
                  out="rammer-runs/elevation")
    table = sweep(cfg, monte_carlo({"mechanics.tray_friction":
                                    "truncnorm(-2,2,loc=0.15,scale=0.025)"}, 256, seed=1,
                                   sampling="sobol"))
    df = table.to_pandas()
"""

from .api import Table, sweep
from .claims import Claim, claims
from .design import SAMPLINGS, MonteCarloSamples, grid, monte_carlo
from .distributions import Choice, Normal, ScipyDistribution, Uniform
from .executor import Pool, SweepError, TrialsLost
from .rows import SUMMARY_COLUMNS, read_results, read_rows, table_csv
from .runner import StudyInterrupted, evaluate, run_study, run_trials
from .seating_map import SeatingMap, seating_map
from .stats import Share, outcome_shares, outside_share, wilson_interval
from .store import Store, read_study
from .study import Study, StudyFileError, check_trials, study_from_vary, with_auto_step
from .trial import run_result, run_row, worker_init
from .vary import parse_vary

__all__ = [
    "SAMPLINGS", "SUMMARY_COLUMNS", "Choice", "Claim", "MonteCarloSamples", "Normal", "Pool",
    "ScipyDistribution", "SeatingMap", "Share", "Store", "Study", "StudyFileError",
    "StudyInterrupted", "SweepError", "Table", "TrialsLost", "Uniform", "check_trials", "claims",
    "evaluate", "grid", "monte_carlo", "outcome_shares", "outside_share", "parse_vary",
    "read_results", "read_rows", "read_study", "run_result", "run_row", "run_study", "run_trials",
    "seating_map", "study_from_vary", "sweep", "table_csv", "wilson_interval", "with_auto_step",
    "worker_init",
]
