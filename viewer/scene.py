"""The device in viser: every visible geom of a compiled MuJoCo model, posed per frame.

The scene tree mirrors the model: one frame node per body, ``/rammer/<body>``,
placed at the body's world pose (``xpos``, ``xquat``), and under it one node
per visible geom, ``/rammer/<body>/<geom>``, at the geom's fixed pose in its
body (``geom_pos``, ``geom_quat``).  A frame of playback therefore moves only
the bodies that have joints (rammer, shell, rotor), a handful of pose messages
sent together in one ``server.atomic()`` block.

The conversion is written here rather than taken from mjviser (see
``viewer/__init__.py`` for the reasons): viser's own primitives (box, cylinder,
icosphere) carry a geom in a few numbers, keep one named node per geom and
honour each geom's transparency; capsules, meshes and height fields become
simple triangle meshes.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

__all__ = [
    "ROOT",
    "DeviceScene",
    "GeomInfo",
    "body_name",
    "geom_info",
    "moving_bodies",
    "visible_geoms",
]

ROOT = "/rammer"

# MuJoCo shows geom groups 0-2 by default (mjvOption.geomgroup = 1 1 1 0 0 0).
VISIBLE_GROUPS = (0, 1, 2)

_T = mujoco.mjtGeom
_PLANE_THICKNESS = 0.01      # m, a plane is drawn as a thin slab whose top is the plane
_INFINITE_PLANE = 20.0       # m, half-extent drawn for a plane of size 0 (infinite)


def body_name(model: mujoco.MjModel, body_id: int) -> str:
    name = model.body(body_id).name
    return name if name else f"body_{body_id}"


def _geom_name(model: mujoco.MjModel, geom_id: int) -> str:
    name = model.geom(geom_id).name
    return name if name else f"geom_{geom_id}"


def _rgba(model: mujoco.MjModel, geom_id: int) -> np.ndarray:
    matid = int(model.geom_matid[geom_id])
    if 0 <= matid < model.nmat:
        return np.asarray(model.mat_rgba[matid], dtype=float)
    return np.asarray(model.geom_rgba[geom_id], dtype=float)


def visible_geoms(model: mujoco.MjModel) -> list[int]:
    """Ids of the geoms MuJoCo's own viewer would draw (group 0-2, alpha > 0)."""
    out = []
    for g in range(model.ngeom):
        if int(model.geom_group[g]) not in VISIBLE_GROUPS:
            continue
        if _rgba(model, g)[3] <= 0.0:
            continue
        out.append(g)
    return out


def moving_bodies(model: mujoco.MjModel) -> list[int]:
    """Bodies that are not welded to the world: their pose changes with qpos."""
    return [b for b in range(1, model.nbody) if int(model.body_weldid[b]) != 0
            or int(model.body_mocapid[b]) >= 0]


@dataclass(frozen=True)
class GeomInfo:
    """What a geom looks like, in its body's frame."""

    id: int
    name: str
    body: int
    type: int
    size: tuple[float, float, float]
    pos: tuple[float, float, float]
    quat: tuple[float, float, float, float]   # wxyz, as MuJoCo and viser write it
    rgba: tuple[float, float, float, float]
    dataid: int


def geom_info(model: mujoco.MjModel, geom_id: int) -> GeomInfo:
    return GeomInfo(
        id=geom_id,
        name=_geom_name(model, geom_id),
        body=int(model.geom_bodyid[geom_id]),
        type=int(model.geom_type[geom_id]),
        size=tuple(float(v) for v in model.geom_size[geom_id]),
        pos=tuple(float(v) for v in model.geom_pos[geom_id]),
        quat=tuple(float(v) for v in model.geom_quat[geom_id]),
        rgba=tuple(float(v) for v in _rgba(model, geom_id)),
        dataid=int(model.geom_dataid[geom_id]),
    )


def _signature(model: mujoco.MjModel) -> tuple:
    """Everything that decides the scene's nodes (not the body poses)."""
    geoms = tuple(geom_info(model, g) for g in visible_geoms(model))
    bodies = tuple(body_name(model, b) for b in range(model.nbody))
    meshes = (model.nmesh, model.nmeshvert, model.nhfield,
              hash(model.mesh_vert.tobytes()) if model.nmeshvert else 0)
    return geoms, bodies, meshes


