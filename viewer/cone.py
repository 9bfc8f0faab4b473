"""The driving band and the forcing cone in the 3D view (MODEL.md §7a), and the close-up on them.

The band's penetration ``s = x_s − L_ram`` is a few centimetres at most on a
device five metres long, so the view marks it three ways: a brown ring (the
band force's colour in ``ram.png``, ``rammer_mj.signals``) where the band's
front edge stands when ``s = 0`` — the cone's mouth in the model's terms —
with a short taper beyond it, the forcing cone (labelled so); the band itself turns the
same brown while it is in the cone; and a label above the band says its
depth and force in people's units.  "Close-up of the cone" points a tab's
camera at that region from the side (:func:`close_up_points` gives what it
frames), where the band's travel into the taper is tens of pixels.

The nodes are extra nodes of the scene, under the body frames of the compiled
model (``/rammer/loading_tray/forcing_cone_mark``, ``/rammer/shell/band_label``),
so they move with the cradle and the shell; they are made again whenever the
scene rebuilds its nodes (another motor or clearance).
"""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np

from rammer_mj.signals import SIGNALS

from .scene import DeviceScene, body_name, geom_info

__all__ = ["ConeView", "band_geometry", "close_up_points"]

BAND_COLOUR = SIGNALS["force_band"].colour
_BAND_RGB = tuple(int(BAND_COLOUR[i:i + 2], 16) for i in (1, 3, 5))
_TAPER_LENGTH = 0.045     # m, the drawn taper beyond the mouth (a picture, not the law)
_TAPER_NARROWING = 0.006  # m of radius it loses over that length


def _quat_mat(q) -> np.ndarray:
    m = np.zeros(9)
    mujoco.mju_quat2Mat(m, np.asarray(q, dtype=float))
    return m.reshape(3, 3)


def band_geometry(model: mujoco.MjModel, ram_length: float) -> dict[str, Any] | None:
    """Where the band's front edge is at ``s = 0``, in the shell's parent body's frame.

    Returns ``{"parent", "mouth", "axis", "radius", "front"}`` (``front``: the
    band's front edge from the shell's origin along the slide axis), or None
    for a model without a shell, its slide or a driving band.
    """
    try:
        b = model.body("shell").id
        j = model.joint("shell_slide").id
        g = model.geom("driving_band").id
    except KeyError:
        return None
    axis_b = np.asarray(model.jnt_axis[j], dtype=float)          # in the shell's frame
    r_gb = _quat_mat(model.geom_quat[g])
    half = float(model.geom_size[g][1])
    ends = [np.asarray(model.geom_pos[g]) + r_gb @ np.array([0.0, 0.0, sgn * half])
            for sgn in (-1.0, 1.0)]
    front = max(float(e @ axis_b) for e in ends)
    r_pb = _quat_mat(model.body_quat[b])
    axis = r_pb @ axis_b                                          # in the parent's frame
    mouth = np.asarray(model.body_pos[b], dtype=float) + (ram_length + front) * axis
    return {"parent": int(model.body_parentid[b]), "mouth": mouth, "axis": axis,
            "radius": float(model.geom_size[g][0]), "front": front}


def close_up_points(model: mujoco.MjModel, ram_length: float) -> np.ndarray | None:
    """World points a close-up frames: the band at the end position, the cone, the chamber."""
    geo = band_geometry(model, ram_length)
    if geo is None:
        return None
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    p = geo["parent"]
    rot = data.xmat[p].reshape(3, 3)
    axis = geo["axis"]
    side = np.cross(axis, [0.0, 0.0, 1.0])
    if np.linalg.norm(side) < 1e-9:
        side = np.array([0.0, 1.0, 0.0])
    side /= np.linalg.norm(side)
    up = np.cross(side, axis)
    pts = []
    for a in (-0.32, 0.26):                    # the shell's base to past the cone
        for u in (-0.12, 0.2):                 # room above for the label
            for w in (-0.1, 0.1):
                local = geo["mouth"] + a * axis + u * up + w * side
                pts.append(data.xpos[p] + rot @ local)
    return np.asarray(pts)


def _taper_mesh(r0: float, r1: float, length: float, seg: int = 40):
    """A truncated cone along +z from radius r0 at z = 0 to r1 at z = length, open ends."""
    phi = np.linspace(0.0, 2 * np.pi, seg, endpoint=False)
    ring0 = np.column_stack([r0 * np.cos(phi), r0 * np.sin(phi), np.zeros(seg)])
    ring1 = np.column_stack([r1 * np.cos(phi), r1 * np.sin(phi), np.full(seg, length)])
    verts = np.vstack([ring0, ring1]).astype(np.float32)
    faces = []
    for i in range(seg):
        j = (i + 1) % seg
        faces += [(i, j, seg + i), (j, seg + j, seg + i)]
    return verts, np.asarray(faces, dtype=np.uint32)


