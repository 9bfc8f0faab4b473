"""A trial's result: the time series, the events, the summary, and writing them.

Both engines (MuJoCo and the reference) produce a :class:`TrialResult` through
:func:`make_result`, so the summary's keys and definitions are one thing.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .config import Config
from .outcome import duration_warning, outcome_keys, peak_warning

# The file writing moved to rammer_mj.output; these names stay importable from here.
from .output import (  # noqa: F401
    _jsonable,
    check_out_dir,
    timeseries_csv,
    write_atomic,
    write_files,
    write_trial,
)
from .table1 import TABLE1_SEPARATE_PROJECTILE, band, verdict

__all__ = [
    "COLUMNS",
    "TABLE1_SEPARATE_PROJECTILE",
    "TrialResult",
    "make_result",
    "verdict",
    "check_out_dir",
    "write_atomic",
    "write_files",
]

# Columns every engine writes, SI units.
COLUMNS = (
    "t",           # s
    "x_rammer",    # m
    "v_rammer",    # m/s
    "x_shell",     # m
    "v_shell",     # m/s
    "p1",          # Pa
    "p2",          # Pa
    "force_ram",   # N, F_RAM (eq. 9) or M_T / i for the rotary motor
    "force_link",  # N, linkage force (pushes only)
    "q_supply",    # m³/s, the flow out of the source (§3a Q_G, §3b Q_1, §7c Q_2in, ...)
    "force_band",  # N, band force in the cone, positive toward the breech (§7a; 0 in a ram)
    "distributor",  # extend / switching / retract / neutral (§7c; a string column)
)
# What a ram-only engine leaves out: no band, the distributor never leaves "extend".
_RAM_DEFAULTS = {"force_band": lambda n: np.zeros(n),
                 "distributor": lambda n: np.full(n, "extend", dtype="<U9")}


# "Steady" = the last 70 % of the ram (issue 2).
STEADY_FRACTION = 0.7


@dataclass
class TrialResult:
    """What a trial gives back.

    ``series`` maps each column name to a numpy array (SI units), ``summary``
    is the dict written to ``summary.json``.  A MuJoCo trial also gives
    :attr:`qpos` and :attr:`model`, to replay its poses (``data.qpos =
    result.qpos[k]; mujoco.mj_kinematics(result.model, data)`` is the state at
    ``result["t"][k]``); ``extra`` holds what else an engine reports (the
    reference: its event log under ``"events"``).
    """

    config: Config
    engine: str
    series: dict[str, np.ndarray]
    summary: dict[str, Any]
    extra: dict[str, Any] = field(default_factory=dict)

    def __getitem__(self, column: str) -> np.ndarray:
        return self.series[column]

    @property
    def qpos(self) -> np.ndarray | None:
        """MuJoCo trials: ``qpos`` at each series time (steps × nq); None for the reference."""
        return self.extra.get("qpos")

    @property
    def model(self):
        """MuJoCo trials: the compiled ``mujoco.MjModel`` that ran; None for the reference."""
        return self.extra.get("model")

    @property
    def rammed(self) -> bool:
        return bool(self.summary["rammed"])

    def write(self, out: str | Path, *, every: int = 1, plot: bool = True,
              extra: dict[str, str | bytes] | None = None) -> Path:
        """Write timeseries.csv, summary.json, ram.png (and ``extra`` files) as the whole
        folder ``out``.

        Everything is rendered in memory first, then written atomically, an
        earlier trial's folder replaced as a whole (see :mod:`rammer_mj.output`).
        """
        return write_trial(self, out, every=every, plot=plot, extra=extra)


# A linkage compressed further than this is no flexible linkage but a rammer
# head deep inside the shell: a sign of a stiffness typed in kN/m for N/m.
PLAUSIBLE_COMPRESSION = 0.05  # m


def _plausibility(config: Config, series: dict[str, np.ndarray], window) -> list[str]:
    """Warnings for a result that the model computes but a device would not do."""
    out = []
    comp = series["x_rammer"][window] - series["x_shell"][window] - config["mechanics.clearance"]
    c_max = float(comp.max()) if comp.size else 0.0
    if c_max > PLAUSIBLE_COMPRESSION:
        k = config["mechanics.linkage_stiffness"]
        out.append(f"the linkage compressed by {c_max * 1e3:.0f} mm (k_RAM = {k:g} N/m): no real "
                   "linkage does that; check mechanics.linkage_stiffness (in N/m: 200 kN/m is 2e5)")
    if np.any(series["x_rammer"][window] >= config["linear.stroke"] - 1e-4):
        out.append("the rammer reached its front stop before the shell reached the end position")
    return out


def _record_warning(every: int, steps: int | None) -> list[str]:
    """A thinned record (issue 9 §2: memory stays bounded) says so: its peaks and means are
    those of the kept steps."""
    if every <= 1:
        return []
    return [f"the series keeps every {every}th of the {steps} steps (memory stays bounded); "
            "peaks and means are those of the kept steps: a shorter solver.duration or a "
            "larger solver.timestep keeps them all"]


def make_result(config: Config, engine: str, series: dict[str, np.ndarray], *,
                rammed: bool, t_ram: float | None, v_shell_end: float | None,
                v_rammer_end: float | None, t_engage: float | None, reason: str,
                cavitation: bool, t_end: float, extra: dict[str, Any] | None = None,
                warnings: tuple[str, ...] | list[str] = (),
                x_rammer_end: float | None = None, oil: float | None = None,
                cycle: dict[str, Any] | None = None,
                steps: int | None = None, record_every: int = 1,
                ) -> TrialResult:
    """Assemble the summary from an engine's series and events.

    ``t_ram`` and the end velocities come from the engine (each locates the
    end position its own way); the peak and steady figures are computed here
    from the series, over ``[0, t_ram]`` (if not rammed: up to the reversal in a cycle, else
    the whole run).

    The cycle's keys (MODEL.md §7d, CYCLE.md) come from :func:`rammer_mj.outcome.outcome_keys`:
    ``x_rammer_end`` is the rammer's position at t_ram (else interpolated from the
    series), ``oil`` the engine's ∫ q_supply dt (else the series' trapezoid),
    ``cycle`` the cycle's events (None: the trial ran as a ram, no band, no reversal).
    ``steps`` the steps taken (default: one per series row); ``record_every`` > 1 says the
    series kept every that many steps (the bounded record of :mod:`rammer_mj.guards`).
    """
    if cycle is None:
        for name, make in _RAM_DEFAULTS.items():
            if name not in series:
                series[name] = make(len(series["t"]))
    for name in COLUMNS:
        if name not in series:
            raise KeyError(f"engine {engine} did not produce column {name}")
    t = series["t"]
    # the ram's figures end at the end position; a cycle that never got there, at its
    # reversal (what follows is the return stroke, not the ram)
    t_rev = cycle.get("t_reverse") if cycle else None
    t_stop = t_ram if (rammed and t_ram is not None) else (t_rev if t_rev is not None else t_end)
    window = t <= t_stop + 1e-12
    steady = window & (t >= (1.0 - STEADY_FRACTION) * t_stop)
    if not np.any(steady):
        steady = window

    def peak(col: str) -> float:
        return float(np.max(series[col][window]))

    def mean(col: str) -> float:
        return float(np.mean(series[col][steady]))

    v_shell_max = peak("v_shell")
    warnings = [*warnings, *_plausibility(config, series, window),
                *peak_warning(config, v_shell_max, v_shell_end, rammed),
                *duration_warning(config, series, rammed=rammed, cycle=cycle, reason=reason),
                *_record_warning(record_every, steps)]
    summary: dict[str, Any] = {
        "engine": engine,
        "motor": config["motor"],
        "rammed": bool(rammed),
        "reason": reason,
        "verdict": verdict(v_shell_end, rammed, config["ammunition.kind"]),
        "t_ram": float(t_ram) if (rammed and t_ram is not None) else None,
        "v_shell_end": None if v_shell_end is None else float(v_shell_end),
        "v_rammer_end": None if v_rammer_end is None else float(v_rammer_end),
        "t_engage": None if t_engage is None else float(t_engage),
        "p1_max": peak("p1"),
        "p2_max": peak("p2"),
        "p1_mean_steady": mean("p1"),
        "p2_mean_steady": mean("p2"),
        "q_supply_mean": mean("q_supply"),
        "v_shell_max": v_shell_max,
        "cavitation": bool(cavitation),
        "t_end": float(t_end),
        "steps": int(len(t) if steps is None else steps),
        "record_every": int(record_every),
        "warnings": list(warnings),
    }
    if "p_s" in series:   # MODEL.md §8: the supply node (source.kind = "pump")
        summary["p_s_min"] = float(np.min(series["p_s"][window]))
        summary["p_s_mean_steady"] = mean("p_s")
        summary["q_pump_mean"] = mean("q_pump")
    summary.update(outcome_keys(config, series, rammed=rammed, t_ram=summary["t_ram"],
                                x_rammer_end=x_rammer_end, oil=oil, cycle=cycle, reason=reason))
    summary["suspect"] = bool(warnings)        # never shown as a clean pass
    summary["table1_band"] = list(band(config["ammunition.kind"]).outer)
    summary["config"] = config.to_dict()
    return TrialResult(config, engine, series, summary, extra or {})
