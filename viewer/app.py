"""The viewer: a viser server with the device, the inputs, Ram/Cancel, playback and plots.

Threads:

- viser's own: the web server, and a pool that runs the GUI callbacks;
- the **ram worker** (:class:`viewer.ramjob.RamJob`), one per Ram click: runs
  the trial so the page never waits on the simulation, reports its progress
  and stops at once on Cancel;
- the **playback loop**: at ``fps`` it advances the playback clock, poses the
  moving bodies (one ``server.atomic()`` block a frame), now and then moves
  the scrubber, the clock readout and the plots' "now" marker, and applies
  typed inputs once the typing has paused.

All state lives on the server and the GUI is shared, so every open tab shows
the same run, the same playback and the same running ram (with its Cancel).
Each tab's camera is its own: it starts framed to that tab's canvas and
follows the device (another elevation, a resized window) until the user
moves it; "Frame the device" takes it back.
"""

from __future__ import annotations

import contextlib
import gc
import io
import math
import sys
import threading
import time
import traceback
from typing import Any

import viser

import rammer_mj
from rammer_mj import Config, ConfigError

from . import guard
from .cameras import TabCameras
from .cone import ConeView
from .fields import (
    ADVANCED_FIELDS,
    ALL_FIELDS,
    FIELDS,
    Field,
    FieldError,
    check_viewer_limits,
    explain,
)
from .gui import Controls
from .playback import Playback
from .plots import PlotSet
from .ramjob import Progress, RamJob
from .readout import identity, is_suspect, readout_html, status_html, verdict_colour
from .runs import NO_MOMENT, Run, Stats, label, make_run, moments
from .scene import DeviceScene

__all__ = ["ADVANCED_FIELDS", "FIELDS", "Field", "Run", "ViewerApp", "verdict_colour"]

APPLY_DELAY = 0.35         # s of no typing before a typed value is applied


