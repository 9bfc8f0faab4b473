"""Configuration: reading and checking the keys of MODEL.md §5, §7 and §8 (the table is keys.py).

A configuration is a flat, validated mapping ``"section.key" -> value`` in SI
units (the one exception, ``mechanics.elevation_deg``, is in degrees because
that is the key's name).  It is read from TOML, overridden with
``KEY=VALUE`` strings, and every bad input raises :class:`ConfigError`, whose
one-line message names the key and the fix.
"""

from __future__ import annotations

import difflib
import math
import tomllib
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from .keys import _BY_KEY, PARAMS, Param  # the key table (MODEL.md §5, §7, §8)

__all__ = [
    "PARAMS",
    "Config",
    "ConfigError",
    "Param",
    "load_config",
    "PROJECTILE_PRESETS",
]


class ConfigError(ValueError):
    """A bad input.  ``str(err)`` is the whole one-line message for the user."""

    def __init__(self, message: str, key: str | None = None):
        super().__init__(message)
        self.key = key



# solver.timestep = "auto": resolved to a number per configuration before any engine runs
# (rammer_mj.stability.resolve_timestep); the resolved Config remembers it was "auto".
AUTO = "auto"
_AUTO_NOTE = "solver.timestep_auto"  # written beside the resolved step by Config.to_dict

# Fig. 4's projectiles.  The 122 mm mass is not in the paper (MODEL.md §5).
PROJECTILE_PRESETS = {
    "152mm": {"mass": 43.5, "source": "paper"},
    "122mm": {"mass": 21.76, "source": "assumed (OF-462 HE, widely published)"},
}


