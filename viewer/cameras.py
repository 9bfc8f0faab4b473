"""Each tab's camera: framed to that tab's canvas at the start, following the device after.

The canvas a tab has is what its window leaves between the docked panels, and
only the tab knows it: it reports the size with every camera message.  So the
framing is per tab (:func:`viewer.framing.frame` for that aspect), done when
the tab connects, again when its canvas changes shape (a resized window, a
panel collapsed) and when the device changes (another elevation or motor) —
as long as the camera is still where the framing put it.  Once the user
orbits or zooms, the camera is theirs; "Frame the device" hands it back to
the framing.
"""

from __future__ import annotations

import math
import sys
import threading
import time
from dataclasses import dataclass, field
from typing import Any

import mujoco
import numpy as np

from rammer_mj import Config

from . import framing
from .cone import close_up_points
from .scene import visible_geoms

__all__ = ["DEFAULT_ASPECT", "TabCameras", "device_points"]

PANEL_WIDTH = 340          # px, each of the two docked panels
DEFAULT_ASPECT = (1400 - 2 * PANEL_WIDTH) / 900   # the canvas a 1400×900 window leaves
_GRACE = 1.0               # s after a framing in which any report counts as the old pose
_HISTORY = 4               # poses set on a tab that its late camera reports may still show
# The close-up on the band and the cone: from the side, a little from above, so the
# band's travel along the bore is across the picture.
CLOSE_UP_VIEW = {"azimuth_deg": -92.0, "elevation_deg": 6.0, "margin": 0.04}
TARGETS = ("device", "cone")


def device_points(model: mujoco.MjModel, cfg: Config) -> np.ndarray:
    """The device's corners at rest and with the shell at the end position."""
    q_end = model.qpos0.copy()
    try:
        q_end[model.jnt_qposadr[model.joint("shell_slide").id]] = cfg["mechanics.ram_length"]
        q_end[model.jnt_qposadr[model.joint("rammer_slide").id]] = (
            cfg["mechanics.ram_length"] + cfg["mechanics.clearance"])
    except KeyError:
        q_end = model.qpos0
    return framing.device_points(model, visible_geoms(model), [model.qpos0, q_end])


@dataclass
class _Framed:
    position: np.ndarray
    look_at: np.ndarray
    aspect: float
    when: float = field(default_factory=time.monotonic)
    earlier: list[tuple[np.ndarray, np.ndarray]] = field(default_factory=list)
    strikes: int = 0         # reports in a row of a pose the framing did not set

    def ours(self, pos: np.ndarray, look: np.ndarray) -> bool:
        """Whether a reported pose is one the framing set (now or a moment ago)."""
        tol = 1e-3 * max(float(np.linalg.norm(self.look_at - self.position)), 1.0)
        return any(np.linalg.norm(pos - p) <= tol and np.linalg.norm(look - q) <= tol
                   for p, q in [(self.position, self.look_at), *self.earlier])


