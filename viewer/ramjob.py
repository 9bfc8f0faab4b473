"""One ram in a worker thread: progress in the shell's own terms, and a Cancel that works.

The trial calls its progress callback every couple of thousand steps with
the simulated time; the callback here raises :class:`Cancelled` when Cancel
was pressed (or the server is stopping), which ends the trial at once and
frees it, so a stop never has to wait for a long ram or leave MuJoCo running
in a thread while the interpreter shuts down (that was the segfault on
Ctrl-C: a daemon thread inside ``mj_step`` at exit).

Progress is shown against the real end of the ram, not as a share of
``solver.duration`` (6 s, where a cycle ends near 3.9 s and its ram near 0.9 s): the
trial is run through :class:`rammer_mj.Simulation`, whose live MuJoCo state
the callback reads — the shell's travel toward the end position while
ramming, then, in a cycle (MODEL.md §7), the rammer's way back to its stop.
The bar (``Progress.overall``) runs once over the whole trial: a ram fills it;
in a cycle the ram fills the first half, the return stroke the second.
``run_trial(cfg)`` is exactly ``Simulation(cfg).run()`` for the MuJoCo
engine; if a Simulation without that state ever turns up, the job falls back
to ``run_trial`` and shows the simulated time only.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import rammer_mj
from rammer_mj import Config

__all__ = ["Cancelled", "Progress", "RamJob"]


class Cancelled(Exception):
    """Raised inside the trial (from its progress callback) to stop it."""


@dataclass(frozen=True)
class Progress:
    t: float                      # simulated time, s
    t_max: float                  # solver.duration, s
    phase: str                    # "starting", "ramming", "seating", "returning"
    fraction: float | None        # of the phase, 0…1 (None: unknown)
    detail: str                   # the phase in words, people's units
    wall: float                   # s since the job started
    overall: float | None = None  # of the whole trial, 0…1, for the progress bar


    def text(self) -> str:
        return f"simulated {self.t:.2f} s · {self.detail}"


class _Probe:
    """Reads the shell's and the rammer's positions from a running Simulation."""

    def __init__(self, sim: Any, cfg: Config):
        m = sim.model
        self.data = sim.data
        self.i_shell = int(m.jnt_qposadr[m.joint("shell_slide").id])
        self.i_rammer = int(m.jnt_qposadr[m.joint("rammer_slide").id])
        self.L = float(cfg["mechanics.ram_length"])
        try:
            self.cycle = cfg["control.mode"] == "cycle"
        except Exception:  # noqa: BLE001 - a configuration from before the cycle keys
            self.cycle = False
        self.peak_r = 0.0
        self.rammed = False

    def __call__(self) -> tuple[str, float | None, str]:
        q = self.data.qpos
        xs, xr = float(q[self.i_shell]), float(q[self.i_rammer])
        self.peak_r = max(self.peak_r, xr)
        if xs >= self.L:
            self.rammed = True
        if not self.rammed:
            frac = min(max(xs / self.L, 0.0), 1.0)
            return "ramming", frac, f"ramming: shell at {xs:.2f} of {self.L:.2f} m"
        if self.cycle and self.peak_r > 0 and xr < self.peak_r - 5e-3:
            frac = min(max(1.0 - xr / self.peak_r, 0.0), 1.0)
            return "returning", frac, f"returning: rammer {xr:.2f} m from its back stop"
        return "seating", None, f"shell seating at {xs:.3f} m"


def _overall(phase: str, frac: float | None, cycle: bool) -> float | None:
    """The share of the whole trial done: the ram's; in a cycle, half ram and half return."""
    if frac is None:
        return 0.5 if cycle and phase == "seating" else None
    if not cycle:
        return frac
    return 0.5 * frac if phase == "ramming" else 0.5 + 0.5 * frac


class RamJob:
    """A trial of ``cfg`` in a thread; ``on_progress(Progress)`` and ``on_done(job)``."""

    def __init__(self, cfg: Config, *, on_progress: Callable[[Progress], None] | None = None,
                 on_done: Callable[[RamJob], None] | None = None, report_every: float = 0.1):
        self.config = cfg
        self.on_progress = on_progress
        self.on_done = on_done
        self.report_every = report_every
        self.result: Any = None
        self.error: BaseException | None = None
        self.cancelled = False
        self.progress = Progress(0.0, float(cfg["solver.duration"]), "starting", 0.0,
                                 "starting", 0.0)
        self._cancel = threading.Event()
        self._started = 0.0
        self._last_report = -1.0
        self._probe: _Probe | None = None
        self.thread = threading.Thread(target=self._run, name="rammer-view-ram", daemon=True)

    def start(self) -> RamJob:
        self._started = time.perf_counter()
        self.thread.start()
        return self

    def cancel(self) -> None:
        """Stop the trial at its next progress report (a few thousand steps at most)."""
        self._cancel.set()

    @property
    def running(self) -> bool:
        return self.thread.is_alive()

    def join(self, timeout: float | None = None) -> bool:
        if self.thread.ident is not None:
            self.thread.join(timeout)
        return not self.thread.is_alive()

    # -- inside the worker

    def _report(self, t: float, t_max: float) -> None:
        if self._cancel.is_set():
            raise Cancelled
        phase, frac, detail = self._probe() if self._probe is not None else \
            ("ramming", None, f"of at most {t_max:g} s")
        now = time.perf_counter()
        cycle = self._probe is not None and self._probe.cycle
        overall = _overall(phase, frac, cycle)
        self.progress = Progress(float(t), float(t_max), phase, frac, detail, now - self._started,
                                 overall)
        if self.on_progress is not None and now - self._last_report >= self.report_every:
            self._last_report = now
            try:
                self.on_progress(self.progress)
            except Exception:  # noqa: BLE001 - a display hiccup must not end the trial
                pass

    def _run(self) -> None:
        try:
            runner = None
            try:
                sim = rammer_mj.Simulation(self.config)
                self._probe = _Probe(sim, self.config)
                runner = sim.run
            except (AttributeError, KeyError, TypeError):   # not the Simulation this expects
                self._probe = None
            if self._cancel.is_set():
                raise Cancelled
            if runner is not None:
                self.result = runner(progress=self._report)
            else:
                self.result = rammer_mj.run_trial(self.config, progress=self._report)
        except Cancelled:
            self.cancelled = True
        except Exception as err:  # noqa: BLE001 - reported by the app, in words
            self.error = err
        finally:
            self._probe = None
            if self.on_done is not None:
                self.on_done(self)
