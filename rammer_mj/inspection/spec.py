"""The inspection file: its schema, and every check on it before any work is done.

::

    title = "SPH Mod. 77 No. 4711, rammer inspection"   # optional
    config = "base.toml"          # optional: the base configuration (paths relative to this file)
    [set]                         # optional: keys that override it (SI)
    "ammunition.kind" = "projectile"

    [[run]]                       # one table per measured run
    kind = "offload"              # offload (no shell, the paper's b_D method), ram, cycle
    file = "offload.csv"
    elevation_deg = 0.0
    motor = "linear"              # optional: the configuration's
    sensors = "sensors.toml"      # optional: the sensors (noise, lag, range) that measured it
    t_offset = 0.0                # optional: the file's time at the distributor opening [s]
    t_start = 0.0                 # optional: fit only from this time [s]
    t_end = 0.9                   # optional: fit only up to this time [s]
    ignore = ["oil_temp"]         # optional: columns that are no signal
    [run.columns]                 # optional: signal = "column" where the names differ
    p1 = "P_cap"
    [run.units]                   # optional: units of columns whose header has none
    p1 = "bar"
    [run.set]                     # optional: keys that differ in this run

    [fit]
    parameters = ["b_D", "R1", "R2", "k_RAM", "dx", "f"]   # keys or symbols; default by runs
    timestep = "auto"             # or a step in s
    max_iterations = 40
    [fit.start]                   # optional start values (default: stage 1, else the config)
    [fit.bounds]                  # optional [lo, hi] (default: start / 10 … start × 10)
    [fit.noise]                   # optional noise of a signal, SI (default: the sensors file,
                                  # else estimated from the data)
    [verdict]
    elevations = [-5, 0, 15, 30, 45, 60, 75]
    samples = 32                  # draws from the fitted covariance
    seed = 0
    [acceptance]
    confidence = 0.95             # velocity inside Table 1 with this probability, each elevation
    velocity = true
    seated = true                 # seated at every elevation (needs the cycle model, MODEL.md §7)
    retention_margin_min = 1.0    # optional
"""

from __future__ import annotations

import difflib
import math
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..config import Config, ConfigError, load_config, param
from .sensors import Sensors, load_sensors
from .traces import Trace, read_trace
from .units import SIGNALS

__all__ = ["Inspection", "RunSpec", "FitSpec", "VerdictSpec", "Acceptance", "load_inspection",
           "KINDS", "DEFAULT_ELEVATIONS"]

KINDS = ("offload", "ram", "cycle")
DEFAULT_ELEVATIONS = (-5.0, 0.0, 15.0, 30.0, 45.0, 60.0, 75.0)

_TOP = ("title", "config", "set", "run", "fit", "verdict", "acceptance")
_RUN = ("name", "kind", "file", "elevation_deg", "motor", "sensors", "columns", "units",
        "ignore", "t_offset", "t_start", "t_end", "set")
_FIT = ("parameters", "start", "bounds", "noise", "timestep", "max_iterations")
_VERDICT = ("elevations", "samples", "seed")
_ACCEPT = ("confidence", "velocity", "seated", "retention_margin_min")


@dataclass
class RunSpec:
    index: int                 # 1-based, as people count
    name: str
    kind: str
    file: Path
    elevation_deg: float
    motor: str
    config: Config             # the base with this run's keys, elevation, motor and mode
    trace: Trace
    sensors: Sensors | None = None
    t_end: float | None = None

    @property
    def label(self) -> str:
        return f"run {self.index} ({self.name})"


@dataclass
class FitSpec:
    keys: list[str] | None               # None: the defaults for the runs given
    start: dict[str, float] = field(default_factory=dict)
    bounds: dict[str, tuple[float, float]] = field(default_factory=dict)
    noise: dict[str, float] = field(default_factory=dict)
    timestep: float | str = "auto"
    max_iterations: int = 40


@dataclass
class VerdictSpec:
    elevations: list[float] = field(default_factory=lambda: list(DEFAULT_ELEVATIONS))
    samples: int = 32
    seed: int = 0


@dataclass
class Acceptance:
    confidence: float = 0.95
    velocity: bool = True
    seated: bool = True
    retention_margin_min: float | None = None


@dataclass
class Inspection:
    path: Path | None
    title: str
    base: Config
    runs: list[RunSpec]
    fit: FitSpec
    verdict: VerdictSpec
    acceptance: Acceptance

    @property
    def motors(self) -> list[str]:
        return sorted({r.motor for r in self.runs})