class TabCameras:
    """The framing of every tab of ``server`` on the device given by :meth:`set_device`."""

    def __init__(self, server: Any, model: mujoco.MjModel, cfg: Config):
        self.server = server
        self.framings = 0
        self._lock = threading.Lock()
        self._framed: dict[int, _Framed] = {}
        self._target: dict[int, str] = {}
        self.points = device_points(model, cfg)
        self.cone_points = close_up_points(model, cfg["mechanics.ram_length"])
        self.default = framing.frame(self.points, DEFAULT_ASPECT)
        cam = server.initial_camera           # what a tab shows before it reports its canvas
        cam.fov = math.radians(framing.FOV_DEG)
        cam.position, cam.look_at = self.default
        self._initial = tuple(np.array(v, float) for v in self.default)
        cam.up = (0.0, 0.0, 1.0)
        server.on_client_connect(self._on_connect)
        server.on_client_disconnect(self._on_disconnect)

    def _on_disconnect(self, client: Any) -> None:
        self._framed.pop(client.client_id, None)
        self._target.pop(client.client_id, None)

    def target(self, client: Any) -> str:
        """What this tab's camera frames: "device" (the whole of it) or "cone" (close-up)."""
        return self._target.get(client.client_id, "device")

    def following(self, client: Any) -> bool:
        """Whether this tab's camera still follows the device (the user has not moved it)."""
        return client.client_id in self._framed

    def set_device(self, model: mujoco.MjModel, cfg: Config) -> None:
        """The device changed: reframe the tabs that follow it."""
        self.points = device_points(model, cfg)
        self.cone_points = close_up_points(model, cfg["mechanics.ram_length"])
        self.default = framing.frame(self.points, DEFAULT_ASPECT)
        clients = self.server.get_clients()
        for cid in list(self._framed):
            client = clients.get(cid)
            if client is not None:
                self.frame(client)

    def frame(self, client: Any, target: str | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Point ``client``'s camera at ``target`` in its canvas (default: the tab's last
        target, at first the whole device), and follow it."""
        if target is not None:
            if target not in TARGETS:
                raise ValueError(f"target {target!r}: one of {TARGETS}")
            self._target[client.client_id] = target
        aspect = aspect_of(client)
        if self.target(client) == "cone" and self.cone_points is not None:
            pos, look = framing.frame(self.cone_points, aspect, **CLOSE_UP_VIEW)
        else:
            pos, look = framing.frame(self.points, aspect)
        with self._lock:
            before = self._framed.get(client.client_id)
            # The tab may still report poses it had before this one reached it: the
            # ones set earlier, and the initial camera it started from.
            earlier = ([(before.position, before.look_at), *before.earlier] if before
                       else [])[:_HISTORY] + [self._initial]
            self._framed[client.client_id] = _Framed(pos, look, aspect, earlier=earlier)
            self.framings += 1
        with client.atomic():
            client.camera.fov = math.radians(framing.FOV_DEG)
            client.camera.up_direction = (0.0, 0.0, 1.0)
            # In this order: viser moves look_at along with a new position.
            try:
                client.camera.position = pos
            except ValueError:   # the tab reported a non-finite pose: look_at mends it
                pass
            client.camera.look_at = look
        return pos, look

    def _on_connect(self, client: Any) -> None:
        client.camera.on_update(lambda _cam: self._on_camera(client))
        try:
            self.frame(client)
        except (AssertionError, TypeError, ValueError) as err:   # a tab's odd first report
            print(f"rammer-mj view: could not frame a tab ({err})", file=sys.stderr)

    def _on_camera(self, client: Any) -> None:
        try:
            self._follow(client)
        except (AssertionError, TypeError, ValueError) as err:
            print(f"rammer-mj view: could not frame a tab ({err})", file=sys.stderr)

    def _follow(self, client: Any) -> None:
        framed = self._framed.get(client.client_id)
        if framed is None:
            return
        try:
            pos = np.asarray(client.camera.position, float)
            look = np.asarray(client.camera.look_at, float)
            w, h = int(client.camera.image_width), int(client.camera.image_height)
        except (AssertionError, TypeError, ValueError):
            return
        if not (np.all(np.isfinite(pos)) and np.all(np.isfinite(look)) and w > 0 and h > 0):
            return                                       # not a camera a browser can have
        framed.strikes = 0 if framed.ours(pos, look) else framed.strikes + 1
        # An orbit or a zoom sends a stream of new poses; a late echo of a pose in
        # transit is one report.  Three in a row, after the grace time: the user's.
        if framed.strikes >= 3 and time.monotonic() - framed.when > _GRACE:
            self._framed.pop(client.client_id, None)     # the user has the camera now
            return
        if abs(aspect_of(client) - framed.aspect) > 0.01 * framed.aspect:
            self.frame(client)


def aspect_of(client: Any) -> float:
    """Width / height of the tab's canvas, as it last reported it."""
    try:
        w, h = int(client.camera.image_width), int(client.camera.image_height)
    except (AssertionError, AttributeError, TypeError, ValueError):
        return DEFAULT_ASPECT
    return w / h if w > 0 and h > 0 else DEFAULT_ASPECT