class ViewerApp(Playback, Controls):
    """The viewer on a viser server (``server`` given, or one made on ``host:port``)."""

    def __init__(self, config: Config | None = None, *, host: str = "127.0.0.1",
                 port: int = 8080, server: Any = None, fps: float = 60.0,
                 start_loop: bool = True):
        self.base_config = config if config is not None else rammer_mj.load_config()
        if server is None:
            # viser prints a banner of its own; the command prints the URL it serves.
            with contextlib.redirect_stdout(io.StringIO()):
                server = viser.ViserServer(host=host, port=port, label="rammer-mj",
                                           verbose=False)
        self.server = server
        self.guard = guard.MessageGuard(server)
        self.port = int(server.get_port())
        self.fps = float(fps)
        self.stats = Stats()
        self._lock = threading.RLock()
        self._stop = threading.Event()
        self.current: Run | None = None
        self.previous: Run | None = None
        self.plotset: PlotSet | None = None
        self.t = 0.0
        self.playing = False
        self.speed = 0.25
        self.error: str | None = None
        self.job: RamJob | None = None
        self.cancelled_on_close = False        # close() stopped a running ram (Ctrl-C)
        self._dirty = False
        self._scene_run: Run | None = None     # the run whose model the scene shows
        self._last_tick = time.perf_counter()
        self._last_gui = 0.0
        self._last_plot = 0.0
        self._first_pending = False
        self._apply_due: float | None = None
        self._last_field: Field | None = None

        model = rammer_mj.build_model(self.base_config)
        server.scene.set_up_direction("+z")
        # No image-based lighting: in a browser without a GPU (remote desktops, VMs,
        # headless test runs) viser's environment map drops the frame rate from tens
        # of frames a second to two.  A hemisphere light and viser's default lights
        # shade the parts well enough.
        server.scene.configure_environment_map(None)
        server.scene.add_light_hemisphere("/lights/hemisphere", sky_color=(255, 255, 255),
                                          ground_color=(95, 95, 85), intensity=1.2)
        self.scene = DeviceScene(server, model)
        self.cone = ConeView(server)
        self._mark(self.base_config)
        self.cameras = TabCameras(server, model, self.base_config)
        self._build_gui()
        self._loop_thread: threading.Thread | None = None
        if start_loop:
            self._loop_thread = threading.Thread(target=self._loop, name="rammer-view-playback",
                                                 daemon=True)
            self._loop_thread.start()

    @property
    def busy(self) -> bool:
        return self.job is not None

    def _set_status(self, text: str, kind: str = "info") -> None:
        self.error = text if kind == "error" else None
        self.status.content = status_html(text, kind)

    # ------------------------------------------------------------- inputs

    def config_from_gui(self) -> Config:
        """The configuration the boxes hold (ConfigError, in the box's words, if refused)."""
        values: dict[str, Any] = {}
        motor = str(self.motor_input.value)
        if motor != self.base_config["motor"]:
            values["motor"] = motor
        mode = str(self.mode_input.value)
        if mode != self.base_config["control.mode"]:
            values["control.mode"] = mode
        boxes = list(ALL_FIELDS)
        if self._last_field in boxes:    # the box just typed in speaks first
            boxes.remove(self._last_field)
            boxes.insert(0, self._last_field)
        for f in boxes:
            si = f.parse(self.inputs[f.name].value)
            if si != self.base_config[f.key]:
                values[f.key] = si
        try:
            return self.base_config.replace(values) if values else self.base_config
        except FieldError:
            raise
        except ConfigError as err:
            raise ConfigError(explain(err, self._last_field), err.key) from None

    def _validated(self) -> Config:
        cfg = self.config_from_gui()
        check_viewer_limits(cfg)
        try:
            rammer_mj.check_timestep(cfg)
        except ConfigError as err:
            raise ConfigError(explain(err, self._last_field), err.key) from None
        return cfg

    def _on_input(self, event) -> None:
        if event.client is None:
            return  # set by the program (set_input calls apply_inputs itself)
        self._last_field = self._field_of.get(id(event.target))
        # Typing sends every keystroke: apply once the typing has paused.
        self._apply_due = time.monotonic() + (
            0.0 if event.target in (self.motor_input, self.mode_input) else APPLY_DELAY)

    def apply_inputs(self) -> Config | None:
        """Check the boxes; show the device at the new configuration, or the error.

        Returns the configuration, or None if it is refused.
        """
        self._apply_due = None
        try:
            cfg = self._validated()
        except ConfigError as err:
            self._set_status(str(err), "error")
            return None
        model = rammer_mj.build_model(cfg)
        with self._lock:
            self.playing = False
            self._scene_run = None
            self.scene.show(model)
            self._mark(cfg)
            self._update_play_button()
            self.cameras.set_device(model, cfg)
        if not self.busy:
            self._set_status("Changed: press Ram to run it (the plots keep the last run).")
        return cfg

    def set_input(self, name: str, value: Any) -> Config | None:
        """Type into one box as a user would (``"motor"``, ``"mode"`` or a field name) and
        apply it."""
        if name == "motor":
            self.motor_input.value = value
        elif name == "mode":
            self.mode_input.value = value
        else:
            self.inputs[name].value = str(value)
            self._last_field = next(f for f in ALL_FIELDS if f.name == name)
        return self.apply_inputs()

    def jump(self, moment: str) -> bool:
        """Show a named moment of the current run (:func:`viewer.runs.moments`), paused."""
        run = self.current
        times = moments(run) if run is not None else {}
        if moment in times:
            self.seek(times[moment])
        with self.server.atomic():
            self.jump_input.value = NO_MOMENT
        return moment in times

    def _mark(self, cfg: Config) -> None:
        """The end position's disc and the cone's mark for the scene's model."""
        self.scene.mark_end_position(cfg["mechanics.ram_length"])
        self.cone.sync(self.scene, cfg["mechanics.ram_length"])
        self.cone.update(None, None)

    # ------------------------------------------------------------- ram

    def request_ram(self, client: Any = None) -> RamJob | None:
        """Start a ram with the boxes' values in a worker thread (None if refused)."""
        try:
            cfg = self._validated()
        except ConfigError as err:
            self._set_status(str(err), "error")
            if client is not None:
                client.add_notification("Ram refused", str(err), color="red",
                                        auto_close_seconds=8.0)
            return None
        with self._lock:
            if self.job is not None or self._stop.is_set():
                if client is not None:
                    client.add_notification(
                        "A ram is running", "Wait for it, or press Cancel (any tab can).",
                        auto_close_seconds=4.0)
                return None
            self._apply_due = None
            self.stats.click_time = time.perf_counter()
            self.stats.first_frame_time = None
            job = RamJob(cfg, on_progress=self._on_progress, on_done=self._finish_ram)
            self.job = job
        with self.server.atomic():
            self.ram_button.disabled = True
            self.ram_button.label = "Ramming…"
            self.cancel_button.visible = True
            self.progress.value = 0.0
            self.progress.visible = True
            self._set_status(f"Ramming: {self._describe(cfg)}…", "busy")
        job.start()
        return job

    def cancel_ram(self) -> bool:
        """Stop the running ram (True if one was running)."""
        job = self.job
        if job is None:
            return False
        job.cancel()
        return True

    def _describe(self, cfg: Config) -> str:
        return f"{cfg['motor']} motor, {cfg['mechanics.elevation_deg']:g}°, {identity(cfg)}"

    def _on_progress(self, p: Progress) -> None:
        if self._stop.is_set():
            return
        job = self.job
        cfg = job.config if job is not None else self.base_config
        with self.server.atomic():
            if p.overall is not None:
                self.progress.value = float(min(max(100.0 * p.overall, 0.0), 100.0))
            self._set_status(f"Ramming: {self._describe(cfg)}: {p.text()}", "busy")

    def _relabel(self) -> None:
        """Name the current and the previous run by what tells them apart."""
        cur, prev = self.current, self.previous
        if cur is not None:
            cur.label = label(cur.config, prev.config if prev else None)
            cur.curves.label = cur.label
        if prev is not None:
            prev.label = label(prev.config, cur.config if cur else None)
            prev.curves.label = prev.label

    def _finish_ram(self, job: RamJob) -> None:
        """The worker's last act: show the run, or say why there is none."""
        if self._stop.is_set():
            with self._lock:
                self.job = None
            return
        try:
            if job.cancelled:
                self.stats.cancelled += 1
                self._set_status(f"Cancelled at {job.progress.text()}; the plots keep the "
                                 "last run.", "warn")
            elif job.error is not None:
                err = job.error
                if isinstance(err, ConfigError):
                    self._set_status(explain(err, self._last_field), "error")
                else:
                    traceback.print_exception(type(err), err, err.__traceback__,
                                              file=sys.stderr)
                    self._set_status(f"the ram failed ({type(err).__name__}: {err})", "error")
            else:
                self._show_run(make_run(job.config, job.result))
        except Exception as err:  # noqa: BLE001 - keep serving, say what happened
            traceback.print_exc(file=sys.stderr)
            self._set_status(f"the ram's result could not be shown ({type(err).__name__})",
                             "error")
        finally:
            job.result = None        # the run holds what it needs
            with self.server.atomic():
                self.progress.visible = False
                self.cancel_button.visible = False
                self.ram_button.label = "Ram"
                self.ram_button.disabled = False
            with self._lock:
                self.job = None

    def _show_run(self, run: Run) -> None:
        with self._lock:
            if self.current is not None:
                self.previous = self.current
            self.current = run
            self._relabel()
            self.t = 0.0
            self.playing = True
            self._first_pending = True
            self._dirty = True
            self._last_tick = time.perf_counter()
            self.scene.show(run.model, run.qpos[0])
            self._mark(run.config)
            self._scene_run = run
            self.cameras.set_device(run.model, run.config)
            self.stats.rams += 1
            self.stats.run_ready_time = time.perf_counter()
            self._refresh_plots(full=True)
            self.scrubber.max = max(math.ceil(run.t_end * 1e3) / 1e3, 1e-3)
            self.scrubber.disabled = False
            self.jump_input.options = (NO_MOMENT, *moments(run))
            self.jump_input.value = NO_MOMENT
            self.jump_input.disabled = False
            self.readout.content = readout_html(self.current, self.previous)
            self.clear_button.disabled = self.previous is None
            self._update_play_button()
        s = run.summary
        who = identity(run.config)
        if s.get("rammed"):
            msg = (f"Rammed in {s['t_ram']:.3f} s at {s['v_shell_end']:.2f} m/s "
                   f"({s.get('verdict')}); playing at {self.speed:g}×. {who}.")
            if s.get("outcome"):
                msg = f"{str(s['outcome']).capitalize()}. " + msg
            clean = s.get("verdict") == "within" and s.get("outcome") in (None, "seated")
            if is_suspect(s):
                msg = "SUSPECT (warnings, see the result). " + msg
            self._set_status(msg, "ok" if clean and not is_suspect(s) else "warn")
            try:   # a box changed to a bad value while the ram ran: say so again
                self._validated()
            except ConfigError as err:
                self._set_status(str(err), "error")
        else:
            self._set_status(f"Not rammed: {s.get('reason')} at {s.get('t_end', 0.0):.3f} s. "
                             f"{who}.", "warn")

    # ------------------------------------------------------------- camera

    def frame_device(self, client: Any = None, target: str = "device") -> None:
        """Point the camera of ``client`` (or of every tab) at the whole device (``target``
        "device") or at the band and the cone ("cone"), and follow it."""
        clients = [client] if client is not None else list(self.server.get_clients().values())
        for c in clients:
            self.cameras.frame(c, target)

    def _before_tick(self) -> None:
        """Apply typed values once the typing has paused (called by the playback loop)."""
        due = self._apply_due
        if due is not None and time.monotonic() >= due:
            self.apply_inputs()

    def clear_previous(self) -> None:
        with self._lock:
            self.previous = None
            if self.current is not None:
                self._relabel()
                self._refresh_plots(full=True)
                self.readout.content = readout_html(self.current, None)
            self.clear_button.disabled = True

    # ------------------------------------------------------------- lifetime

    def wait_idle(self, timeout: float = 30.0) -> bool:
        """Wait for a running ram to finish (tests, benchmark)."""
        job = self.job
        if job is not None and not job.join(timeout):
            return False
        end = time.monotonic() + timeout
        while self.job is not None and time.monotonic() < end:   # its on_done is finishing
            time.sleep(0.005)
        return self.job is None

    def serve_forever(self) -> None:
        while not self._stop.is_set():
            self._stop.wait(0.5)

    def close(self, timeout: float = 10.0) -> bool:
        """Stop in order: the ram, the playback, the server, then MuJoCo's objects.

        Returns False if a ram did not stop within ``timeout`` (the caller should
        then leave without running the interpreter's teardown under it).
        """
        self._stop.set()
        stopped = True
        job = self.job
        if job is not None:
            job.cancel()
            stopped = job.join(timeout)
            self.cancelled_on_close = job.cancelled
        if self._loop_thread is not None:
            self._loop_thread.join(timeout=2.0)
        try:
            with contextlib.redirect_stdout(io.StringIO()):   # viser's "Server stopped"
                self.server.stop()
        except Exception:  # noqa: BLE001 - stopping twice, or a server already down
            pass
        if stopped:
            with self._lock:
                self.job = None
                self.current = self.previous = self._scene_run = None
                self.plotset = None
                self.cone.release()
                self.scene.release()
            gc.collect()
        return stopped