# ---------------------------------------------------------------- meshes of the shapes viser lacks


def _capsule_mesh(radius: float, half_length: float, seg: int = 24, rings: int = 6):
    """Triangle mesh of a capsule along z: a cylinder of ``half_length`` and two hemispheres."""
    phi = np.linspace(0, 2 * np.pi, seg, endpoint=False)
    # Rings from just below the top pole, down the upper hemisphere, then the lower one.
    up = np.linspace(np.pi / 2, 0, rings + 1)[1:]
    down = np.linspace(0, np.pi / 2, rings + 1)[:-1]
    ring_rz = [(radius * np.cos(t), half_length + radius * np.sin(t)) for t in up]
    ring_rz += [(radius * np.cos(t), -half_length - radius * np.sin(t)) for t in down]
    verts = [np.array([[0.0, 0.0, half_length + radius]])]
    for r, z in ring_rz:
        verts.append(np.column_stack([r * np.cos(phi), r * np.sin(phi), np.full(seg, z)]))
    verts.append(np.array([[0.0, 0.0, -half_length - radius]]))
    v = np.vstack(verts)
    n_r, top, bottom = len(ring_rz), 0, len(v) - 1

    def idx(ring: int, j: int) -> int:
        return 1 + ring * seg + (j % seg)

    faces = [(top, idx(0, j), idx(0, j + 1)) for j in range(seg)]
    for ring in range(n_r - 1):
        for j in range(seg):
            a, b = idx(ring, j), idx(ring, j + 1)
            c, d = idx(ring + 1, j), idx(ring + 1, j + 1)
            faces += [(a, c, b), (b, c, d)]
    faces += [(bottom, idx(n_r - 1, j + 1), idx(n_r - 1, j)) for j in range(seg)]
    return v.astype(np.float32), np.asarray(faces, dtype=np.uint32)


def _mesh_arrays(model: mujoco.MjModel, mesh_id: int):
    v0, nv = int(model.mesh_vertadr[mesh_id]), int(model.mesh_vertnum[mesh_id])
    f0, nf = int(model.mesh_faceadr[mesh_id]), int(model.mesh_facenum[mesh_id])
    verts = np.asarray(model.mesh_vert[v0:v0 + nv], dtype=np.float32)
    faces = np.asarray(model.mesh_face[f0:f0 + nf], dtype=np.uint32)
    return verts, faces


def _hfield_arrays(model: mujoco.MjModel, hid: int):
    nrow, ncol = int(model.hfield_nrow[hid]), int(model.hfield_ncol[hid])
    sx, sy, sz, _base = (float(v) for v in model.hfield_size[hid])
    adr = int(model.hfield_adr[hid])
    h = np.asarray(model.hfield_data[adr:adr + nrow * ncol]).reshape(nrow, ncol)
    xx, yy = np.meshgrid(np.linspace(-sx, sx, ncol), np.linspace(-sy, sy, nrow))
    verts = np.column_stack([xx.ravel(), yy.ravel(), (h * sz).ravel()]).astype(np.float32)
    r, c = np.mgrid[: nrow - 1, : ncol - 1]
    i0 = (r * ncol + c).ravel()
    faces = np.column_stack([i0, i0 + 1, i0 + ncol + 1, i0, i0 + ncol + 1, i0 + ncol])
    return verts, faces.reshape(-1, 3).astype(np.uint32)


# ---------------------------------------------------------------- the scene


