"""One measured run against its simulation: what a worker computes for the fit.

A :class:`RunProblem` holds what the worker needs (the run's configuration,
its measured samples, their noise and the sensors' lags); :func:`task` runs
the trial at a parameter vector and returns the weighted residual vector
(simulated reading − measured reading) / σ over every used sample of every
signal, so only that array travels back to the fitting process.

How a run is simulated:

- ``offload``: ``run_trial(cfg, offload=True)``, the paper's off-load
  condition (no shell; it ends on the front stop);
- ``ram``: ``control.mode = "ram"`` with the end position moved to the end of
  the stroke, so the trial runs on over the whole measured span instead of
  ending wherever the current parameters put the shell at L_ram (the
  measured trace is cut at the end position by the inspector, ``t_end``);
- ``cycle``: ``control.mode = "cycle"``, the whole measured cycle (MODEL.md §7).

The time step is chosen per evaluation, continuously in the parameters (a
rounded step would put steps into the residual that a finite-difference
Jacobian sees): the largest that the project's checks allow with a margin,
capped where the accuracy benchmark shows the error negligible (see
:func:`timestep_for`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..config import Config, ConfigError
from ..guards import GuardError
from .sensors import lag_filter

__all__ = ["SignalData", "RunProblem", "task", "timestep_for", "simulate", "STEP_CAP",
           "STEP_MARGIN", "CANDIDATE_RATE", "PENALTY"]

# The cap: solver steps up to 3.5e-4 s change a ram's summary figures by < 0.12 % and its end
# velocity by < 0.01 % against 1e-4 s (issue 10 §3; bench/bench_inspect.py measures what it does
# to a fit).  The margin keeps clear of the linearised RK4 and eq. 16 limits.
STEP_CAP = 3.5e-4
# A cycle run's driving band enters the cone inside a step; at 3.5e-4 s that moves the seating
# depth by ~0.1-0.3 %, which a displacement sensor resolves, so a cycle is fitted at the
# paper's step (where MuJoCo's depth agrees with the reference to 0.01-0.14 %).
STEP_CAP_CYCLE = 1e-4
STEP_MARGIN = 0.9
STEPS_PER_PULSATION = 100
CANDIDATE_RATE = 1000.0   # Hz: the sampling of the traces for sensor advice
PENALTY = 1e3             # residual per sample when a trial cannot run at some parameters


@dataclass
class SignalData:
    name: str
    t: np.ndarray          # sample times used by the fit [s]
    y: np.ndarray          # measured readings there (SI)
    sigma: float           # standard deviation of a reading (SI)
    lag: float = 0.0       # the sensor's first-order lag [s]
    sigma_source: str = ""


@dataclass
class RunProblem:
    name: str
    kind: str                      # offload, ram, cycle
    values: dict[str, Any]         # the run's configuration (given keys, SI)
    t_end: float                   # the end of the fitted span [s]
    signals: list[SignalData] = field(default_factory=list)

    @property
    def n(self) -> int:
        return sum(len(s.t) for s in self.signals)


def timestep_for(cfg: Config, cap: float = STEP_CAP) -> float:
    """The largest step the project's checks allow for ``cfg`` with STEP_MARGIN, at most ``cap``."""
    from ..stability import step_limits

    lim = step_limits(cfg)
    limits = [cap, STEP_MARGIN * lim.dt_rk4, STEP_MARGIN * lim.dt_eq16, lim.dt_contact_good]
    f_p = cfg["source.pulsation_frequency"]
    if f_p > 0 and cfg["source.pressure_amplitude"] > 0:
        limits.append(1.0 / (STEPS_PER_PULSATION * f_p))
    return float(min(limits))


def config_for(problem: RunProblem, params: dict[str, float], cap: float) -> Config:
    """The run's configuration at ``params``, with its duration and time step."""
    values = {**problem.values, **params}
    cfg = Config(values)
    extra: dict[str, Any] = {}
    if problem.kind == "ram":
        # run on past L_ram: the measured span decides where the comparison ends
        extra["mechanics.ram_length"] = cfg["linear.stroke"] - cfg["mechanics.clearance"]
    extra["solver.timestep"] = timestep_for(cfg, min(cap, STEP_CAP_CYCLE)
                                            if problem.kind == "cycle" else cap)
    extra["solver.duration"] = max(problem.t_end + 0.02, 12 * extra["solver.timestep"])
    return cfg.replace(extra)


def simulate(problem: RunProblem, params: dict[str, float], cap: float = STEP_CAP):
    """The run's trial at ``params`` (a TrialResult)."""
    from ..simulation import run_trial

    cfg = config_for(problem, params, cap)
    return run_trial(cfg, offload=problem.kind == "offload")


def readings(series: dict[str, np.ndarray], sig: SignalData, t: np.ndarray) -> np.ndarray:
    """The noise-free reading of one signal at ``t`` (the sensor's lag, then sampling)."""
    ts = series["t"]
    y = series[sig.name]
    if sig.lag > 0:
        y = lag_filter(ts, y, sig.lag)
    return np.interp(t, ts, y)


def residual_of(problem: RunProblem, series: dict[str, np.ndarray]) -> np.ndarray:
    parts = [(readings(series, s, s.t) - s.y) / s.sigma for s in problem.signals]
    return np.concatenate(parts) if parts else np.zeros(0)


def candidate_traces(problem: RunProblem, series: dict[str, np.ndarray]
                     ) -> dict[str, np.ndarray]:
    """Every signal a sensor could measure in this run, at CANDIDATE_RATE, without lag."""
    names = ["x_rammer", "v_rammer", "p1", "p2", "q_supply"]
    if problem.kind != "offload":
        names += ["x_shell", "v_shell"]
    t = np.arange(0.0, problem.t_end + 1e-12, 1.0 / CANDIDATE_RATE)
    return {n: np.interp(t, series["t"], series[n]) for n in names}


def task(item: tuple[RunProblem, dict[str, float], float, bool]) -> dict[str, Any]:
    """Worker: ``(problem, params, step cap, want traces)`` -> residual (and traces)."""
    problem, params, cap, want = item
    try:
        result = simulate(problem, params, cap)
    except (ConfigError, GuardError) as err:  # a guard-stopped trial: a penalty too
        return {"r": np.full(problem.n, PENALTY), "error": str(err), "dt": math.nan}
    series = result.series
    r = residual_of(problem, series)
    if not np.all(np.isfinite(r)):  # a trial that blew up at these parameters
        return {"r": np.full(problem.n, PENALTY), "error": "the trial's traces are not finite",
                "dt": math.nan}
    out: dict[str, Any] = {"r": r, "error": None, "dt": float(series["t"][1] - series["t"][0])}
    if want:
        out["traces"] = candidate_traces(problem, series)
        grid = np.arange(0.0, problem.t_end + 1e-12, 1.0 / CANDIDATE_RATE)
        out["curves"] = {s.name: readings(series, s, grid) for s in problem.signals}
        out["summary"] = {k: result.summary.get(k) for k in ("reason", "t_ram", "v_shell_end",
                                                                "warnings", "outcome")}
    return out
