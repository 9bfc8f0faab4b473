"""Build the MuJoCo model of the rammer for a configuration (MjSpec edits of models/rammer.xml)."""

from __future__ import annotations

import math
from functools import lru_cache
from importlib import resources
from pathlib import Path

import mujoco
import numpy as np

from .config import Config, ConfigError, load_config

__all__ = ["GRAVITY", "MODEL_PATH", "build_model", "build_spec", "model_path", "Handles"]

GRAVITY = 9.81  # m/s², MuJoCo's default, used by both engines

# Fixed geometry of models/rammer.xml (m), relative to the parts it positions.
_SHELL_AXIS_Z = 0.0761      # shell axis above the tray surface (radius 76 mm + 0.1 mm)
_BREECH_BEFORE_END = 0.40   # breech face this far behind the shell base's end position
_HEAD_LEN = 0.040           # rammer head thickness
_RACK_TOP = 0.067           # rack top above the rod axis
_TRAY_REAR = -0.275         # tray starts this far behind the shell base's start


def model_path() -> Path:
    """models/rammer.xml: the source tree's copy, else the installed one."""
    here = Path(__file__).resolve().parent.parent / "models" / "rammer.xml"
    if here.is_file():
        return here
    return Path(str(resources.files("rammer_mj.models").joinpath("rammer.xml")))


MODEL_PATH = model_path()


@lru_cache(maxsize=1)
def _xml_text() -> str:
    return MODEL_PATH.read_text(encoding="utf-8")


def _axis_quat(axis, angle: float) -> list[float]:
    q = np.zeros(4)
    mujoco.mju_axisAngle2Quat(q, np.asarray(axis, float), angle)
    return q.tolist()


def _set_fromto(geom, x0: float, x1: float, y: float = 0.0, z: float = 0.0) -> None:
    geom.fromto = [x0, y, z, x1, y, z]


def build_spec(config: Config | None = None) -> mujoco.MjSpec:
    """The MjSpec of models/rammer.xml with ``config`` applied (not yet compiled)."""
    cfg = config if config is not None else load_config()
    spec = mujoco.MjSpec.from_string(_xml_text())
    spec.modelfiledir = str(MODEL_PATH.parent)

    j = math.radians(cfg["mechanics.elevation_deg"])
    dx = cfg["mechanics.clearance"]
    h = cfg["linear.stroke"]
    L = cfg["mechanics.ram_length"]
    m_s = cfg["ammunition.projectile_mass"]
    rotary = cfg["motor"] == "rotary"

    spec.option.timestep = cfg["solver.timestep"]
    spec.option.gravity = [0.0, 0.0, -GRAVITY]

    # The cradle's x axis rises at the elevation: rotate about y by -j.
    spec.body("cradle").quat = _axis_quat([0, 1, 0], -j)
    tray_frame = spec.body("loading_tray")
    tray_frame.pos = [-(L - _BREECH_BEFORE_END), 0.0, 0.0]
    # a very short ram still gets a tray (at least 0.2 m of it)
    tray_front = max(L - _BREECH_BEFORE_END + 0.075, _TRAY_REAR + 0.2)
    for name in ("tray", "tray_rail_left", "tray_rail_right"):
        g = spec.geom(name)
        g.pos = [0.5 * (_TRAY_REAR + tray_front), g.pos[1], g.pos[2]]
        g.size = [0.5 * (tray_front - _TRAY_REAR), g.size[1], g.size[2]]
    bed = spec.geom("rammer_bed")
    bed_rear = -dx - h - 0.16
    bed.pos = [0.5 * (bed_rear + _TRAY_REAR), 0.0, bed.pos[2]]
    bed.size = [0.5 * (_TRAY_REAR - bed_rear), bed.size[1], bed.size[2]]

    # Shell: mass, Coulomb friction f·m_s·g·cos j (eq. 7), retainer at x_s = 0.
    shell = spec.body("shell")
    shell.mass = m_s
    shell_slide = spec.joint("shell_slide")
    shell_slide.frictionloss = cfg["mechanics.tray_friction"] * m_s * GRAVITY * math.cos(j)
    shell_slide.range = [0.0, L + 0.7]

    # Rammer: head face the clearance behind the shell base, so the geometric
    # gap is δx; stroke stops 0 ≤ x_r ≤ h.
    rammer = spec.body("rammer")
    rammer.pos = [-dx, 0.0, _SHELL_AXIS_Z]
    rammer.mass = cfg["mechanics.rammer_mass"]
    rammer.ipos = [-0.5 * h, 0.0, 0.0]
    rammer.gravcomp = 0.0 if cfg["mechanics.rammer_weight"] else 1.0
    slide = spec.joint("rammer_slide")
    slide.range = [0.0, h]
    rod_rear = -_HEAD_LEN - h - 0.020
    _set_fromto(spec.geom("piston_rod"), rod_rear, -_HEAD_LEN)
    _set_fromto(spec.geom("piston"), rod_rear - 0.040, rod_rear)

    # Linkage: spring k_RAM on the compression beyond the clearance (MODEL.md §2).
    link = spec.tendon("linkage")
    link.stiffness = [cfg["mechanics.linkage_stiffness"], 0.0, 0.0]
    link.springlength = [-10.0 - L - h, dx]
    link.damping = [0.0, 0.0, 0.0]  # c_RAM is switched on by the simulation only while engaged

    if rotary:
        _rotary_drive(spec, cfg, dx, h)
    else:
        _linear_drive(spec, cfg, dx, h, rod_rear)
    return spec