def _flatten(tree: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    flat: dict[str, Any] = {}
    for name, value in tree.items():
        key = f"{prefix}{name}"
        if isinstance(value, Mapping):
            if key in _BY_KEY:
                raise ConfigError(f"config: {key} must be a value, not a table; "
                                  f"write {key} = <{_BY_KEY[key].range_text()}>", key)
            flat.update(_flatten(value, key + "."))
        else:
            flat[key] = value
    return flat


# A key or value is echoed up to this many characters (issue 9 §4: a 100,000-character key)
_ECHO = 60


def _echo(text: str) -> str:
    return text if len(text) <= _ECHO else f"{text[:_ECHO - 3]}... ({len(text):,} characters)"


def _unknown(key: str) -> ConfigError:
    if len(key) > 2 * _ECHO:   # no key is that long; difflib on it would take seconds
        return ConfigError(f"config: unknown key {_echo(key)}; see `rammer-mj keys` for the list",
                           _echo(key))
    near = difflib.get_close_matches(key, list(_BY_KEY), n=1, cutoff=0.5)
    if not near:  # a misspelt section with a right name, e.g. "mechanic.clearance"
        tail = key.rsplit(".", 1)[-1]
        near = [k for k in _BY_KEY if k.rsplit(".", 1)[-1] == tail][:1]
    hint = f"did you mean {near[0]}?" if near else "see `rammer-mj keys` for the list"
    return ConfigError(f"config: unknown key {_echo(key)}; {hint}", key)


def _show(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def _coerce(param: Param, value: Any) -> Any:
    key = param.key
    fix = f"use {param.range_text()}"
    if param.kind == "bool":
        if not isinstance(value, bool):
            raise ConfigError(f"config: {key} = {_show(value)} is not true/false; {fix}", key)
        return value
    if param.kind == "choice":
        if not isinstance(value, str) or value not in param.choices:
            raise ConfigError(f"config: {key} = {_show(value)} is not allowed; {fix}", key)
        return value
    if param.kind == "optional" and (value is None or (isinstance(value, str)
                                                       and value.strip().lower() == "none")):
        return None
    if param.words and isinstance(value, str) and value.strip().lower() in param.words:
        return value.strip().lower()
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(f"config: {key} = {_show(value)} is not a number; {fix}", key)
    try:
        x = float(value)
    except OverflowError:  # a TOML integer too large for a float
        x = math.inf
    if not math.isfinite(x):
        raise ConfigError(f"config: {key} = {_show(value)} is not finite; {fix}", key)
    bad = (
        (param.lo is not None and (x < param.lo or (param.lo_open and x == param.lo)))
        or (param.hi is not None and (x > param.hi or (param.hi_open and x == param.hi)))
    )
    if bad:
        raise ConfigError(f"config: {key} = {x:g} is out of range; {fix}{_unit_hint(param, x)}",
                          key)
    return x


def _unit_hint(param: Param, x: float) -> str:
    """A likely slip between people's units and SI (mm for m, MPa for Pa)."""
    def fits(y: float) -> bool:
        return (param.lo is None or y > param.lo or (y == param.lo and not param.lo_open)) and \
            (param.hi is None or y < param.hi or (y == param.hi and not param.hi_open))

    if param.unit == "m" and fits(x / 1000):
        return f" (values are in metres: {x:g} mm is {x / 1000:g})"
    if param.unit == "Pa" and fits(x * 1e6):
        return f" (values are in pascals: {x:g} MPa is {x * 1e6:g})"
    return ""


def _cross_check(v: Mapping[str, Any]) -> None:
    """Constraints between keys (each message names the key to change)."""
    if v["linear.rod_diameter"] >= v["linear.piston_diameter"]:
        raise ConfigError(
            f"config: linear.rod_diameter = {v['linear.rod_diameter']:g} m must be smaller than "
            f"linear.piston_diameter = {v['linear.piston_diameter']:g} m; use a thinner rod",
            "linear.rod_diameter")
    reach = v["linear.stroke"] - v["mechanics.clearance"]
    if v["mechanics.ram_length"] > reach:
        raise ConfigError(
            f"config: mechanics.ram_length = {v['mechanics.ram_length']:g} m is beyond the stroke; "
            f"use at most linear.stroke - mechanics.clearance = {reach:g} m",
            "mechanics.ram_length")
    if v["source.pressure_amplitude"] > v["source.pressure_mean"]:
        raise ConfigError(
            f"config: source.pressure_amplitude = {v['source.pressure_amplitude']:g} Pa exceeds "
            f"source.pressure_mean; use at most {v['source.pressure_mean']:g} Pa",
            "source.pressure_amplitude")
    for n in ("1", "2"):
        start, full = v[f"rotary.R{n}_start"], v[f"rotary.R{n}"]
        if start < full:
            raise ConfigError(
                f"config: rotary.R{n}_start = {start:g} is below rotary.R{n} = {full:g} "
                f"(the distributor opens, so resistance falls); use rotary.R{n}_start ≥ {full:g}",
                f"rotary.R{n}_start")
    if v["solver.timestep"] != AUTO and v["solver.duration"] < 10 * v["solver.timestep"]:
        raise ConfigError(
            f"config: solver.duration = {v['solver.duration']:g} s is shorter than 10 steps of "
            f"solver.timestep; use solver.duration ≥ {10 * v['solver.timestep']:g} s",
            "solver.duration")
    _check_control(v)
    _check_supply(v)
    _check_derived(v)
    _check_steps(v)
    if v["rotary.tank_pressure"] < v["hydraulics.vapour_pressure"]:
        raise ConfigError(
            f"config: rotary.tank_pressure = {v['rotary.tank_pressure']:g} Pa is below "
            f"hydraulics.vapour_pressure; use at least {v['hydraulics.vapour_pressure']:g} Pa",
            "rotary.tank_pressure")


# --- issue 9 §2, §4: derived quantities and the number of steps ------------------------

# The smallest values the model takes of the keys it divides by (a range's open 0 lets
# 1e-320 through, and 1/m_s, J/i² overflow): below these a trial means nothing anyway.
FLOORS = {
    "mechanics.rammer_mass": (1e-3, "kg"),
    "ammunition.projectile_mass": (1e-3, "kg"),
    "rotary.pinion_radius": (1e-3, "m"),
    "rotary.rotor_inertia": (1e-12, "kg·m²"),   # MuJoCo refuses a body inertia below 1e-15
    "linear.piston_diameter": (1e-3, "m"),      # the model's piston is drawn 0.1 mm inside it
    "linear.rod_diameter": (1e-4, "m"),
}
# A trial takes at most this many steps (solver.duration / solver.timestep): about five
# minutes of one core at ~50 µs a step; memory is bounded apart from it (rammer_mj.guards).
MAX_STEPS = 5_000_000
# The model's fixed parts behind the rammer's start need linear.stroke + clearance beyond this
BED_MIN = 0.115  # m (rammer_mj.model: bed from −δx − h − 0.16 m to the tray's rear at −0.275 m)


def _check_derived(v: Mapping[str, Any]) -> None:
    """Values in range whose derived quantities break the model (issue 9 §4): tiny masses,
    radii and inertias, a stroke with no room for the rammer's bed, a tank pressure above the
    supply; and a backstop: every quantity the engines divide by must be finite."""
    for key, (floor, unit) in FLOORS.items():
        x = v[key]
        if x < floor:
            raise ConfigError(
                f"config: {key} = {x:g} {unit} is too small for the model (at least {floor:g} "
                f"{unit}: masses, areas and the reflected inertia are divided by it); use "
                f"{key} ≥ {floor:g}, e.g. the default {_BY_KEY[key].default:g}", key)
    room = v["linear.stroke"] + v["mechanics.clearance"]
    if room <= BED_MIN:
        raise ConfigError(
            f"config: linear.stroke + mechanics.clearance = {room:g} m leaves no room for the "
            f"model's rammer bed (it needs more than {BED_MIN:g} m); use a longer linear.stroke",
            "linear.stroke")
    if v["motor"] == "rotary" and v["rotary.tank_pressure"] >= v["source.pressure_mean"]:
        raise ConfigError(
            f"config: rotary.tank_pressure = {v['rotary.tank_pressure']:g} Pa is not below the "
            f"supply (source.pressure_mean = {v['source.pressure_mean']:g} Pa), so no oil could "
            f"drive the motor; use rotary.tank_pressure < {v['source.pressure_mean']:g} Pa",
            "rotary.tank_pressure")
    D, d = v["linear.piston_diameter"], v["linear.rod_diameter"]
    i, J, m_r = v["rotary.pinion_radius"], v["rotary.rotor_inertia"], v["mechanics.rammer_mass"]
    k, m_s = v["mechanics.linkage_stiffness"], v["ammunition.projectile_mass"]
    S1, S2 = D * D, D * D - d * d                     # ∝ the areas of eq. 9
    V = v["rotary.displacement"]
    derived = (
        ("linear.rod_diameter", _div(S2, S1)),
        ("linear.C02", _div(S2 * S2, v["linear.C02"])),   # S2²/C02: the hydraulic spring
        ("linear.C01", _div(S1 * S1, v["linear.C01"])),
        ("rotary.C1", _div(V * V, v["rotary.C1"])),
        ("rotary.C2", _div(V * V, v["rotary.C2"])),
        ("rotary.rotor_inertia", _div(J + m_r * i * i, i * i)),   # eq. 24 at the rack
        ("mechanics.linkage_stiffness", _div(k, min(m_s, m_r))),
    )
    for key, x in derived:
        if not (math.isfinite(x) and x > 0.0):
            raise ConfigError(
                f"config: {key} = {v[key]:g} makes a derived quantity of the model "
                f"{'infinite' if x else 'zero'} (areas, hydraulic springs, reflected inertia); "
                "use a value of ordinary size", key)


def _div(a: float, b: float) -> float:
    return a / b if b != 0.0 else math.inf


def _check_steps(v: Mapping[str, Any]) -> None:
    """At most MAX_STEPS steps a trial (issue 9 §2): "auto" is checked once resolved."""
    dt, t_max = v["solver.timestep"], v["solver.duration"]
    if dt == AUTO or t_max / dt <= MAX_STEPS * (1 + 1e-9):
        return
    raise ConfigError(
        f"config: solver.duration / solver.timestep = {t_max:g} s / {dt:g} s is "
        f"{t_max / dt:.3g} steps, more than the {MAX_STEPS:.0e} a trial may take; use "
        f"solver.timestep ≥ {t_max / MAX_STEPS:.2g} s (or \"auto\"), or solver.duration ≤ "
        f"{MAX_STEPS * dt:.3g} s", "solver.timestep")


def _check_control(v: Mapping[str, Any]) -> None:
    """MODEL.md §7b: the switches must be reachable."""
    h, L = v["linear.stroke"], v["mechanics.ram_length"]
    x_flick = v["control.reverse_position"]
    if x_flick is not None and x_flick >= h:
        raise ConfigError(
            f"config: control.reverse_position = {x_flick:g} m is beyond the stroke; use less "
            f"than linear.stroke = {h:g} m, or \"none\" for the pressure switch",
            "control.reverse_position")
    if v["control.arm_position"] > L:
        raise ConfigError(
            f"config: control.arm_position = {v['control.arm_position']:g} m is beyond the end "
            f"position, so the pressure switch might never arm; use at most mechanics.ram_length "
            f"= {L:g} m", "control.arm_position")
    if v["control.home_position"] >= h:
        raise ConfigError(
            f"config: control.home_position = {v['control.home_position']:g} m is beyond the "
            f"stroke; use less than linear.stroke = {h:g} m", "control.home_position")
    x_arm = v["control.arm_position"]
    if x_flick is not None and x_flick < x_arm:
        # nothing reverses before arming (§7b): the flick would come at x_arm, not here
        raise ConfigError(
            f"config: control.reverse_position = {x_flick:g} m is before control.arm_position "
            f"= {x_arm:g} m, where the switch is armed; use control.reverse_position ≥ "
            f"{x_arm:g} m, or lower control.arm_position", "control.reverse_position")
    if x_flick is None and v["control.reverse_delay"] >= v["control.hold_timeout"]:
        raise ConfigError(
            f"config: control.reverse_delay = {v['control.reverse_delay']:g} s is not shorter "
            f"than control.hold_timeout, so the pressure switch could never reverse before the "
            f"timeout; use control.reverse_delay < {v['control.hold_timeout']:g} s",
            "control.reverse_delay")
    if v["motor"] == "rotary" and v["control.home_position"] >= x_arm:
        # the rotary rammer reverses beyond x_arm; at home it goes to neutral (§7c)
        raise ConfigError(
            f"config: control.home_position = {v['control.home_position']:g} m is not below "
            f"control.arm_position = {x_arm:g} m, so the distributor would close the moment the "
            f"rammer reverses; use control.home_position < {x_arm:g} m",
            "control.home_position")


# ---- MODEL.md §8: the supply node's contradictions and the capacities from volumes

def _check_supply(v: Mapping[str, Any]) -> None:
    """The §8 parts' own checks (hydraulics.supply), as ConfigErrors naming the key."""
    from hydraulics._checks import ParameterError
    from hydraulics.supply import SupplyNode

    try:
        SupplyNode.from_config(v)
    except ParameterError as err:
        raise ConfigError(f"config: {err}", err.key) from None


def _derive_capacities(merged: dict[str, Any], given: frozenset[str]) -> None:
    """C01 = b_L V01 + b_H V_H1, C02 = b_L V02 + b_H V_H2 when the volumes are given (§8).

    Given both ways is refused, unless C0x is exactly what the volumes give (a
    configuration written out and read back carries both).
    """
    b_L, b_H = merged["linear.liquid_compressibility"], merged["linear.hose_compressibility"]
    for n in ("1", "2"):
        pipe, hose, cap = f"linear.V0{n}", f"linear.V_H{n}", f"linear.C0{n}"
        if merged[pipe] is None and merged[hose] is None:
            continue
        c = b_L * (merged[pipe] or 0.0) + b_H * (merged[hose] or 0.0)
        if cap in given and not math.isclose(merged[cap], c, rel_tol=1e-12):
            raise ConfigError(
                f"config: {cap} is given and so are the volumes {pipe}/{hose}, which give "
                f"{cap} = {c:.4g} m³/Pa; give the capacity or the volumes, not both", cap)
        if not c > 0.0:
            raise ConfigError(
                f"config: {pipe} and {hose} give {cap} = b_L·{pipe} + b_H·{hose} = {c:g} m³/Pa; "
                f"give a volume > 0 (and linear.hose_compressibility > 0 for a hose)", pipe)
        merged[cap] = c

# ---- end of §8 checks


# control.reverse_pressure, unless given: this share of the mean source pressure (MODEL.md §7b:
# the stalled rammer's p1 climbs toward p_G), so that a study over the supply pressure keeps a
# switch that can trip
REVERSE_PRESSURE_SHARE = 0.9


def _derive(merged: dict[str, Any], given: frozenset[str]) -> None:
    """Defaults that follow other keys unless given: the preset's mass, the switch pressure."""
    if "control.reverse_pressure" not in given:
        merged["control.reverse_pressure"] = REVERSE_PRESSURE_SHARE * merged["source.pressure_mean"]
    _resolve_preset(merged, given)
    _derive_capacities(merged, given)


def _resolve_preset(merged: dict[str, Any], given: frozenset[str]) -> None:
    """The calibre preset sets the projectile mass unless the mass is given.

    A mass given without a preset makes the round "custom"; a preset and a mass
    given together must agree.
    """
    preset = merged["ammunition.preset"]
    if preset == "custom":
        return
    mass = PROJECTILE_PRESETS[preset]["mass"]
    if "ammunition.projectile_mass" not in given:
        merged["ammunition.projectile_mass"] = mass
    elif merged["ammunition.projectile_mass"] != mass:
        if "ammunition.preset" in given:
            raise ConfigError(
                f"config: ammunition.projectile_mass = {merged['ammunition.projectile_mass']:g} "
                f"kg contradicts ammunition.preset = \"{preset}\" ({mass:g} kg); give one of "
                "them, or ammunition.preset = \"custom\"", "ammunition.projectile_mass")
        merged["ammunition.preset"] = "custom"


class Config(Mapping[str, Any]):
    """A validated, immutable configuration (flat keys, SI units)."""

    __slots__ = ("_values", "_given", "_auto")

    def __init__(self, values: Mapping[str, Any] | None = None):
        merged = {p.key: p.default for p in PARAMS}
        values = dict(values or {})
        if values.pop(_AUTO_NOTE, False) is True:  # a to_dict() of a resolved "auto" step
            values["solver.timestep"] = AUTO
        for key, value in values.items():
            param = _BY_KEY.get(key)
            if param is None:
                raise _unknown(key)
            merged[key] = _coerce(param, value)
        given = frozenset(values or ())
        _derive(merged, given)
        _cross_check(merged)
        self._values = merged
        self._given = given
        self._auto = merged["solver.timestep"] == AUTO

    def __getitem__(self, key: str) -> Any:
        try:
            return self._values[key]
        except KeyError:
            raise _unknown(key) from None

    def __iter__(self):
        return iter(self._values)

    def __len__(self) -> int:
        return len(self._values)

    def __repr__(self) -> str:
        changed = {k: v for k, v in self._values.items() if v != _BY_KEY[k].default}
        return f"Config({changed!r})"

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Config) and self._values == other._values

    def __hash__(self) -> int:
        return hash(tuple(self._values.items()))

    def replace(self, overrides: Mapping[str, Any] | None = None, **kw: Any) -> Config:
        """A new Config with some keys changed (``section__key=`` works as a keyword too)."""
        changes = dict(overrides or {})
        changes.update({k.replace("__", "."): v for k, v in kw.items()})
        given = set(self._given)
        # a new preset brings its mass; a new mass alone makes the round custom
        if changes.get("ammunition.preset", "custom") != "custom" \
                and "ammunition.projectile_mass" not in changes:
            given.discard("ammunition.projectile_mass")
        elif "ammunition.projectile_mass" in changes and "ammunition.preset" not in changes:
            given.discard("ammunition.preset")
        if changes.get("ammunition.preset") == "custom":
            given.add("ammunition.projectile_mass")  # the custom round keeps its mass
        new = {k: self._values[k] for k in given}
        if self._auto:  # "auto" is resolved per configuration: a changed one resolves anew
            new["solver.timestep"] = AUTO
        new.update(changes)
        return Config(new)

    @property
    def given(self) -> frozenset[str]:
        """The keys set explicitly (the others are defaults, or derived from other keys)."""
        return self._given

    @property
    def timestep_auto(self) -> bool:
        """True if solver.timestep is "auto" (or was, and is now resolved to a number)."""
        return self._auto

    def with_resolved_timestep(self, dt: float) -> Config:
        """This configuration with its "auto" step resolved to ``dt`` seconds."""
        if not self._auto:
            raise ValueError("solver.timestep is not \"auto\"")
        new = Config({**{k: self._values[k] for k in self._given}, "solver.timestep": float(dt)})
        new._auto = True
        return new

    def to_dict(self) -> dict[str, Any]:
        """Nested ``{section: {key: value}}``, as in the TOML file."""
        tree: dict[str, Any] = {}
        for key, value in self._values.items():
            *sections, name = key.split(".")
            node = tree
            for s in sections:
                node = node.setdefault(s, {})
            node[name] = value
            if key == "solver.timestep" and self._auto:
                node["timestep_auto"] = True  # the step shown was chosen by "auto"
        return tree

    def to_toml(self) -> str:
        """The configuration as TOML (all keys), loadable by :func:`load_config`."""
        tree = self.to_dict()
        lines = [f"motor = {_toml_value(tree.pop('motor'))}"]
        for section, table in tree.items():
            lines.append(f"\n[{section}]")
            for name, value in table.items():
                key = f"{section}.{name}"
                if key == _AUTO_NOTE:
                    continue
                p = _BY_KEY[key]
                unit = f"  # {p.unit}, {p.source}" if p.unit else f"  # {p.source}"
                if key == "solver.timestep" and self._auto:
                    value, unit = AUTO, (f"  # s, resolved to {value:g} s" if value != AUTO
                                         else "  # s, resolved per configuration")
                lines.append(f"{name} = {_toml_value(value)}{unit}")
        return "\n".join(lines) + "\n"


def _toml_value(value: Any) -> str:
    if value is None:  # TOML has no null: an optional key's "none"
        return '"none"'
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return f'"{value}"'
    return repr(float(value))


def parse_override(text: str) -> tuple[str, Any]:
    """``"mechanics.elevation_deg=45"`` -> ``("mechanics.elevation_deg", 45)``.

    The value is read as a TOML value; a bare word (``motor=rotary``) is a string.
    """
    if "=" not in text:
        raise ConfigError(f"--set {_echo(repr(text))} has no '='; write --set KEY=VALUE, "
                          "e.g. --set mechanics.elevation_deg=45")
    key, raw = (s.strip() for s in text.split("=", 1))
    if not key:
        raise ConfigError(f"--set {_echo(repr(text))} has no key; write --set KEY=VALUE, "
                          "e.g. --set mechanics.elevation_deg=45")
    if "\n" in raw or "\r" in raw:
        raise ConfigError(f"config: {key} has a line break in its value; give one value "
                          "per --set", key)
    if key not in _BY_KEY:
        raise _unknown(key)
    if raw == "":
        raise ConfigError(f"config: {key} has no value; write --set {key}=<value>", key)
    lowered = raw.lower()
    if lowered in ("nan", "+nan", "-nan", "inf", "+inf", "-inf", "infinity"):
        value: Any = float(lowered.replace("infinity", "inf"))
    else:
        try:
            value = tomllib.loads(f"v = {raw}")["v"]
        except tomllib.TOMLDecodeError:
            value = raw
    return key, value


# A configuration file is a regular file of at most this size (issue 9 §4: --config /dev/zero
# read until memory ran out, a FIFO blocked forever); the full key table is ~3 kB.
MAX_CONFIG_BYTES = 1 << 20


def _read_config_file(p: Path) -> str:
    """The file's text; a ConfigError for a device, a FIFO, a folder or a huge file."""
    import stat

    st = p.stat()    # FileNotFoundError, PermissionError: the caller's messages
    if stat.S_ISDIR(st.st_mode):
        raise ConfigError(f"config: cannot read {_echo(str(p))}: it is a folder; give a TOML file")
    if not stat.S_ISREG(st.st_mode):
        raise ConfigError(f"config: cannot read {_echo(str(p))}: not a regular file (a device or "
                          "a pipe); give a TOML file")
    if st.st_size > MAX_CONFIG_BYTES:
        raise ConfigError(f"config: {_echo(str(p))} is {st.st_size:,} bytes, not a configuration "
                          f"(at most {MAX_CONFIG_BYTES:,}); check the path")
    with open(p, "rb") as f:
        data = f.read(MAX_CONFIG_BYTES + 1)
    if len(data) > MAX_CONFIG_BYTES:
        raise ConfigError(f"config: {_echo(str(p))} is more than {MAX_CONFIG_BYTES:,} bytes, not "
                          "a configuration; check the path")
    return data.decode("utf-8")


def load_config(path: str | Path | None = None,
                overrides: Mapping[str, Any] | Iterable[str] | None = None) -> Config:
    """Read a TOML configuration (or the defaults) and apply overrides.

    ``overrides`` is a mapping ``{"mechanics.elevation_deg": 45}`` or a list of
    ``"KEY=VALUE"`` strings as given to ``--set``.
    """
    values: dict[str, Any] = {}
    if path is not None:
        p = Path(path)
        try:
            text = _read_config_file(p)
        except FileNotFoundError:
            raise ConfigError(f"config: cannot read {p}: no such file; check the path") from None
        except (OSError, UnicodeDecodeError) as err:
            reason = getattr(err, "strerror", None) or type(err).__name__
            raise ConfigError(f"config: cannot read {p}: {reason}; check the file") from None
        try:
            tree = tomllib.loads(text)
        except tomllib.TOMLDecodeError as err:
            raise ConfigError(f"config: {p} is not valid TOML ({err}); fix the syntax") from None
        values.update(_flatten(tree))
        for key in values:
            if key not in _BY_KEY:
                raise _unknown(key)
    if overrides:
        if isinstance(overrides, Mapping):
            items = overrides.items()
        else:
            items = (parse_override(o) for o in overrides)
        for key, value in items:
            if key not in _BY_KEY:
                raise _unknown(key)
            values[key] = value
    return Config(values)


def param(key: str) -> Param:
    """The schema entry of a key (raises ConfigError for an unknown one)."""
    try:
        return _BY_KEY[key]
    except KeyError:
        raise _unknown(key) from None
