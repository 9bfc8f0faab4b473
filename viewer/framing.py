"""Framing the device: a camera that shows all of it, as large as the visible canvas allows.

The device is long, thin and, at elevation, tall; the canvas is whatever the
window leaves between the two docked panels (tall and narrow in a small
window, wide in a large one).  :func:`frame` places the camera, for a fixed
viewing direction (from the side, a little behind the breech and above), at
the point nearest the device from which every corner of every visible geom's
box projects inside the canvas, less a margin: the corners' constraints are
linear in the camera's coordinates, so the nearest point is found exactly
(no search), and the device is centred along the other axis of the image.
``region`` restricts it to part of the canvas (fractions of width and
height), for a layout where something covers the rest.

:func:`project` is the pinhole projection the browser's camera applies
(vertical field of view, square pixels); the tests use it.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

__all__ = ["AZIMUTH_DEG", "ELEVATION_DEG", "FOV_DEG", "MARGIN", "device_bounds",
           "device_points", "frame", "project"]

FOV_DEG = 45.0          # vertical field of view (three.js's convention, and viser's)
AZIMUTH_DEG = -130.0   # from the device's side (−y) and behind the breech: a three-quarter view
ELEVATION_DEG = 22.0   # looking down onto the tray
MARGIN = 0.06           # of the half-width/half-height kept free on every side

_T = mujoco.mjtGeom


def _half_extents(model: mujoco.MjModel, g: int) -> np.ndarray:
    t, s = int(model.geom_type[g]), model.geom_size[g]
    if t in (_T.mjGEOM_BOX, _T.mjGEOM_ELLIPSOID):
        return np.array(s, dtype=float)
    if t == _T.mjGEOM_CYLINDER:
        return np.array([s[0], s[0], s[1]], dtype=float)
    if t == _T.mjGEOM_CAPSULE:
        return np.array([s[0], s[0], s[1] + s[0]], dtype=float)
    if t == _T.mjGEOM_SPHERE:
        return np.full(3, float(s[0]))
    r = float(model.geom_rbound[g]) or 0.05       # meshes, height fields: their sphere
    return np.full(3, r)


def device_points(model: mujoco.MjModel, geoms: list[int],
                  qpos: list[np.ndarray] | None = None) -> np.ndarray:
    """The 8 corners of each geom's own (rotated) box, at each pose in ``qpos``.

    Planes are left out (a floor is not the device).  ``qpos`` defaults to the
    model's rest pose.
    """
    data = mujoco.MjData(model)
    poses = qpos if qpos else [model.qpos0]
    signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
    out = []
    for q in poses:
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        for g in geoms:
            if int(model.geom_type[g]) == _T.mjGEOM_PLANE:
                continue
            half = _half_extents(model, g)
            mat = data.geom_xmat[g].reshape(3, 3)
            out.append(data.geom_xpos[g] + (signs * half) @ mat.T)
    if not out:
        return np.array([[-1.0, -1.0, -1.0], [1.0, 1.0, 1.0]])
    return np.vstack(out)


def device_bounds(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return points.min(axis=0), points.max(axis=0)


def _basis(azimuth_deg: float, elevation_deg: float):
    az, el = math.radians(azimuth_deg), math.radians(elevation_deg)
    back = np.array([math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)])
    fwd = -back
    right = np.cross(fwd, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, fwd)
    return fwd, right, up


def frame(points: np.ndarray, aspect: float, *, fov_deg: float = FOV_DEG,
          azimuth_deg: float = AZIMUTH_DEG, elevation_deg: float = ELEVATION_DEG,
          margin: float = MARGIN, region: tuple[float, float, float, float] = (0, 0, 1, 1),
          ) -> tuple[np.ndarray, np.ndarray]:
    """(position, look_at) of a camera with ``points`` inside ``region`` of the image.

    ``aspect`` is the canvas's width / height; ``region`` = (x0, y0, x1, y1) in
    fractions of the canvas, from its top-left corner.  look_at is on the
    viewing axis at the depth of the points' centre, so orbiting turns about
    the device.
    """
    if not (math.isfinite(aspect) and aspect > 0):
        aspect = 1.0
    fwd, right, up = _basis(azimuth_deg, elevation_deg)
    ty = math.tan(math.radians(fov_deg) / 2)
    tx = ty * aspect
    x0, y0, x1, y1 = region
    # The region in normalised image coordinates (x right, y up, −1…1), shrunk by the
    # margin about its own centre, then as tangents of the view angle.
    cx, hx = x0 + x1 - 1, (x1 - x0) * (1 - margin)
    cy, hy = 1 - y0 - y1, (y1 - y0) * (1 - margin)
    left, rgt = tx * (cx - hx), tx * (cx + hx)
    bottom, top = ty * (cy - hy), ty * (cy + hy)
    pr, pu, pd = points @ right, points @ up, points @ fwd
    # Camera at a·right + b·up + z·fwd; a point at depth pd − z must satisfy
    # left ≤ (pr − a)/(pd − z) ≤ rgt and bottom ≤ (pu − b)/(pd − z) ≤ top.
    a_lo, a_hi = np.max(pr - rgt * pd), np.min(pr - left * pd)     # a ≥ a_lo + rgt·z ...
    b_lo, b_hi = np.max(pu - top * pd), np.min(pu - bottom * pd)
    z = min((a_hi - a_lo) / (rgt - left), (b_hi - b_lo) / (top - bottom))
    depth = pd - z
    # Along the axis with room to spare, centre the picture: the point whose projected
    # extremes sit symmetrically about the region's centre (monotone: bisection).
    a = _centre(pr, depth, a_lo + rgt * z, a_hi + left * z, tx * cx)
    b = _centre(pu, depth, b_lo + top * z, b_hi + bottom * z, ty * cy)
    position = a * right + b * up + z * fwd
    centre_depth = 0.5 * (pd.min() + pd.max())
    look_at = position + (centre_depth - z) * fwd
    return position, look_at


def _centre(p: np.ndarray, depth: np.ndarray, lo: float, hi: float, mid: float) -> float:
    """The offset c in [lo, hi] with max + min of (p − c)/depth equal to 2·mid."""
    if hi <= lo:
        return 0.5 * (lo + hi)
    for _ in range(60):
        c = 0.5 * (lo + hi)
        v = (p - c) / depth
        if v.max() + v.min() > 2 * mid:
            lo = c
        else:
            hi = c
    return 0.5 * (lo + hi)


def project(points: np.ndarray, position, look_at, width: float, height: float, *,
            fov_deg: float = FOV_DEG, up=(0.0, 0.0, 1.0)) -> np.ndarray:
    """Pixel coordinates (x right, y down, from the top-left corner) of ``points``."""
    position = np.asarray(position, float)
    fwd = np.asarray(look_at, float) - position
    fwd /= np.linalg.norm(fwd)
    right = np.cross(fwd, up)
    right /= np.linalg.norm(right)
    cam_up = np.cross(right, fwd)
    rel = np.asarray(points, float) - position
    depth = rel @ fwd
    ty = math.tan(math.radians(fov_deg) / 2)
    tx = ty * width / height
    x = (rel @ right) / (depth * tx)
    y = (rel @ cam_up) / (depth * ty)
    return np.column_stack([(x + 1) * width / 2, (1 - y) * height / 2])
