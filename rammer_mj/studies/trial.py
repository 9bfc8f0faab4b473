"""What a worker runs for one trial: a configuration in, a row (or a whole result) out.

These functions run in whichever process the executor picks (this one, a
pool's worker, a Dask worker), so they are plain module-level functions of
plain data: the base configuration as a dict and the trial's inputs.  A
trial's own failure (a bad configuration, an engine error) is its row's
``error``; an interrupt is not caught.
"""

from __future__ import annotations

import os
import signal
from collections.abc import Mapping
from typing import Any

from ..config import Config, ConfigError
from .rows import SUMMARY_COLUMNS

__all__ = ["default_workers", "one_line", "run_result", "run_row", "worker_init"]


def one_line(err: BaseException) -> str:
    """An exception as the one line a row or a message carries."""
    from ..guards import GuardError

    # a bad input and a trial stopped by a runtime guard carry their own one line
    text = str(err) if isinstance(err, (ConfigError, GuardError)) else \
        f"{type(err).__name__}: {err}"
    return " ".join(text.split()) or type(err).__name__


def _config(base: Mapping[str, Any], inputs: Mapping[str, Any]) -> Config:
    from ..stability import resolve_timestep

    return resolve_timestep(Config({**base, **inputs}))


def summary_row(s: Mapping[str, Any]) -> dict[str, Any]:
    """A trial summary's row cells (:data:`SUMMARY_COLUMNS`, the step used, the warnings)."""
    return {**{k: s.get(k) for k in SUMMARY_COLUMNS},
            "timestep": s["config"]["solver"]["timestep"],
            "warnings": " | ".join(s.get("warnings") or ()) or None, "error": None}


def run_row(base: Mapping[str, Any], inputs: Mapping[str, Any],
            engine: str = "mujoco") -> dict[str, Any]:
    """One trial: its row cells, or ``{"error": ...}``."""
    try:
        from ..simulation import run_trial

        s = run_trial(_config(base, inputs), engine=engine).summary
    except Exception as err:  # the trial's failure is its row; interrupts are not caught
        return {"error": one_line(err)}
    return summary_row(s)


def run_result(base: Mapping[str, Any], inputs: Mapping[str, Any], engine: str = "mujoco"):
    """One trial's whole :class:`~rammer_mj.results.TrialResult` (series too), for plots.

    The MuJoCo model and poses stay behind: they are large and the caller
    needs the series and the summary.
    """
    from ..simulation import run_trial

    r = run_trial(_config(base, inputs), engine=engine)
    r.extra = {k: v for k, v in r.extra.items() if k not in ("model", "qpos")}
    return r


def worker_init() -> None:
    """Set up a pool worker: the parent handles Ctrl-C and outlives no worker."""
    # The parent handles Ctrl-C and stops the workers; a worker must not die
    # half-way through a trial on the terminal's SIGINT.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    # A parent killed outright (SIGKILL) cannot stop its pool: have Linux send
    # SIGTERM to the worker when the parent dies, so no orphan keeps computing.
    try:
        import ctypes

        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):  # not Linux: the pool's own shutdown must do
        pass


def default_workers() -> int:
    """The CPUs this process may use."""
    try:
        return len(os.sched_getaffinity(0)) or 1
    except (AttributeError, OSError):
        return os.cpu_count() or 1
