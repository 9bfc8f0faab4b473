"""A finished trial as the viewer keeps it (:class:`Run`), its short name, and the counters.

A run is named by its motor and elevation, plus, beside another run, every box
in which the two differ (in the box's unit), so 0° against 60°, or the
pressure switch against a flick, reads apart at a glance.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

from rammer_mj import Config

from .fields import ALL_FIELDS
from .plots import RunCurves

__all__ = ["NO_MOMENT", "Run", "Stats", "label", "make_run", "moments"]

NO_MOMENT = "—"


@dataclass
class Run:
    """A finished trial, ready to play back."""

    config: Config
    result: Any
    model: mujoco.MjModel
    qpos: np.ndarray
    t: np.ndarray
    t_end: float
    label: str
    curves: RunCurves

    @property
    def summary(self) -> dict[str, Any]:
        return self.result.summary

    @property
    def dt(self) -> float:
        return float(self.config["solver.timestep"])

    def index(self, t: float) -> int:
        """The recorded sample nearest to playback time ``t`` (any recording rate)."""
        k = int(np.searchsorted(self.t, float(t)))
        if k <= 0:
            return 0
        if k >= len(self.t):
            return len(self.t) - 1
        return k if self.t[k] - t < t - self.t[k - 1] else k - 1


@dataclass
class Stats:
    """Counters for the benchmark and the tests."""

    frames: int = 0                       # pose updates sent
    render_seconds: float = 0.0           # server time spent sending them (and GUI, plots)
    click_time: float | None = None       # perf_counter() when Ram was accepted
    run_ready_time: float | None = None   # the trial's result is in the scene
    first_frame_time: float | None = None  # the first played frame of the newest run
    rams: int = 0
    cancelled: int = 0
    framings: int = 0


def label(cfg: Config, other: Config | None) -> str:
    """Short name of a run: motor and elevation, plus what differs from ``other``."""
    parts = [cfg["motor"], f"{cfg['mechanics.elevation_deg']:g}°"]
    if other is not None:
        if cfg["control.mode"] != other["control.mode"]:
            parts.append("ram only" if cfg["control.mode"] == "ram" else "cycle")
        for f in ALL_FIELDS[1:]:
            if cfg[f.key] != other[f.key]:
                unit = f" {f.unit}" if f.unit else ""
                if f.none and cfg[f.key] is None:
                    parts.append(f.none)
                else:
                    parts.append(f"{f.name} {f.show(cfg[f.key])}{unit}")
    return ", ".join(parts)


def make_run(cfg: Config, result: Any) -> Run:
    qpos = np.asarray(result.qpos, dtype=float)
    name = label(cfg, None)
    curves = RunCurves.from_result(result, name)
    t = np.asarray(result.series["t"], dtype=float)
    return Run(cfg, result, result.model, qpos, t, curves.t_end, name, curves)


def moments(run: Run) -> dict[str, float]:
    """The moments of a run one may want to look at, in time order: name -> t (s)."""
    s = run.summary
    out: dict[str, float] = {"start": 0.0}

    def put(name: str, t: Any) -> None:
        if isinstance(t, (int, float)) and not isinstance(t, bool):
            out[name] = float(min(max(t, 0.0), run.t_end))

    if s.get("rammed"):
        put("end position", s.get("t_ram"))
        series = run.result.series
        if s.get("s_max") and "x_shell" in series:
            # the first sample within 10 µm of the deepest (the shell may creep on by less)
            x = np.asarray(series["x_shell"], dtype=float)
            put("band deepest in the cone", run.t[int(np.argmax(x >= x.max() - 1e-5))])
    put("reversal", s.get("t_reverse"))
    put("cycle end", s.get("cycle_time"))
    out["end of the run"] = float(run.t_end)
    return dict(sorted(out.items(), key=lambda kv: kv[1]))
