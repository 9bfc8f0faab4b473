"""People's names and units for configuration keys and summary columns (plots, tables).

Files keep SI units and raw keys; what a person reads says "elevation [°]",
"source pressure 3.9 MPa" and "shell velocity at the end position [m/s]".
"""

from __future__ import annotations

import re
from typing import Any

from ..config import param

__all__ = ["axis_label", "column_label", "display", "identity", "name", "value_text"]

# Short names where the key's description is long; the rest use the description.
_NAMES = {
    "motor": "motor",
    "mechanics.elevation_deg": "elevation",
    "mechanics.tray_friction": "tray friction f",
    "mechanics.linkage_stiffness": "linkage stiffness k_RAM",
    "mechanics.linkage_damping": "linkage damping c_RAM",
    "mechanics.clearance": "clearance δx",
    "mechanics.rammer_weight": "rammer weight",
    "ammunition.projectile_mass": "projectile mass",
    "ammunition.preset": "calibre",
    "ammunition.kind": "round",
    "source.pressure_mean": "source pressure",
    "source.pressure_amplitude": "source pulsation amplitude",
    "solver.timestep": "time step",
    "control.reverse_position": "reverse position",
    "supply.pump_flow": "pump flow limit",        # MODEL.md §8
    "source.kind": "source",
    "linear.circuit": "linear circuit",
}

# (scale from SI, unit) for people; the default is the key's own unit.
_UNITS = {"Pa": (1e-6, "MPa"), "N/m": (1e-3, "kN/m"), "m³/s": (1e3, "L/s")}


def display(key: str) -> tuple[float, str]:
    """People's units for a key: (scale from SI, unit) — MPa, kN/m, mm for small lengths."""
    p = param(key)
    if p.unit in _UNITS:
        return _UNITS[p.unit]
    if p.unit == "m" and isinstance(p.default, float) and p.default < 1.0:
        return 1e3, "mm"
    if key == "solver.timestep":
        return 1e3, "ms"
    return 1.0, p.unit


def name(key: str) -> str:
    """A person's name for a key: "elevation", "tray friction f", "source pressure"."""
    if key in _NAMES:
        return _NAMES[key]
    doc = param(key).doc
    return re.sub(r"\s*\(.*?\)\s*", " ", doc).strip() or key


def axis_label(key: str) -> str:
    unit = display(key)[1]
    return name(key) + (f" [{unit}]" if unit else "")


def value_text(key: str, v: Any) -> str:
    """One trial input in words: "linear motor", "elevation 30°", "source pressure 3.9 MPa"."""
    if key == "motor":
        return f"{v} motor"
    if v is None:
        return f"{name(key)} none" if param(key).kind == "optional" else f"{name(key)} (base)"
    if isinstance(v, bool):
        return f"{name(key)} {'on' if v else 'off'}"
    if isinstance(v, float):
        scale, unit = display(key)
        sep = "" if unit in ("°", "") else " "
        return f"{name(key)} {v * scale:g}{sep}{unit}".rstrip()
    return f"{name(key)} {v}"


# Summary columns: (people's name, unit, scale from SI).
_COLUMNS = {
    "t_ram": ("time to ram", "s", 1.0),
    "v_shell_end": ("shell velocity at the end position", "m/s", 1.0),
    "v_rammer_end": ("rammer velocity at the end position", "m/s", 1.0),
    "t_engage": ("clearance taken up at", "s", 1.0),
    "p1_max": ("peak p1", "MPa", 1e-6),
    "p2_max": ("peak p2", "MPa", 1e-6),
    "p1_mean_steady": ("steady p1", "MPa", 1e-6),
    "p2_mean_steady": ("steady p2", "MPa", 1e-6),
    "q_supply_mean": ("mean supply flow", "L/s", 1e3),
    "v_shell_max": ("peak shell velocity", "m/s", 1.0),
    "t_end": ("end of the trial", "s", 1.0),
    "timestep": ("time step", "ms", 1e3),
}


def column_label(column: str) -> tuple[str, str, float]:
    """(people's name, unit, scale) of a summary column; the raw name if it has none."""
    return _COLUMNS.get(column, (column, "", 1.0))


def identity(cfg, varied=()) -> str:
    """The run's identity in one line — round (preset, mass, kind), tray friction, k_RAM,
    supply — leaving out what a study varies (its values are on the axes)."""
    from ..table1 import band

    varied = set(varied)
    parts = []
    if not varied & {"ammunition.projectile_mass", "ammunition.preset", "ammunition.kind"}:
        preset = "" if cfg["ammunition.preset"] == "custom" else f"{cfg['ammunition.preset']} "
        parts.append(f"{preset}round {cfg['ammunition.projectile_mass']:g} kg "
                     f"({band(cfg['ammunition.kind']).label})")
    if "mechanics.tray_friction" not in varied:
        parts.append(f"tray friction f = {cfg['mechanics.tray_friction']:g}")
    if "mechanics.linkage_stiffness" not in varied:
        parts.append(f"k_RAM = {cfg['mechanics.linkage_stiffness'] / 1e3:g} kN/m")
    if cfg["source.kind"] == "pump":   # MODEL.md §8: the supply node instead of eq. 15
        cut = cfg["supply.compensator_pressure"] + cfg["supply.compensator_band"]
        parts.append(f"supply: pump {cfg['supply.pump_flow'] * 1e3:.2g} L/s, "
                     f"{cut / 1e6:.2f} MPa")
    elif not varied & {"source.pressure_mean", "source.pressure_amplitude"}:
        supply = f"supply {cfg['source.pressure_mean'] / 1e6:g} MPa"
        if cfg["source.pressure_amplitude"] > 0:
            supply += (f" ± {cfg['source.pressure_amplitude'] / 1e6:g} MPa at "
                       f"{cfg['source.pulsation_frequency']:g} Hz")
        parts.append(supply)
    elif "source.pressure_amplitude" not in varied and cfg["source.pressure_amplitude"] > 0:
        parts.append(f"supply pulsation ± {cfg['source.pressure_amplitude'] / 1e6:g} MPa at "
                     f"{cfg['source.pulsation_frequency']:g} Hz")
    return ", ".join(parts)
