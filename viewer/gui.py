"""The viewer's controls: the inputs, Ram and Cancel, the result, playback, the charts.

A mixin of :class:`viewer.app.ViewerApp` (its ``server``, ``base_config``,
``guard`` and the handlers it binds), kept apart because it is one idea: the
layout of the page.  The controls are docked on the right, the charts in a
panel of their own on the left, the 3D view between them.  Every element a
browser may change is registered with the message guard (:mod:`viewer.guard`)
with the check its value must pass.
"""

from __future__ import annotations

from typing import Any

import viser

from . import guard
from .cameras import PANEL_WIDTH
from .fields import ADVANCED_FIELDS, CONTROL_FIELDS, FIELDS, MODE_HINT, MODES, Field
from .plots import KINDS, empty_data, key_html, scales_config, series_config
from .readout import clock_html, readout_html, status_html
from .runs import NO_MOMENT

__all__ = ["Controls", "EMPTY_RANGES"]

EMPTY_RANGES = {"velocity": (-0.15, 3.15), "pressure": (-0.2, 4.2), "force": (-0.2, 4.2)}


class Controls:
    """Builds the page (see the module docstring)."""

    def _build_gui(self) -> None:
        gui, cfg, allow = self.server.gui, self.base_config, self.guard.allow
        gui.configure_theme(control_width="large", show_share_button=False,
                            brand_color=(85, 94, 52))
        gui.add_markdown("**Hydraulic rammer, 152 mm SPH Mod. 77** — set the inputs, press "
                         "**Ram**, watch the shell go in.")
        self.inputs: dict[str, Any] = {}
        self._field_of: dict[int, Field] = {}
        with gui.add_folder("Inputs"):
            self.motor_input = allow(gui.add_dropdown(
                "Motor", ("linear", "rotary"), initial_value=cfg["motor"],
                hint="linear: cylinder and rod; rotary: motor, pinion and rack"),
                guard.choice(("linear", "rotary")))
            for f in FIELDS:
                self._add_field(f)
            with gui.add_folder("Cycle", expand_by_default=True):
                self.mode_input = allow(gui.add_dropdown(
                    "Mode", MODES, initial_value=cfg["control.mode"], hint=MODE_HINT),
                    guard.choice(MODES))
                for f in CONTROL_FIELDS:
                    self._add_field(f)
            with gui.add_folder("Advanced", expand_by_default=False):
                for f in ADVANCED_FIELDS:
                    self._add_field(f)
        self.ram_button = allow(gui.add_button(
            "Ram", color="green", icon=viser.Icon.PLAYER_TRACK_NEXT,
            hint="run the trial with these inputs and play it"), guard.button)
        self.cancel_button = allow(gui.add_button(
            "Cancel", color="red", icon=viser.Icon.X, visible=False,
            hint="stop the running ram (any tab can)"), guard.button)
        self.progress = gui.add_progress_bar(0.0, visible=False, animated=True, color="green")
        self.status = gui.add_html(status_html("Set the inputs and press Ram."))
        with gui.add_folder("Result"):
            self.readout = gui.add_html(readout_html(None))
        with gui.add_folder("Playback"):
            self.play_button = allow(gui.add_button("Play", icon=viser.Icon.PLAYER_PLAY,
                                                    disabled=True), guard.button)
            self.restart_button = allow(gui.add_button(
                "Restart", icon=viser.Icon.PLAYER_SKIP_BACK, disabled=True), guard.button)
            self.speed_input = gui.add_slider(
                "Speed (×)", min=0.05, max=1.0, step=0.05, initial_value=self.speed,
                marks=((0.05, "0.05"), (0.25, "0.25"), (0.5, "0.5"), (1.0, "1")),
                hint="playback speed: 1 = real time")
            allow(self.speed_input, guard.number(0.05, 1.0))
            self.scrubber = gui.add_slider("Time (s)", min=0.0, max=1.0, step=0.001,
                                           initial_value=0.0, disabled=True,
                                           hint="drag to any moment of the ram")
            allow(self.scrubber, lambda v: guard.number(0.0, float(self.scrubber.max))(v))
            self.jump_input = gui.add_dropdown(
                "Jump to", (NO_MOMENT,), initial_value=NO_MOMENT, disabled=True,
                hint="show a moment of the run, paused: the end position, the band deepest "
                     "in the cone, the reversal, the cycle's end")
            allow(self.jump_input, lambda v: isinstance(v, str) and v in self.jump_input.options)
            self.clock = gui.add_html(clock_html(None, 0.0))
        # The curves in a panel of their own on the left, the controls on the right:
        # the 3D view between them, covered by neither, everything visible at once.
        gui.main_panel.dock_right()
        gui.main_panel.set_width(PANEL_WIDTH)
        self.plot_panel = gui.add_panel()
        with self.plot_panel.add_tab("Curves", viser.Icon.CHART_LINE):
            self.plots = {}
            self.keys: dict[str, Any] = {}
            for kind, (title, _req, _opt) in KINDS.items():
                self.plots[kind] = gui.add_uplot(
                    empty_data(kind), series_config(kind), title=title,
                    scales=scales_config(1.0, EMPTY_RANGES[kind]),
                    axes=({"label": "t (s)"}, {}), legend={"show": False},
                    aspect=2.1)
                self.keys[kind] = gui.add_html(key_html(kind, None))
            self.keys["events"] = gui.add_html(key_html("events", None))
            self.clear_button = allow(gui.add_button(
                "Clear previous run", icon=viser.Icon.TRASH, disabled=True, color="gray"),
                guard.button)
        self.plot_panel.dock_left()
        self.plot_panel.set_width(PANEL_WIDTH)
        self.frame_button = allow(gui.add_button(
            "Frame the device", icon=viser.Icon.FOCUS_CENTERED, color="gray",
            hint="point this tab's camera at the whole device"), guard.button)
        self.close_up_button = allow(gui.add_button(
            "Close-up of the cone", icon=viser.Icon.ZOOM_IN, color="gray",
            hint="this tab's camera on the driving band and the forcing cone, from the side"),
            guard.button)

        self.ram_button.on_click(lambda ev: self.request_ram(client=ev.client))
        self.cancel_button.on_click(lambda ev: self.cancel_ram())
        self.play_button.on_click(lambda ev: self.toggle_play())
        self.restart_button.on_click(lambda ev: self.restart())
        self.clear_button.on_click(lambda ev: self.clear_previous())
        self.frame_button.on_click(lambda ev: self.frame_device(ev.client))
        self.close_up_button.on_click(lambda ev: self.frame_device(ev.client, "cone"))

        @self.speed_input.on_update
        def _(ev) -> None:
            with self._lock:
                self.speed = float(self.speed_input.value)

        @self.scrubber.on_update
        def _(ev) -> None:
            if ev.client is None:
                return  # the playback loop moved it
            self.seek(float(self.scrubber.value))

        @self.jump_input.on_update
        def _(ev) -> None:
            if ev.client is not None:
                self.jump(str(self.jump_input.value))

        self.motor_input.on_update(self._on_input)
        self.mode_input.on_update(self._on_input)

    def _add_field(self, f: Field) -> None:
        handle = self.guard.allow(
            self.server.gui.add_text(f.label, f.show(self.base_config[f.key]), hint=f.hint),
            guard.text(64))
        self.inputs[f.name] = handle
        self._field_of[id(handle)] = f
        handle.on_update(self._on_input)
