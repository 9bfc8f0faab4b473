"""Playback of the current run: the clock, the poses, the scrubber and the plots' marker.

A mixin of :class:`viewer.app.ViewerApp`, kept apart because it is one idea:
advancing a playback clock at ``speed`` × real time and sending, per frame,
the poses of the moving bodies (one ``server.atomic()`` block), with the
scrubber, the clock and the plots refreshed at lower rates.  It uses the
app's ``server``, ``scene``, ``current``/``previous`` runs, ``t``,
``playing``, ``speed``, the GUI handles and ``_lock``.
"""

from __future__ import annotations

import sys
import time
import traceback

import viser

from .plots import PlotSet, key_html
from .readout import clock_html

__all__ = ["Playback"]


class Playback:
    """Play, pause, restart, seek and the frame loop (see the module docstring)."""

    def _before_tick(self) -> None:  # the app applies typed inputs here
        pass

    def _update_play_button(self) -> None:
        has = self.current is not None
        self.play_button.disabled = not has
        self.restart_button.disabled = not has
        if self.playing:
            self.play_button.label = "Pause"
            self.play_button.icon = viser.Icon.PLAYER_PAUSE
        else:
            self.play_button.label = "Play"
            self.play_button.icon = viser.Icon.PLAYER_PLAY

    def toggle_play(self) -> None:
        with self._lock:
            run = self.current
            if run is None:
                return
            if not self.playing and self.t >= run.t_end - 1e-9:
                self.t = 0.0
            self.playing = not self.playing
            self._last_tick = time.perf_counter()
            self._dirty = True
            self._update_play_button()

    def restart(self) -> None:
        with self._lock:
            if self.current is None:
                return
            self.t = 0.0
            self.playing = True
            self._last_tick = time.perf_counter()
            self._dirty = True
            self._update_play_button()

    def seek(self, t: float) -> None:
        """Show playback time ``t`` (s) and pause there."""
        with self._lock:
            run = self.current
            if run is None:
                return
            self.t = float(min(max(t, 0.0), run.t_end))
            if self.playing:
                self.playing = False
                self._update_play_button()
            self._dirty = True
            self.render(force=True)

    def set_speed(self, speed: float) -> None:
        self.speed_input.value = float(speed)   # calls the update callback

    def _mark(self, cfg) -> None:  # the app marks the end position and the cone
        pass

    def _show_band(self, run, k: int) -> None:
        """The band's depth in the cone and its force at sample ``k``, in the 3D view."""
        s = run.result.series
        if "force_band" not in s:
            self.cone.update(None, None)
            return
        depth = float(s["x_shell"][k]) - float(run.config["mechanics.ram_length"])
        self.cone.update(depth, float(s["force_band"][k]))

    def _refresh_plots(self, full: bool = False) -> None:
        run = self.current
        if run is None:
            return
        if full or self.plotset is None or self.plotset.current is not run.curves:
            self.plotset = PlotSet(run.curves, self.previous.curves if self.previous else None)
            with self.server.atomic():
                for kind, handle in self.plots.items():
                    handle.series = self.plotset.series(kind)
                    handle.title = self.plotset.title(kind)
                    handle.scales = self.plotset.scales(kind)
                    handle.data = self.plotset.data(kind, self.t)
                for kind, handle in self.keys.items():
                    handle.content = key_html(kind, self.plotset)
            return
        with self.server.atomic():
            for kind, handle in self.plots.items():
                handle.data = self.plotset.data(kind, self.t)

    def render(self, force: bool = False) -> None:
        """Send the frame for the current playback time (pose; GUI and plots when due)."""
        now = time.perf_counter()
        with self._lock:
            run = self.current
            if run is None:
                return
            if self._scene_run is not run:
                self.scene.show(run.model)
                self._mark(run.config)
                self._scene_run = run
            k = run.index(self.t)
            self.scene.set_qpos(run.qpos[k])
            self._show_band(run, k)
            self.stats.frames += 1
            if self._first_pending:
                self._first_pending = False
                self.stats.first_frame_time = now
            final = force or not self.playing
            if final or now - self._last_gui >= 1 / 15:
                self._last_gui = now
                self.scrubber.value = round(self.t, 4)
                self.clock.content = clock_html(run, self.t)
            if final or now - self._last_plot >= 1 / 8:
                self._last_plot = now
                self._refresh_plots()
            self.server.flush()
            self.stats.render_seconds += time.perf_counter() - now

    def _tick(self) -> None:
        self._before_tick()
        now = time.perf_counter()
        with self._lock:
            run = self.current
            dt_wall = now - self._last_tick
            self._last_tick = now
            if run is None:
                return
            if self.playing:
                self.t = min(self.t + dt_wall * self.speed, run.t_end)
                if self.t >= run.t_end:
                    self.playing = False
                    self._update_play_button()
                self._dirty = True
            if not self._dirty:
                return
            self._dirty = False
            self.render()

    def _loop(self) -> None:
        period = 1.0 / self.fps
        while not self._stop.is_set():
            start = time.perf_counter()
            try:
                self._tick()
            except Exception:  # noqa: BLE001 - a bad frame must not end playback for good
                traceback.print_exc(file=sys.stderr)
            self._stop.wait(max(period - (time.perf_counter() - start), 0.001))