class DeviceScene:
    """The viser nodes of one compiled model, and their pose updates.

    ``server`` is a ``viser.ViserServer``.  :meth:`show` swaps in another
    model (rebuilding the nodes only when the geometry differs, e.g. another
    clearance or motor; an elevation change is a body pose), :meth:`set_qpos`
    poses the moving bodies for one frame of playback.
    """

    def __init__(self, server: Any, model: mujoco.MjModel, root: str = ROOT):
        self.server = server
        self.root = root
        self.model: mujoco.MjModel | None = None
        self.data: mujoco.MjData | None = None
        self.body_frames: dict[int, Any] = {}
        self.geom_nodes: dict[int, Any] = {}
        self.geom_paths: dict[str, str] = {}        # geom name -> scene path
        self.extra_nodes: list[Any] = []
        self._signature: tuple | None = None
        self._moving: list[int] = []
        self._marker: Any = None
        self._marker_args: tuple | None = None
        self.builds = 0
        self.show(model)

    # -- building

    def _clear(self) -> None:
        for h in [*self.extra_nodes, *self.geom_nodes.values(), *self.body_frames.values()]:
            try:
                h.remove()
            except Exception:  # noqa: BLE001 - a node already gone is fine
                pass
        self.body_frames.clear()
        self.geom_nodes.clear()
        self.geom_paths.clear()
        self.extra_nodes.clear()

    def _build(self, model: mujoco.MjModel) -> None:
        self._clear()
        scene = self.server.scene
        data = self.data
        for b in range(model.nbody):
            path = f"{self.root}/{body_name(model, b)}"
            self.body_frames[b] = scene.add_frame(
                path, show_axes=False, position=data.xpos[b].copy(), wxyz=data.xquat[b].copy())
        for g in visible_geoms(model):
            info = geom_info(model, g)
            path = f"{self.root}/{body_name(model, info.body)}/{info.name}"
            handle = self._add_geom(path, info, model)
            if handle is not None:
                self.geom_nodes[g] = handle
                self.geom_paths[info.name] = path
        self.builds += 1

    def _add_geom(self, path: str, info: GeomInfo, model: mujoco.MjModel):
        scene = self.server.scene
        rgb = tuple(int(round(255 * min(max(c, 0.0), 1.0))) for c in info.rgba[:3])
        alpha = info.rgba[3]
        common: dict[str, Any] = {
            "color": rgb,
            "opacity": None if alpha >= 1.0 else float(alpha),
            "position": info.pos,
            "wxyz": info.quat,
            "cast_shadow": alpha >= 1.0,
        }
        sx, sy, sz = info.size
        t = info.type
        if t == _T.mjGEOM_BOX:
            return scene.add_box(path, dimensions=(2 * sx, 2 * sy, 2 * sz), **common)
        if t == _T.mjGEOM_CYLINDER:
            return scene.add_cylinder(path, radius=sx, height=2 * sy, radial_segments=40, **common)
        if t == _T.mjGEOM_SPHERE:
            return scene.add_icosphere(path, radius=sx, subdivisions=3, **common)
        if t == _T.mjGEOM_ELLIPSOID:
            return scene.add_icosphere(path, radius=1.0, subdivisions=4, scale=(sx, sy, sz),
                                       **common)
        if t == _T.mjGEOM_CAPSULE:
            v, f = _capsule_mesh(sx, sy)
            return scene.add_mesh_simple(path, v, f, **common)
        if t == _T.mjGEOM_PLANE:
            # A thin slab centred on the plane, and a metre grid just above its top.
            hx = sx if sx > 0 else _INFINITE_PLANE
            hy = sy if sy > 0 else _INFINITE_PLANE
            common["cast_shadow"] = False
            node = scene.add_box(path, dimensions=(2 * hx, 2 * hy, _PLANE_THICKNESS), **common)
            grid = scene.add_grid(
                f"{path}/grid", width=2 * hx, height=2 * hy, cell_size=0.5, section_size=1.0,
                position=(0.0, 0.0, 0.5 * _PLANE_THICKNESS + 0.001), shadow_opacity=0.2,
                cell_color=(165, 165, 160), section_color=(115, 115, 110))
            self.extra_nodes.append(grid)
            return node
        if t == _T.mjGEOM_MESH and info.dataid >= 0:
            v, f = _mesh_arrays(model, info.dataid)
            return scene.add_mesh_simple(path, v, f, **common)
        if t == _T.mjGEOM_HFIELD and info.dataid >= 0:
            v, f = _hfield_arrays(model, info.dataid)
            return scene.add_mesh_simple(path, v, f, side="double", **common)
        return None  # sdf and other kinds: nothing viser can draw from the model alone

    def mark_end_position(self, distance: float | None, body: str = "shell",
                          joint: str = "shell_slide") -> None:
        """A thin red disc where ``body``'s origin is after ``distance`` along ``joint``.

        For the rammer: the shell base's end position, x_s = L_ram, on the tray.
        ``None`` removes it.  The disc is not a geom of the model (an extra node).
        """
        args = None if distance is None else (float(distance), body, joint)
        if args is not None and args == self._marker_args and self._marker is not None:
            return
        if self._marker is not None:
            try:
                self._marker.remove()
            except Exception:  # noqa: BLE001
                pass
            if self._marker in self.extra_nodes:
                self.extra_nodes.remove(self._marker)
            self._marker = None
        self._marker_args = None if distance is None else (float(distance), body, joint)
        m = self.model
        if distance is None or m is None:
            return
        try:
            b, j = m.body(body).id, m.joint(joint).id
        except KeyError:
            return
        parent = int(m.body_parentid[b])
        axis = _quat_mat(m.body_quat[b]) @ np.asarray(m.jnt_axis[j], dtype=float)
        pos = np.asarray(m.body_pos[b], dtype=float) + distance * axis
        quat = np.zeros(4)
        mujoco.mju_quatZ2Vec(quat, axis)
        self._marker = self.server.scene.add_cylinder(
            f"{self.root}/{body_name(m, parent)}/end_position", radius=0.095, height=0.004,
            color=(224, 49, 49), opacity=0.55, position=pos, wxyz=quat, cast_shadow=False)
        self.extra_nodes.append(self._marker)

    # -- posing

    def show(self, model: mujoco.MjModel, qpos: np.ndarray | None = None) -> bool:
        """Show ``model`` at ``qpos`` (default: its qpos0).  True if the nodes were rebuilt."""
        rebuilt = False
        if model is not self.model:
            sig = _signature(model)
            self.model = model
            self.data = mujoco.MjData(model)
            self._moving = moving_bodies(model)
            self._set_qpos_data(qpos)
            if sig != self._signature:
                with self.server.atomic():
                    self._build(model)
                    self._marker = None
                    if self._marker_args is not None:
                        self.mark_end_position(*self._marker_args)
                self._signature = sig
                rebuilt = True
            else:
                self._push(range(model.nbody))
        else:
            self._set_qpos_data(qpos)
            self._push(range(model.nbody))
        return rebuilt

    def _set_qpos_data(self, qpos) -> None:
        self.data.qpos[:] = self.model.qpos0 if qpos is None else qpos
        mujoco.mj_kinematics(self.model, self.data)

    def _push(self, bodies) -> None:
        xpos, xquat = self.data.xpos, self.data.xquat
        with self.server.atomic():
            for b in bodies:
                h = self.body_frames.get(b)
                if h is not None:
                    h.position = xpos[b].copy()
                    h.wxyz = xquat[b].copy()

    def set_qpos(self, qpos: np.ndarray) -> None:
        """Pose the moving bodies for ``qpos`` (one frame of playback)."""
        self._set_qpos_data(qpos)
        self._push(self._moving)

    def release(self) -> None:
        """Drop the MuJoCo objects (data before model) once the server has stopped."""
        self.data = None
        self.model = None
        self._moving = []

    # -- reading back (tests)

    def body_pose(self, body: int | str) -> tuple[np.ndarray, np.ndarray]:
        """(position, wxyz) the scene holds for a body."""
        if isinstance(body, str):
            body = self.model.body(body).id
        h = self.body_frames[body]
        return np.array(h.position, dtype=float), np.array(h.wxyz, dtype=float)

    def geom_world_pose(self, geom: int) -> tuple[np.ndarray, np.ndarray]:
        """(position, 3×3 rotation) of a geom node in the world, composed from the tree."""
        info = geom_info(self.model, geom)
        bpos, bquat = self.body_pose(info.body)
        node = self.geom_nodes[geom]
        gpos = np.asarray(node.position, dtype=float)
        gquat = np.asarray(node.wxyz, dtype=float)
        rb = _quat_mat(bquat)
        return bpos + rb @ gpos, rb @ _quat_mat(gquat)


def _quat_mat(q) -> np.ndarray:
    m = np.zeros(9)
    mujoco.mju_quat2Mat(m, np.asarray(q, dtype=float))
    return m.reshape(3, 3)