def _linear_drive(spec, cfg, dx, h, rod_rear) -> None:
    D, d = cfg["linear.piston_diameter"], cfg["linear.rod_diameter"]
    spec.joint("rammer_slide").damping = [cfg["linear.damping"], 0.0, 0.0] # F_D = b_D ẋ (eq. 6)
    spec.geom("piston_rod").size = [0.5 * d, 0, 0]
    spec.geom("piston").size = [0.5 * D - 0.0001, 0, 0]
    barrel_rear = -dx + rod_rear - 0.060
    _set_fromto(spec.geom("cylinder_barrel"), barrel_rear, -dx - 0.050, z=_SHELL_AXIS_Z)
    spec.geom("cylinder_barrel").size = [0.5 * D + 0.011, 0, 0]
    _set_fromto(spec.geom("cylinder_cap"), barrel_rear - 0.020, barrel_rear, z=_SHELL_AXIS_Z)
    _set_fromto(spec.geom("cylinder_gland"), -dx - 0.050, -dx - 0.030, z=_SHELL_AXIS_Z)
    for g in ("cylinder_cap", "cylinder_gland"):
        spec.geom(g).size = [0.5 * D + 0.017, 0, 0]
    for elem in (spec.actuator("rotary_motor"), spec.equality("rack_pinion"),
                 spec.tendon("rack_mesh"),
                 spec.geom("motor_housing"), spec.geom("rack")):
        spec.delete(elem)
    spec.delete(spec.body("rotor"))