class ConeView:
    """The cone mark, the band's colour in the cone and its label, kept in a DeviceScene."""

    def __init__(self, server: Any):
        self.server = server
        self.nodes: list[Any] = []
        self.label: Any = None
        self.geo: dict[str, Any] | None = None
        self._key: tuple | None = None
        self._band_node: Any = None
        self._band_rgb: tuple[int, int, int] | None = None
        self._in_cone = False
        self._text = ""
        self._label_at: tuple[str, np.ndarray] | None = None

    def sync(self, scene: DeviceScene, ram_length: float) -> None:
        """Make the nodes for the scene's model (again, if the scene rebuilt its nodes)."""
        model = scene.model
        if model is None:
            return
        key = (scene.builds, id(model), float(ram_length))
        if key == self._key:
            return
        # A rebuilt scene removed the body frames, and our nodes with them.
        self._remove(gone=self._key is not None and self._key[0] != scene.builds)
        self._key = key
        self.geo = geo = band_geometry(model, ram_length)
        if geo is None:
            return
        quat = np.zeros(4)
        mujoco.mju_quatZ2Vec(quat, geo["axis"])
        parent = f"{scene.root}/{body_name(model, geo['parent'])}"
        r = geo["radius"]
        v, f = _taper_mesh(r + 0.002, r + 0.002 - _TAPER_NARROWING, _TAPER_LENGTH)
        self.nodes.append(self.server.scene.add_mesh_simple(
            f"{parent}/forcing_cone_mark", v, f, color=_BAND_RGB, opacity=0.45,
            position=geo["mouth"], wxyz=quat, side="double", cast_shadow=False))
        self.nodes.append(self.server.scene.add_cylinder(
            f"{parent}/forcing_cone_mouth", radius=r + 0.006, height=0.003, color=_BAND_RGB,
            opacity=0.8, position=geo["mouth"], wxyz=quat, cast_shadow=False))
        # Named below the bore, always: it says what the brown ring is, and it makes the
        # browser load the labels' font at once (the band's label, made later on a paused
        # frame, is otherwise not drawn until the scene changes again).
        self.nodes.append(self.server.scene.add_label(
            f"{parent}/forcing_cone_label", "forcing cone",
            position=geo["mouth"] + np.array([0.0, 0.0, -(r + 0.06)]), anchor="top-center",
            font_screen_scale=0.8))
        b = model.body("shell").id
        above = geo["front"] * (_quat_mat(model.body_quat[b]).T @ geo["axis"])  # shell frame
        self._label_at = (f"{scene.root}/{body_name(model, b)}/band_label",
                          above + np.array([0.0, 0.0, r + 0.05]))
        g = model.geom("driving_band").id
        self._band_node = scene.geom_nodes.get(g)
        self._band_rgb = tuple(int(round(255 * min(max(c, 0.0), 1.0)))
                               for c in geom_info(model, g).rgba[:3])
        self._in_cone = False
        self._text = ""

    def update(self, depth: float | None, force: float | None) -> None:
        """Show the band ``depth`` (m, s = x_s − L_ram) and its ``force`` (N), or nothing."""
        inside = depth is not None and depth > 0.0
        if inside != self._in_cone:
            self._in_cone = inside
            if self._band_node is not None and self._band_rgb is not None:
                try:
                    self._band_node.color = _BAND_RGB if inside else self._band_rgb
                except Exception:  # noqa: BLE001 - a node gone with a rebuild
                    pass
            if not inside:
                self._drop_label()
        if inside and self._label_at is not None:
            text = f"band {depth * 1e3:.1f} mm in the cone"
            if force is not None:
                text += f", {force / 1e3:.2f} kN"
            if self.label is None:
                # made when the band enters and removed when it leaves: a label's
                # ``visible`` toggled from Python is not always honoured by the client
                name, pos = self._label_at
                self.label = self.server.scene.add_label(
                    name, text, position=pos, anchor="bottom-center", font_screen_scale=0.9)
            elif text != self._text:
                self.label.text = text
            self._text = text

    def _drop_label(self) -> None:
        if self.label is not None:
            try:
                self.label.remove()
            except Exception:  # noqa: BLE001 - gone with its parent already
                pass
        self.label = None
        self._text = ""

    def _remove(self, gone: bool = False) -> None:
        for h in self.nodes if not gone else ():
            try:
                h.remove()
            except Exception:  # noqa: BLE001 - gone with its parent already
                pass
        self.nodes.clear()
        if gone:
            self.label = None
        self._drop_label()
        self._label_at = None
        self._band_node = None
        self._key = None

    def release(self) -> None:
        """Drop the nodes' handles once the server has stopped (nothing is sent)."""
        self.nodes.clear()
        self.label = None
        self._label_at = None
        self._band_node = None
        self._key = None
        self.geo = None