def _unknown(where: str, key: str, allowed) -> ConfigError:
    near = difflib.get_close_matches(key, list(allowed), n=1, cutoff=0.5)
    hint = f"did you mean {near[0]}?" if near else f"use {', '.join(allowed)}"
    return ConfigError(f"{where}: unknown key {key}; {hint}")


def _check_keys(where: str, table: Mapping[str, Any], allowed, prefix: str = "") -> None:
    for k in table:
        if k not in allowed:
            raise _unknown(where, prefix + k, [prefix + a for a in allowed])


def _flatten(tree: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """``{"linear": {"R1": 1}}`` and ``{"linear.R1": 1}`` alike -> ``{"linear.R1": 1}``."""
    out: dict[str, Any] = {}
    for k, v in tree.items():
        if isinstance(v, Mapping):
            out.update(_flatten(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


def _number(where: str, key: str, v: Any, fix: str, lo: float | None = None,
            lo_open: bool = False) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(float(v)):
        raise ConfigError(f"{where}: {key} = {v!r} is not a finite number; {fix}")
    x = float(v)
    if lo is not None and (x < lo or (lo_open and x == lo)):
        raise ConfigError(f"{where}: {key} = {v!r} is out of range; {fix}")
    return x


def _table(where: str, tree: Mapping[str, Any], key: str) -> dict[str, Any]:
    v = tree.get(key, {})
    if not isinstance(v, Mapping):
        raise ConfigError(f"{where}: {key} must be a table ([{key}] with key = value lines)")
    return dict(v)


def _config(where: str, path: Path | None, overrides: Mapping[str, Any],
            base: Config | None = None) -> Config:
    try:
        if base is None:
            return load_config(path, dict(overrides))
        return base.replace(dict(overrides))
    except ConfigError as err:
        raise ConfigError(f"{where}: {str(err).removeprefix('config: ')}", err.key) from None


def _run(where_file: str, i: int, tree: Any, base: Config, root: Path) -> RunSpec:
    where = f"{where_file}: run {i}"
    if not isinstance(tree, Mapping):
        raise ConfigError(f"{where}: each run must be a table ([[run]] with kind, file, ...)")
    _check_keys(where, tree, _RUN)
    kind = tree.get("kind")
    if kind not in KINDS:
        raise ConfigError(f"{where}: kind = {kind!r}; use one of "
                          + ", ".join(f'"{k}"' for k in KINDS))
    name = tree.get("name", f"{kind}")
    if not isinstance(name, str) or not name.strip():
        raise ConfigError(f"{where}: name = {name!r} must be a non-empty text in quotes")
    where = f"{where_file}: run {i} ({name})"
    if "file" not in tree or not isinstance(tree["file"], str):
        raise ConfigError(f"{where}: give file = \"<measured CSV>\"")
    if "elevation_deg" not in tree:
        raise ConfigError(f"{where}: give the elevation of the run, elevation_deg = <degrees>")
    p = param("mechanics.elevation_deg")
    elev = _number(where, "elevation_deg", tree["elevation_deg"], f"use {p.range_text()}")
    if not p.lo <= elev <= p.hi:
        raise ConfigError(f"{where}: elevation_deg = {elev:g} is out of range; use "
                          f"{p.range_text()}")
    motor = tree.get("motor", base["motor"])
    if motor not in param("motor").choices:
        raise ConfigError(f"{where}: motor = {motor!r}; use \"linear\" or \"rotary\"")
    run_set = _flatten(_table(where, tree, "set"))
    for k in ("mechanics.elevation_deg", "motor", "control.mode"):
        if k in run_set:
            raise ConfigError(f"{where}: set.{k}: give the run's "
                              + {"mechanics.elevation_deg": "elevation_deg", "motor": "motor",
                                 "control.mode": "kind"}[k] + " instead")
    mode = "cycle" if kind == "cycle" else "ram"
    cfg = _config(f"{where}: set", None, {**run_set, "mechanics.elevation_deg": elev,
                                          "motor": motor, "control.mode": mode}, base)
    sensors = None
    if "sensors" in tree:
        if not isinstance(tree["sensors"], str):
            raise ConfigError(f"{where}: sensors = {tree['sensors']!r} must be a file name in "
                              "quotes")
        sensors = load_sensors(root / tree["sensors"])
    t_offset = _number(where, "t_offset", tree.get("t_offset", 0.0), "use a time in s")
    t_start = _number(where, "t_start", tree.get("t_start", 0.0), "use a time ≥ 0 s", 0.0)
    t_end = None
    if "t_end" in tree:
        t_end = _number(where, "t_end", tree["t_end"], "use a time > 0 s", 0.0, True)
        if t_end <= t_start:
            raise ConfigError(f"{where}: t_end = {t_end:g} s is not after t_start = "
                              f"{t_start:g} s; give t_end > t_start")
    ignore = tree.get("ignore", [])
    if not isinstance(ignore, list) or not all(isinstance(c, str) for c in ignore):
        raise ConfigError(f"{where}: ignore = {ignore!r} must be a list of column names, "
                          "e.g. [\"oil_temp\"]")
    trace = read_trace(root / tree["file"], where=where, columns=_table(where, tree, "columns"),
                       units=_table(where, tree, "units"), ignore=ignore, t_offset=t_offset,
                       t_start=t_start, t_end=t_end)
    if len(trace.channels) == 0:
        raise ConfigError(f"{where}: {trace.path.name} has a time column and no signal; "
                          f"measure at least one of {', '.join(s for s in SIGNALS if s != 't')}")
    if kind == "offload" and ({"x_shell", "v_shell"} & set(trace.channels)):
        raise ConfigError(f"{where}: an off-load run has no shell, but {trace.path.name} has a "
                          "shell signal; list it in ignore or use kind = \"ram\"")
    return RunSpec(i, name, kind, root / tree["file"], elev, motor, cfg, trace, sensors, t_end)


def _fit(where: str, tree: Mapping[str, Any]) -> FitSpec:
    _check_keys(where, tree, _FIT, "fit.")
    keys = tree.get("parameters")
    if keys is not None and (not isinstance(keys, list) or not keys
                             or not all(isinstance(k, str) for k in keys)):
        raise ConfigError(f"{where}: fit.parameters = {keys!r} must be a list of keys, e.g. "
                          "[\"linear.damping\", \"k_RAM\"]")
    if keys is not None and len(set(keys)) != len(keys):
        dup = next(k for k in keys if keys.count(k) > 1)
        raise ConfigError(f"{where}: fit.parameters names {dup} twice; name it once")
    start = {}
    for k, v in _flatten(_table(where, tree, "start")).items():
        start[k] = _number(where, f"fit.start.{k}", v, "use a number in SI units")
    bounds = {}
    for k, v in _flatten(_table(where, tree, "bounds")).items():
        if (not isinstance(v, list) or len(v) != 2
                or any(isinstance(b, bool) or not isinstance(b, (int, float))
                       or not math.isfinite(float(b)) for b in v)):
            raise ConfigError(f"{where}: fit.bounds.{k} = {v!r} must be [lo, hi], two numbers")
        bounds[k] = (float(v[0]), float(v[1]))
    noise = {}
    for k, v in _flatten(_table(where, tree, "noise")).items():
        if k not in SIGNALS or k == "t":
            raise ConfigError(f"{where}: fit.noise.{k}: not a signal; use one of "
                              + ", ".join(s for s in SIGNALS if s != "t"))
        noise[k] = _number(where, f"fit.noise.{k}", v, "use a standard deviation > 0 in SI "
                           "units", 0.0, True)
    ts = tree.get("timestep", "auto")
    if ts != "auto":
        ts = _number(where, "fit.timestep", ts, "use \"auto\" or a step in s, e.g. 2e-4",
                     0.0, True)
    it = tree.get("max_iterations", 40)
    if isinstance(it, bool) or not isinstance(it, int) or it < 1:
        raise ConfigError(f"{where}: fit.max_iterations = {it!r}; use a whole number ≥ 1")
    return FitSpec(keys, start, bounds, noise, ts, it)


def _verdict(where: str, tree: Mapping[str, Any]) -> VerdictSpec:
    _check_keys(where, tree, _VERDICT, "verdict.")
    out = VerdictSpec()
    if "elevations" in tree:
        el = tree["elevations"]
        if not isinstance(el, list):
            raise ConfigError(f"{where}: verdict.elevations must be a list of degrees, "
                              "e.g. [-5, 0, 30, 75] ([] for no verdict)")
        p = param("mechanics.elevation_deg")
        out.elevations = []
        for e in el:
            x = _number(where, "verdict.elevations", e, f"use {p.range_text()}")
            if not p.lo <= x <= p.hi:
                raise ConfigError(f"{where}: verdict.elevations: {x:g} is out of range; use "
                                  f"{p.range_text()}")
            out.elevations.append(x)
    for k, lo in (("samples", 0), ("seed", 0)):
        if k in tree:
            v = tree[k]
            if isinstance(v, bool) or not isinstance(v, int) or v < lo:
                raise ConfigError(f"{where}: verdict.{k} = {v!r}; use a whole number ≥ {lo}")
            setattr(out, k, v)
    return out


def _acceptance(where: str, tree: Mapping[str, Any]) -> Acceptance:
    _check_keys(where, tree, _ACCEPT, "acceptance.")
    out = Acceptance()
    if "confidence" in tree:
        c = _number(where, "acceptance.confidence", tree["confidence"],
                    "use a probability between 0.5 and 0.999", 0.5)
        if c >= 1:
            raise ConfigError(f"{where}: acceptance.confidence = {c:g} is out of range; use a "
                              "probability between 0.5 and 0.999")
        out.confidence = c
    for k in ("velocity", "seated"):
        if k in tree:
            if not isinstance(tree[k], bool):
                raise ConfigError(f"{where}: acceptance.{k} = {tree[k]!r}; use true or false")
            setattr(out, k, tree[k])
    if "retention_margin_min" in tree:
        out.retention_margin_min = _number(where, "acceptance.retention_margin_min",
                                           tree["retention_margin_min"],
                                           "use a ratio > 0 (1: just held)", 0.0, True)
    return out


def load_inspection(source: str | Path | Mapping[str, Any],
                    base_dir: str | Path | None = None) -> Inspection:
    """Read and check an inspection file (or an already parsed one) and its measured runs."""
    if isinstance(source, Mapping):
        tree, path = dict(source), None
        root = Path(base_dir) if base_dir is not None else Path.cwd()
        where = "inspection"
    else:
        path = Path(source)
        root = Path(base_dir) if base_dir is not None else path.parent
        where = f"inspection {path}"
        try:
            tree = tomllib.loads(path.read_text(encoding="utf-8"))
        except FileNotFoundError:
            raise ConfigError(f"{where}: no such file; check the path") from None
        except (OSError, UnicodeDecodeError) as err:
            raise ConfigError(f"{where}: cannot read it "
                              f"({getattr(err, 'strerror', None) or err}); check the file") \
                from None
        except tomllib.TOMLDecodeError as err:
            raise ConfigError(f"{where} is not valid TOML ({err}); fix the syntax") from None
    _check_keys(where, tree, _TOP)
    title = tree.get("title", path.stem if path else "inspection")
    if not isinstance(title, str):
        raise ConfigError(f"{where}: title = {title!r} must be a text in quotes")
    cfg_path = tree.get("config")
    if cfg_path is not None and not isinstance(cfg_path, str):
        raise ConfigError(f"{where}: config = {cfg_path!r} must be a file name in quotes")
    base = _config(f"{where}: set" if "set" in tree else where,
                   root / cfg_path if cfg_path else None, _flatten(_table(where, tree, "set")))
    runs_tree = tree.get("run")
    if not runs_tree:
        raise ConfigError(f"{where}: no measured run; add a [[run]] table with kind, file and "
                          "elevation_deg")
    if not isinstance(runs_tree, list):
        raise ConfigError(f"{where}: run must be an array of tables: write [[run]], not [run]")
    runs = [_run(where, i, t, base, root) for i, t in enumerate(runs_tree, start=1)]
    named = [isinstance(t, Mapping) and "name" in t for t in runs_tree]
    names = [r.name for r in runs]
    for r, given in zip(runs, named, strict=True):
        if names.count(r.name) > 1:
            if given:
                raise ConfigError(f"{where}: two runs are named {r.name!r}; give each run its "
                                  "own name = \"...\"")
            r.name = f"{r.kind} {r.index}"   # two unnamed runs of one kind
    fit = _fit(where, _table(where, tree, "fit"))
    verdict = _verdict(where, _table(where, tree, "verdict"))
    acceptance = _acceptance(where, _table(where, tree, "acceptance"))
    return Inspection(path, title, base, runs, fit, verdict, acceptance)
