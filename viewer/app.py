"""The viewer: a viser server with the device, the inputs, Ram, playback and plots.

Threads:

- viser's own: the web server, and a pool that runs the GUI callbacks;
- the **ram worker**, one per Ram click: runs ``rammer_mj.run_trial`` so the
  page never waits on the simulation; its progress drives the progress bar;
- the **playback loop**: at ``fps`` it advances the playback clock, poses the
  moving bodies (one ``server.atomic()`` block a frame), and now and then
  moves the scrubber, the clock readout and the plots' "now" marker.

All state lives on the server and the GUI is shared, so every open tab shows
the same run and the same playback.
"""

from __future__ import annotations

import contextlib
import html
import io
import math
import sys
import threading
import time
import traceback
from dataclasses import dataclass, field
from typing import Any

import mujoco
import numpy as np
import viser

import rammer_mj
from rammer_mj import Config, ConfigError

from .plots import KINDS, PlotSet, RunCurves, empty_data, scales_config, series_config
from .scene import DeviceScene, camera_framing

__all__ = ["FIELDS", "ADVANCED_FIELDS", "Field", "Run", "ViewerApp", "verdict_colour"]


@dataclass(frozen=True)
class Field:
    """A GUI number in people's units for one configuration key (SI = value × factor)."""

    name: str
    label: str
    key: str
    factor: float
    step: float
    hint: str

    def to_people(self, si: float) -> float:
        return float(f"{si / self.factor:.10g}")

    def to_si(self, value: float) -> float:
        return float(f"{float(value) * self.factor:.12g}")


FIELDS = (
    Field("elevation", "Elevation (°)", "mechanics.elevation_deg", 1.0, 0.5,
          "elevation j of the cradle and tray, −5…75°"),
    Field("friction", "Tray friction (–)", "mechanics.tray_friction", 1.0, 0.01,
          "shell–tray friction coefficient f (assumed 0.15)"),
    Field("stiffness", "Linkage stiffness (kN/m)", "mechanics.linkage_stiffness", 1e3, 10.0,
          "k_RAM of the flexible linkage (assumed 200 kN/m)"),
    Field("clearance", "Clearance (mm)", "mechanics.clearance", 1e-3, 0.5,
          "δx between the rammer head and the shell base (paper: 20 mm)"),
    Field("pressure", "Source pressure (MPa)", "source.pressure_mean", 1e6, 0.05,
          "mean source pressure p_mean (paper: 3.9 MPa)"),
)
ADVANCED_FIELDS = (
    Field("timestep", "Time step (ms)", "solver.timestep", 1e-3, 0.01,
          "Δt of the simulation (paper: 0.1 ms); eq. 16 bounds it"),
    Field("duration", "Longest trial (s)", "solver.duration", 1.0, 0.5,
          "t_max: a trial that has not rammed by then is 'not rammed'"),
)

VERDICT_COLOURS = {"within": "#2f9e44", "below": "#e67700", "above": "#c92a2a",
                   "not rammed": "#c92a2a"}
_TABLE1 = rammer_mj.TABLE1_SEPARATE_PROJECTILE
EMPTY_RANGES = {"velocity": (-0.15, 3.15), "pressure": (-0.2, 4.2)}   # before the first ram


def verdict_colour(verdict: str) -> str:
    return VERDICT_COLOURS.get(verdict, "#495057")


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
    dt: float = field(init=False)

    def __post_init__(self) -> None:
        self.dt = float(self.config["solver.timestep"])

    @property
    def summary(self) -> dict[str, Any]:
        return self.result.summary

    def index(self, t: float) -> int:
        """The recorded step nearest to playback time ``t``."""
        k = int(round(float(t) / self.dt))
        return min(max(k, 0), len(self.t) - 1)


@dataclass
class Stats:
    """Counters for the benchmark and the tests."""

    frames: int = 0                       # pose updates sent
    render_seconds: float = 0.0           # server time spent sending them (and GUI, plots)
    click_time: float | None = None       # perf_counter() when Ram was accepted
    run_ready_time: float | None = None   # the trial's result is in the scene
    first_frame_time: float | None = None  # the first played frame of the newest run
    rams: int = 0


def _fmt(x: float | None, fmt: str, unit: str = "") -> str:
    if x is None:
        return "—"
    return f"{x:{fmt}}{(' ' + unit) if unit else ''}"


