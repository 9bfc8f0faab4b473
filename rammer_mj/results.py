"""A trial's result: the time series, the events, the summary, and writing them.

Both engines (MuJoCo and the reference) produce a :class:`TrialResult` through
:func:`make_result`, so the summary's keys and definitions are one thing.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .config import Config

__all__ = [
    "COLUMNS",
    "TABLE1_SEPARATE_PROJECTILE",
    "TrialResult",
    "make_result",
    "verdict",
    "write_atomic",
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
    "q_supply",    # m³/s, Q_G (linear) or Q_1 (rotary)
)

UNITS = {
    "t": "s", "x_rammer": "m", "v_rammer": "m/s", "x_shell": "m", "v_shell": "m/s",
    "p1": "Pa", "p2": "Pa", "force_ram": "N", "force_link": "N", "q_supply": "m^3/s",
}

# Table 1: separate-loading projectile, ramming velocity above 0.3 m/s, at most 3 m/s.
TABLE1_SEPARATE_PROJECTILE = (0.3, 3.0)

# mkstemp makes 0600 files; results should get the user's normal permissions.
_UMASK = os.umask(0o022)
os.umask(_UMASK)

# "Steady" = the last 70 % of the ram (issue 2).
STEADY_FRACTION = 0.7


def verdict(v_shell_end: float | None, rammed: bool) -> str:
    """Table 1 verdict for a separate-loading projectile."""
    if not rammed or v_shell_end is None:
        return "not rammed"
    lo, hi = TABLE1_SEPARATE_PROJECTILE
    if v_shell_end < lo:
        return "below"
    if v_shell_end > hi:
        return "above"
    return "within"


@dataclass
class TrialResult:
    """What a trial gives back.

    ``series`` maps each column name to a numpy array (SI units), ``summary``
    is the dict written to ``summary.json``.
    """

    config: Config
    engine: str
    series: dict[str, np.ndarray]
    summary: dict[str, Any]
    extra: dict[str, Any] = field(default_factory=dict)

    def __getitem__(self, column: str) -> np.ndarray:
        return self.series[column]

    @property
    def rammed(self) -> bool:
        return bool(self.summary["rammed"])

    def write(self, out: str | Path, *, every: int = 1, plot: bool = True) -> Path:
        """Write timeseries.csv, summary.json and ram.png into ``out``.

        The files appear complete or not at all; ``out`` is created only once
        everything is ready to be written.
        """
        from .plots import plot_ram  # matplotlib only when asked for

        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        write_atomic(out / "timeseries.csv", timeseries_csv(self.series, every))
        write_atomic(out / "summary.json", json.dumps(_jsonable(self.summary), indent=2) + "\n")
        if plot:
            png = plot_ram(self)
            write_atomic(out / "ram.png", png)
        return out


def timeseries_csv(series: dict[str, np.ndarray], every: int = 1) -> str:
    names = list(series)
    data = np.column_stack([np.asarray(series[n], dtype=float)[::every] for n in names])
    header = ",".join(names)
    lines = [header]
    lines.extend(",".join(f"{v:.9g}" for v in row) for row in data)
    return "\n".join(lines) + "\n"


def write_atomic(path: Path, content: str | bytes) -> None:
    """Write via a temporary file in the same folder and rename it into place."""
    path = Path(path)
    mode = "wb" if isinstance(content, bytes) else "w"
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, mode, **({} if mode == "wb" else {"encoding": "utf-8"})) as fh:
            fh.write(content)
        os.chmod(tmp, 0o666 & ~_UMASK)
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise


def _jsonable(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {k: _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, (np.floating, float)):
        x = float(obj)
        return x if math.isfinite(x) else None
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.bool_):
        return bool(obj)
    return obj


def make_result(config: Config, engine: str, series: dict[str, np.ndarray], *,
                rammed: bool, t_ram: float | None, v_shell_end: float | None,
                v_rammer_end: float | None, t_engage: float | None, reason: str,
                cavitation: bool, t_end: float, extra: dict[str, Any] | None = None,
                ) -> TrialResult:
    """Assemble the summary from an engine's series and events.

    ``t_ram`` and the end velocities come from the engine (each locates the
    end position its own way); the peak and steady figures are computed here
    from the series, over ``[0, t_ram]`` (or the whole run if not rammed).
    """
    for name in COLUMNS:
        if name not in series:
            raise KeyError(f"engine {engine} did not produce column {name}")
    t = series["t"]
    t_stop = t_ram if (rammed and t_ram is not None) else t_end
    window = t <= t_stop + 1e-12
    steady = window & (t >= (1.0 - STEADY_FRACTION) * t_stop)
    if not np.any(steady):
        steady = window

    def peak(col: str) -> float:
        return float(np.max(series[col][window]))

    def mean(col: str) -> float:
        return float(np.mean(series[col][steady]))

    summary: dict[str, Any] = {
        "engine": engine,
        "motor": config["motor"],
        "rammed": bool(rammed),
        "reason": reason,
        "verdict": verdict(v_shell_end, rammed),
        "t_ram": float(t_ram) if (rammed and t_ram is not None) else None,
        "v_shell_end": None if v_shell_end is None else float(v_shell_end),
        "v_rammer_end": None if v_rammer_end is None else float(v_rammer_end),
        "t_engage": None if t_engage is None else float(t_engage),
        "p1_max": peak("p1"),
        "p2_max": peak("p2"),
        "p1_mean_steady": mean("p1"),
        "p2_mean_steady": mean("p2"),
        "q_supply_mean": mean("q_supply"),
        "v_shell_max": peak("v_shell"),
        "cavitation": bool(cavitation),
        "t_end": float(t_end),
        "steps": int(len(t)),
        "config": config.to_dict(),
    }
    return TrialResult(config, engine, series, summary, extra or {})