def _rotary_drive(spec, cfg, dx, h) -> None:
    i = cfg["rotary.pinion_radius"]
    spec.joint("rammer_slide").damping = [0.0, 0.0, 0.0]
    hinge = spec.joint("rotor_hinge")
    hinge.damping = [cfg["rotary.damping"], 0.0, 0.0]                    # M_D = b_DM φ̇ (eq. 21)
    rotor = spec.body("rotor")
    inertia = cfg["rotary.rotor_inertia"]
    rotor.inertia = [inertia, inertia, inertia]
    # The pinion sits on the rack, just behind the head's start, so the rack
    # (head to piston end) stays in mesh over the whole stroke.
    x_p = -dx - 0.050
    z_p = _SHELL_AXIS_Z + _RACK_TOP + i
    rotor.pos = [x_p, 0.0, z_p]
    spec.geom("pinion").size = [i, 0, 0]
    spec.geom("pinion_mark").pos = [0.5 * i, 0, 0]
    spec.geom("pinion_mark").size = [0.5 * i, 0.016, 0.003]
    housing = spec.geom("motor_housing")
    housing.fromto = [x_p, 0.13, z_p, x_p, 0.26, z_p]
    rack = spec.geom("rack")
    rack_rear = -_HEAD_LEN - h - 0.020
    rack.pos = [0.5 * (rack_rear - _HEAD_LEN), 0.0, _RACK_TOP - rack.size[2]]
    rack.size = [0.5 * (-_HEAD_LEN - rack_rear), rack.size[1], rack.size[2]]
    # MjsWrap coefficients are read-only: rebuild the mesh tendon with −i.
    spec.delete(spec.tendon("rack_mesh"))
    mesh = spec.add_tendon(name="rack_mesh")
    mesh.wrap_joint("rammer_slide", 1.0)
    mesh.wrap_joint("rotor_hinge", -i)                             # length x_r − i·φ
    eq = spec.equality("rack_pinion")
    eq.active = True
    eq.data[:5] = [0.0, 0.0, 0.0, 0.0, 0.0]                        # x_r − i·φ = 0
    for elem in (spec.actuator("ram_cylinder"), spec.geom("cylinder_barrel"),
                 spec.geom("cylinder_cap"), spec.geom("cylinder_gland"), spec.geom("piston")):
        spec.delete(elem)


def build_model(config: Config | None = None) -> mujoco.MjModel:
    """The compiled MjModel for ``config`` (defaults if None).

    A configuration that MuJoCo cannot compile is a bad input, never a traceback
    (issue 9 §4): :func:`compile_error` names the key behind the element.
    """
    try:
        return build_spec(config).compile()
    except ValueError as err:
        raise compile_error(err) from None


# --- issue 9 §4: MuJoCo's compile errors as one-line refusals ------------------------------

# The model's elements that configuration keys size (build_spec), and those keys.
_ELEMENT_KEYS = {
    "rammer_bed": "linear.stroke", "piston": "linear.piston_diameter",
    "piston_rod": "linear.rod_diameter", "cylinder_barrel": "linear.piston_diameter",
    "rotor": "rotary.rotor_inertia", "pinion": "rotary.pinion_radius",
    "pinion_mark": "rotary.pinion_radius", "rammer": "mechanics.rammer_mass",
    "shell": "ammunition.projectile_mass", "tray": "mechanics.ram_length",
}


def compile_error(err: ValueError) -> ConfigError:
    """MuJoCo's compile error as a ConfigError naming the key that sizes the element."""
    text = " ".join(str(err).split()).removeprefix("Error: ")
    key = next((k for name, k in _ELEMENT_KEYS.items() if f"'{name}'" in text), None)
    fix = f"change {key}" if key else "check the sizes and masses in the configuration"
    return ConfigError(f"config: MuJoCo cannot build this device ({text[:160]}); {fix}", key)


class Handles:
    """Addresses in a compiled rammer model, by the device's names."""

    def __init__(self, model: mujoco.MjModel):
        self.rammer_qpos = int(model.joint("rammer_slide").qposadr[0])
        self.rammer_dof = int(model.joint("rammer_slide").dofadr[0])
        self.shell_qpos = int(model.joint("shell_slide").qposadr[0])
        self.shell_dof = int(model.joint("shell_slide").dofadr[0])
        self.linkage = int(model.tendon("linkage").id)
        self.rotary = model.nu > 0 and mujoco.mj_name2id(
            model, mujoco.mjtObj.mjOBJ_ACTUATOR, "rotary_motor") >= 0
        if self.rotary:
            self.rotor_qpos = int(model.joint("rotor_hinge").qposadr[0])
            self.rotor_dof = int(model.joint("rotor_hinge").dofadr[0])
        self.head_face = int(model.geom("rammer_head").id)
        self.shell_base = int(model.geom("shell_base").id)