class ViewerApp:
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
        self.busy = False
        self.error: str | None = None
        self._dirty = False
        self._scene_run: Run | None = None     # the run whose model the scene shows
        self._last_tick = time.perf_counter()
        self._last_gui = 0.0
        self._last_plot = 0.0
        self._first_pending = False
        self._worker: threading.Thread | None = None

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
        self.scene.mark_end_position(self.base_config["mechanics.ram_length"])
        self.camera_position, self.camera_look_at = camera_framing(model, aspect=0.8)
        cam = server.initial_camera
        cam.fov = np.radians(45.0)
        cam.position = self.camera_position
        cam.look_at = self.camera_look_at
        cam.up = (0.0, 0.0, 1.0)
        self._build_gui()
        self._loop_thread: threading.Thread | None = None
        if start_loop:
            self._loop_thread = threading.Thread(target=self._loop, name="rammer-view-playback",
                                                 daemon=True)
            self._loop_thread.start()

    # ------------------------------------------------------------------ GUI

    def _build_gui(self) -> None:
        gui = self.server.gui
        cfg = self.base_config
        gui.configure_theme(control_width="large", show_share_button=False,
                            brand_color=(85, 94, 52))
        gui.add_markdown("**Hydraulic rammer, 152 mm SPH Mod. 77** — set the inputs, press "
                         "**Ram**, watch the shell go in.")
        with gui.add_folder("Inputs"):
            self.motor_input = gui.add_dropdown("Motor", ("linear", "rotary"),
                                                initial_value=cfg["motor"],
                                                hint="linear: cylinder and rod; rotary: "
                                                     "motor, pinion and rack")
            self.inputs: dict[str, Any] = {}
            for f in FIELDS:
                self.inputs[f.name] = gui.add_number(f.label, f.to_people(cfg[f.key]),
                                                     step=f.step, hint=f.hint)
            with gui.add_folder("Advanced", expand_by_default=False):
                for f in ADVANCED_FIELDS:
                    self.inputs[f.name] = gui.add_number(f.label, f.to_people(cfg[f.key]),
                                                         step=f.step, hint=f.hint)
        self.ram_button = gui.add_button("Ram", color="green", icon=viser.Icon.PLAYER_TRACK_NEXT,
                                         hint="run the trial with these inputs and play it")
        self.progress = gui.add_progress_bar(0.0, visible=False, animated=True, color="green")
        self.status = gui.add_html(self._status_html("Set the inputs and press Ram."))
        with gui.add_folder("Result"):
            self.readout = gui.add_html(self._readout_html())
        with gui.add_folder("Playback"):
            self.play_button = gui.add_button("Play", icon=viser.Icon.PLAYER_PLAY, disabled=True)
            self.restart_button = gui.add_button("Restart", icon=viser.Icon.PLAYER_SKIP_BACK,
                                                 disabled=True)
            self.speed_input = gui.add_slider(
                "Speed (×)", min=0.05, max=1.0, step=0.05, initial_value=self.speed,
                marks=((0.05, "0.05"), (0.25, "0.25"), (0.5, "0.5"), (1.0, "1")),
                hint="playback speed: 1 = real time")
            self.scrubber = gui.add_slider("Time (s)", min=0.0, max=1.0, step=0.001,
                                           initial_value=0.0, disabled=True,
                                           hint="drag to any moment of the ram")
            self.clock = gui.add_html(self._clock_html())
        # The curves in a panel of their own on the left, the controls on the right:
        # the 3D view between them, covered by neither, everything visible at once.
        # (viser before 1.1 has no panels: the curves are then a folder of the controls.)
        self.plot_panel = None
        if hasattr(gui, "add_panel") and hasattr(gui, "main_panel"):
            gui.main_panel.dock_right()
            gui.main_panel.set_width(370)
            self.plot_panel = gui.add_panel()
            container = self.plot_panel.add_tab("Curves", viser.Icon.CHART_LINE)
        else:
            container = gui.add_folder("Curves")
        with container:
            self.plots = {}
            for kind, (title, _unit, _cols) in KINDS.items():
                self.plots[kind] = gui.add_uplot(
                    empty_data(kind), series_config(kind), title=title,
                    scales=scales_config(1.0, EMPTY_RANGES[kind]),
                    axes=({"label": "t (s)"}, {}), legend={"show": True, "live": False},
                    aspect=1.5)
            self.clear_button = gui.add_button("Clear previous run", icon=viser.Icon.TRASH,
                                               disabled=True, color="gray")
        if self.plot_panel is not None:
            self.plot_panel.dock_left()
            self.plot_panel.set_width(370)
        self.frame_button = gui.add_button("Frame the device", icon=viser.Icon.FOCUS_CENTERED,
                                           color="gray")

        self.ram_button.on_click(lambda ev: self.request_ram(client=ev.client))
        self.play_button.on_click(lambda ev: self.toggle_play())
        self.restart_button.on_click(lambda ev: self.restart())
        self.clear_button.on_click(lambda ev: self.clear_previous())
        self.frame_button.on_click(lambda ev: self.frame_device(ev.client))

        @self.speed_input.on_update
        def _(ev) -> None:
            with self._lock:
                self.speed = float(self.speed_input.value)

        @self.scrubber.on_update
        def _(ev) -> None:
            if ev.client is None:
                return  # the playback loop moved it
            self.seek(float(self.scrubber.value))

        for handle in (self.motor_input, *self.inputs.values()):
            handle.on_update(self._on_input)

    # ---------------------------------------------------------------- HTML bits

    @staticmethod
    def _status_html(text: str, kind: str = "info") -> str:
        colour = {"info": "#495057", "error": "#c92a2a", "busy": "#1864ab",
                  "ok": "#2b8a3e", "warn": "#d9480f"}[kind]
        icon = {"info": "", "error": "⚠ ", "busy": "⏳ ", "ok": "", "warn": ""}[kind]
        return (f'<div id="rammer-status" data-kind="{kind}" style="padding:0 0.75em 0.5em;'
                f'font-size:0.85em;color:{colour};overflow-wrap:anywhere">'
                f"{icon}{html.escape(text)}</div>")

    def _readout_html(self) -> str:
        cur, prev = self.current, self.previous
        if cur is None:
            return ('<div id="rammer-readout" style="padding:0 0.75em;font-size:0.85em;'
                    'color:#868e96">No ram yet: press Ram.</div>')

        def cells(run: Run | None, prev_col: bool) -> dict[str, str]:
            if run is None:
                return {}
            s = run.summary
            v = s["verdict"]
            colour = verdict_colour(v)
            style = "opacity:0.7" if prev_col else ""
            word = (f'<span class="verdict" data-verdict="{v}" style="color:{colour};'
                    f'font-weight:700">{html.escape(v)}</span>')
            if not s["rammed"]:
                word += f" ({html.escape(s['reason'])} at {s['t_end']:.3f} s)"
            return {
                "Time to ram": _fmt(s["t_ram"], ".3f", "s"),
                "Shell velocity at end": _fmt(s["v_shell_end"], ".3f", "m/s"),
                "Verdict (Table 1)": word,
                "Mean supply flow": _fmt(s["q_supply_mean"] * 1e3, ".3f", "L/s"),
                "Cavitation": ('<b style="color:#c92a2a">YES</b>' if s["cavitation"] else "no"),
                "p1 / p2 peak": f"{s['p1_max'] / 1e6:.2f} / {s['p2_max'] / 1e6:.2f} MPa",
                "_style": style,
            }

        c, p = cells(cur, False), cells(prev, True)
        th = "text-align:left;font-weight:600;padding:1px 6px 1px 0"
        head = (f'<tr><th style="{th}"></th><th style="{th}">this run<br>'
                f'<span style="font-weight:400">{html.escape(cur.label)}</span></th>')
        if prev is not None:
            head += (f'<th style="{th};opacity:0.7">previous<br><span style="font-weight:400">'
                     f"{html.escape(prev.label)}</span></th>")
        head += "</tr>"
        rows = []
        for name in ("Time to ram", "Shell velocity at end", "Verdict (Table 1)",
                     "Mean supply flow", "Cavitation", "p1 / p2 peak"):
            row = (f'<tr><td style="padding:1px 6px 1px 0;color:#868e96">{name}</td>'
                   f'<td data-field="{name}" style="padding:1px 6px 1px 0">{c[name]}</td>')
            if prev is not None:
                row += f'<td style="padding:1px 0;{p["_style"]}">{p[name]}</td>'
            rows.append(row + "</tr>")
        lo, hi = _TABLE1
        note = (f'<div style="color:#868e96;margin-top:2px">Table 1, separate-loading projectile:'
                f" above {lo:g} m/s, at most {hi:g} m/s.</div>")
        return (f'<div id="rammer-readout" data-verdict="{cur.summary["verdict"]}" '
                f'style="padding:0 0.75em;font-size:0.85em"><table style="border-collapse:'
                f'collapse">{head}{"".join(rows)}</table>{note}</div>')

    def _clock_html(self) -> str:
        run = self.current
        if run is None:
            text = "t = 0.000 s"
        else:
            k = run.index(self.t)
            s = run.result.series
            text = (f"t = {self.t:.3f} s of {run.t_end:.3f} s · shell {s['x_shell'][k]:.3f} m, "
                    f"{s['v_shell'][k]:.2f} m/s · rammer {s['x_rammer'][k]:.3f} m")
        return (f'<div id="rammer-clock" style="padding:0 0.75em 0.5em;font-size:0.8em;'
                f'font-variant-numeric:tabular-nums;color:#495057">{text}</div>')

    def _set_status(self, text: str, kind: str = "info") -> None:
        self.error = text if kind == "error" else None
        self.status.content = self._status_html(text, kind)

    # ------------------------------------------------------------- inputs

    def config_from_gui(self) -> Config:
        """The configuration the GUI shows (raises ConfigError with the CLI's message)."""
        values: dict[str, Any] = {"motor": str(self.motor_input.value)}
        for f in (*FIELDS, *ADVANCED_FIELDS):
            values[f.key] = f.to_si(self.inputs[f.name].value)
        return self.base_config.replace(values)

    def _validated(self) -> Config:
        cfg = self.config_from_gui()
        rammer_mj.check_timestep(cfg)
        return cfg

    def _on_input(self, event) -> None:
        if event.client is None:
            return  # set by the program (set_input calls apply_inputs itself)
        self.apply_inputs()

    def apply_inputs(self) -> Config | None:
        """Check the GUI's inputs; show the device at the new configuration, or the error.

        The message is the CLI's own one-liner (``str(ConfigError)``).  Returns the
        configuration, or None if it is refused.
        """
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
            self._update_play_button()
        if not self.busy:
            self._set_status("Changed: press Ram to run it (the plots keep the last run).")
        return cfg

    def set_input(self, name: str, value: Any) -> Config | None:
        """Set one input as a user would (``"motor"`` or a field name) and apply it."""
        handle = self.motor_input if name == "motor" else self.inputs[name]
        handle.value = value
        return self.apply_inputs()

    # ------------------------------------------------------------- ram

    def request_ram(self, client: Any = None) -> threading.Thread | None:
        """Start a ram with the GUI's inputs in a worker thread (None if refused)."""
        try:
            cfg = self._validated()
        except ConfigError as err:
            self._set_status(str(err), "error")
            if client is not None:
                client.add_notification("Ram refused", str(err), color="red",
                                        auto_close_seconds=8.0)
            return None
        with self._lock:
            if self.busy:
                if client is not None:
                    client.add_notification("Busy", "A ram is already running.",
                                            auto_close_seconds=4.0)
                return None
            self.busy = True
            self.stats.click_time = time.perf_counter()
            self.stats.first_frame_time = None
        self.ram_button.disabled = True
        self.ram_button.label = "Ramming…"
        self.progress.value = 0.0
        self.progress.visible = True
        self._set_status(f"Ramming: {self._describe(cfg)}…", "busy")
        worker = threading.Thread(target=self._ram_worker, args=(cfg,), name="rammer-view-ram",
                                  daemon=True)
        self._worker = worker
        worker.start()
        return worker

    def _describe(self, cfg: Config) -> str:
        return f"{cfg['motor']} motor, {cfg['mechanics.elevation_deg']:g}°"

    def _label(self, cfg: Config, other: Config | None) -> str:
        """Short name of a run: motor and elevation, plus what differs from ``other``."""
        parts = [cfg["motor"], f"{cfg['mechanics.elevation_deg']:g}°"]
        if other is not None:
            for f in (*FIELDS[1:], *ADVANCED_FIELDS):
                if cfg[f.key] != other[f.key]:
                    unit = f.label.rsplit("(", 1)[-1].rstrip(")")
                    unit = "" if unit in ("–", "") else f" {unit}"
                    parts.append(f"{f.name} {f.to_people(cfg[f.key]):g}{unit}")
        return ", ".join(parts)

    def _progress(self, t: float, t_max: float) -> None:
        self.progress.value = float(min(max(100.0 * t / t_max, 0.0), 100.0))

    def _ram_worker(self, cfg: Config) -> None:
        try:
            result = rammer_mj.run_trial(cfg, progress=self._progress)
            run = self._make_run(cfg, result)
        except ConfigError as err:
            self._finish_ram(None, str(err))
            return
        except Exception as err:  # noqa: BLE001 - keep serving, say what happened
            traceback.print_exc(file=sys.stderr)
            self._finish_ram(None, f"view: the ram failed ({type(err).__name__}: {err})")
            return
        self._finish_ram(run, None)

    def _make_run(self, cfg: Config, result: Any) -> Run:
        qpos = np.asarray(result.qpos, dtype=float)
        model = result.model
        s = result.summary
        t_end = float(s["t_ram"] if s["rammed"] else s["t_end"])
        label = self._label(cfg, None)
        curves = RunCurves.from_result(result, label)
        return Run(cfg, result, model, qpos, np.asarray(result.series["t"]), t_end, label, curves)

    def _relabel(self) -> None:
        """Name the current and the previous run by what tells them apart."""
        cur, prev = self.current, self.previous
        if cur is not None:
            cur.label = self._label(cur.config, prev.config if prev else None)
            cur.curves.label = cur.label
        if prev is not None:
            prev.label = self._label(prev.config, cur.config if cur else None)
            prev.curves.label = prev.label

    def _finish_ram(self, run: Run | None, error: str | None) -> None:
        try:
            if run is not None:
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
                    self._scene_run = run
                    self.stats.rams += 1
                    self.stats.run_ready_time = time.perf_counter()
                    self._refresh_plots(full=True)
                    self.scrubber.max = max(math.ceil(run.t_end * 1e3) / 1e3, 1e-3)
                    self.scrubber.disabled = False
                    self.readout.content = self._readout_html()
                    self.clear_button.disabled = self.previous is None
                    self._update_play_button()
                s = run.summary
                if s["rammed"]:
                    msg = (f"Rammed in {s['t_ram']:.3f} s at {s['v_shell_end']:.2f} m/s "
                           f"({s['verdict']}); playing at {self.speed:g}×.")
                    self._set_status(msg, "ok")
                    try:   # an input changed to a bad value while the ram ran: say so again
                        self._validated()
                    except ConfigError as err:
                        self._set_status(str(err), "error")
                else:
                    self._set_status(f"Not rammed: {s['reason']} at {s['t_end']:.3f} s.", "warn")
            else:
                self._set_status(error or "view: the ram failed", "error")
        finally:
            self.progress.visible = False
            self.ram_button.label = "Ram"
            self.ram_button.disabled = False
            with self._lock:
                self.busy = False

    # ------------------------------------------------------------- playback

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

    def clear_previous(self) -> None:
        with self._lock:
            self.previous = None
            if self.current is not None:
                self._relabel()
                self._refresh_plots(full=True)
                self.readout.content = self._readout_html()
            self.clear_button.disabled = True

    def frame_device(self, client: Any = None) -> None:
        """Point the camera (of ``client``, or of every tab) at the whole device as shown."""
        if self.scene.model is not None:
            self.camera_position, self.camera_look_at = camera_framing(self.scene.model,
                                                                       aspect=0.8)
        clients = [client] if client is not None else list(self.server.get_clients().values())
        for c in clients:
            with c.atomic():
                c.camera.position = self.camera_position
                c.camera.look_at = self.camera_look_at
                c.camera.up_direction = (0.0, 0.0, 1.0)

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
                self._scene_run = run
            k = run.index(self.t)
            self.scene.set_qpos(run.qpos[k])
            self.stats.frames += 1
            if self._first_pending:
                self._first_pending = False
                self.stats.first_frame_time = now
            final = force or not self.playing
            if final or now - self._last_gui >= 1 / 15:
                self._last_gui = now
                self.scrubber.value = round(self.t, 4)
                self.clock.content = self._clock_html()
            if final or now - self._last_plot >= 1 / 8:
                self._last_plot = now
                self._refresh_plots()
            self.server.flush()
            self.stats.render_seconds += time.perf_counter() - now

    def _tick(self) -> None:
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

    # ------------------------------------------------------------- lifetime

    def wait_idle(self, timeout: float = 30.0) -> bool:
        """Wait for a running ram to finish (tests, benchmark)."""
        worker = self._worker
        if worker is not None:
            worker.join(timeout)
            return not worker.is_alive()
        return True

    def serve_forever(self) -> None:
        while not self._stop.is_set():
            self._stop.wait(0.5)

    def close(self) -> None:
        self._stop.set()
        if self._loop_thread is not None:
            self._loop_thread.join(timeout=2.0)
        try:
            with contextlib.redirect_stdout(io.StringIO()):   # viser's "Server stopped"
                self.server.stop()
        except Exception:  # noqa: BLE001 - stopping twice, or a server already down
            pass
