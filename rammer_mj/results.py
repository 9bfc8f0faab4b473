"""A trial's result: the time series, the events, the summary, and writing them.

Both engines (MuJoCo and the reference) produce a :class:`TrialResult` through
:func:`make_result`, so the summary's keys and definitions are one thing.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import tempfile
import uuid
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .config import Config, ConfigError
from .table1 import TABLE1_SEPARATE_PROJECTILE, verdict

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
    "q_supply",    # m³/s, Q_G (linear) or Q_1 (rotary)
)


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

    def write(self, out: str | Path, *, every: int = 1, plot: bool = True) -> Path:
        """Write timeseries.csv, summary.json and ram.png into ``out``.

        Everything is rendered in memory first; then each file is written
        atomically (see :func:`write_files`), so a failure leaves no half file
        and, for a new folder, no folder at all.
        """
        files = {"timeseries.csv": timeseries_csv(self.series, every),
                 "summary.json": json.dumps(_jsonable(self.summary), indent=2) + "\n"}
        if plot:
            from .plots import plot_ram  # matplotlib only when asked for

            files["ram.png"] = plot_ram(self)
        return write_files(out, files)


def check_out_dir(out: str | Path) -> Path:
    """Refuse, before any work, an output folder that cannot be made or written."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ConfigError(f"--out {out}: exists and is not a folder; give a folder path")
    probe = out
    while not probe.exists():
        probe = probe.parent
    if not probe.is_dir():
        raise ConfigError(f"--out {out}: {probe} is not a folder; give a folder path")
    if not os.access(probe, os.W_OK | os.X_OK):
        raise ConfigError(f"--out {out}: cannot write in {probe}; choose another folder")
    return out


def write_files(out: str | Path, files: dict[str, str | bytes]) -> Path:
    """Write rendered files into ``out``: all or, for a new folder, nothing.

    A new folder is filled under a temporary name beside it and renamed into
    place; in an existing folder every file is first written under a temporary
    name, and only when all are written are they renamed over the old ones.
    """
    out = Path(out)
    if out.is_dir():
        for name in files:
            if (out / name).is_dir():
                raise IsADirectoryError(21, "Is a directory", str(out / name))
        staged: list[tuple[Path, Path]] = []
        try:
            for name, content in files.items():
                staged.append((_write_temp(out / name, content), out / name))
            for tmp, final in staged:
                os.replace(tmp, final)
        finally:
            for tmp, _ in staged:
                tmp.unlink(missing_ok=True)
        return out
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(dir=out.parent, prefix=f".{out.name}.", suffix=".tmp"))
    try:
        os.chmod(tmp, 0o777 & ~_umask())
        for name, content in files.items():
            write_atomic(tmp / name, content)
        os.rename(tmp, out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return out


def timeseries_csv(series: dict[str, np.ndarray], every: int = 1) -> str:
    """CSV text of the series, every ``every``-th row and always the last one.

    Numbers as ``%.9g``; a string column (``distributor``) as its words.
    """
    names = list(series)
    n = len(series["t"])
    rows = np.arange(0, n, every)
    if n and rows[-1] != n - 1:
        rows = np.append(rows, n - 1)
    cols = []
    for name in names:
        col = np.asarray(series[name])[rows]
        cols.append(col.tolist() if col.dtype.kind in "USO" else
                    [f"{v:.9g}" for v in col.astype(float)])
    header = ",".join(names)
    lines = [header]
    lines.extend(",".join(row) for row in zip(*cols, strict=True))
    return "\n".join(lines) + "\n"


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _write_temp(path: Path, content: str | bytes) -> Path:
    """Write ``content`` to a fresh temporary file beside ``path``; return its name."""
    data = content.encode("utf-8") if isinstance(content, str) else content
    tmp = path.with_name(f".{path.name}.{os.getpid()}.{uuid.uuid4().hex[:8]}.tmp")
    # os.open applies the umask to 0o666: the file gets the user's usual mode
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return tmp


def write_atomic(path: Path, content: str | bytes) -> None:
    """Write via a temporary file in the same folder and rename it into place."""
    path = Path(path)
    tmp = _write_temp(path, content)
    try:
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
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


def make_result(config: Config, engine: str, series: dict[str, np.ndarray], *,
                rammed: bool, t_ram: float | None, v_shell_end: float | None,
                v_rammer_end: float | None, t_engage: float | None, reason: str,
                cavitation: bool, t_end: float, extra: dict[str, Any] | None = None,
                warnings: tuple[str, ...] | list[str] = (),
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

    warnings = [*warnings, *_plausibility(config, series, window)]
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
        "v_shell_max": peak("v_shell"),
        "cavitation": bool(cavitation),
        "t_end": float(t_end),
        "steps": int(len(t)),
        "warnings": list(warnings),
        "config": config.to_dict(),
    }
    return TrialResult(config, engine, series, summary, extra or {})
