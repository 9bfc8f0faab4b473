"""The measurement model: what a sensor makes of a trial's signal.

A sensor samples its signal at its rate, after (for a turbine flow meter) a
first-order lag; it adds Gaussian noise, clips the reading to its range (a
pressure transducer saturates) and quantises it to its resolution.  The
deterministic part (:func:`observe`: lag and sampling) is what the fit applies
to its simulated traces; :func:`measure` adds the random part, reproducibly for
a seed (each signal draws from its own stream, so adding a sensor leaves the
others' noise unchanged).

The sensors file (TOML, SI numbers; ``unit`` is what measured.csv is written in)::

    seed = 1                 # noise seed
    rate = 1000.0            # Hz, every sensor's default sample rate
    [p1]                     # one table per measured signal (see units.SIGNALS)
    noise = 1.5e4            # Pa, standard deviation of the Gaussian noise
    resolution = 2e3         # Pa, quantisation step (0: none)
    range = [0.0, 6e6]       # Pa, the transducer's range; readings are clipped to it
    unit = "MPa"
    [q_supply]
    lag = 0.03               # s, first-order time constant (turbine flow meter)
    rate = 200.0
"""

from __future__ import annotations

import difflib
import math
import tomllib
import zlib
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..config import ConfigError
from .units import SI_UNIT, SIGNALS, unit_factor, unit_fix

__all__ = ["Sensor", "Sensors", "load_sensors", "sensors_from_dict", "observe", "lag_filter",
           "measure", "measured_csv", "write_measured", "sample_times", "MEASURED_CSV"]

MEASURED_CSV = "measured.csv"
DEFAULT_RATE = 1000.0  # Hz
_SENSOR_KEYS = ("rate", "noise", "resolution", "range", "lag", "unit")


@dataclass(frozen=True)
class Sensor:
    """One sensor (SI units; ``unit`` is the unit its readings are written in)."""

    signal: str
    rate: float = DEFAULT_RATE      # Hz
    noise: float = 0.0              # standard deviation, the signal's SI unit
    resolution: float = 0.0         # quantisation step (0: none)
    range: tuple[float, float] | None = None
    lag: float = 0.0                # s, first-order time constant
    unit: str = ""

    @property
    def sigma(self) -> float:
        """Standard deviation of a reading's error: noise and quantisation (Δ²/12)."""
        return math.sqrt(self.noise ** 2 + self.resolution ** 2 / 12.0)

    def saturated(self, y: np.ndarray) -> np.ndarray:
        """Readings at the range's limits (within half a resolution step): no information."""
        if self.range is None:
            return np.zeros(np.shape(y), dtype=bool)
        lo, hi = self.range
        tol = 0.5 * self.resolution + 1e-12 * max(abs(lo), abs(hi), 1.0)
        return (y <= lo + tol) | (y >= hi - tol)

    def describe(self) -> str:
        """In people's words, e.g. 'p1 at 1000 Hz, noise 15 kPa, step 2 kPa, range 0–6 MPa'."""
        unit = self.unit or SI_UNIT[SIGNALS[self.signal]]
        f = unit_factor(self.signal, unit) or 1.0
        parts = [f"{self.signal} at {self.rate:g} Hz"]
        if self.noise:
            parts.append(f"noise {self.noise / f:.3g} {unit}")
        if self.resolution:
            parts.append(f"step {self.resolution / f:.3g} {unit}")
        if self.range is not None:
            parts.append(f"range {self.range[0] / f:g}–{self.range[1] / f:g} {unit}")
        if self.lag:
            parts.append(f"lag {self.lag * 1e3:g} ms")
        return ", ".join(parts)


@dataclass(frozen=True)
class Sensors:
    sensors: dict[str, Sensor]
    seed: int = 0
    source: str = ""

    def __contains__(self, signal: str) -> bool:
        return signal in self.sensors

    def __getitem__(self, signal: str) -> Sensor:
        return self.sensors[signal]


def _num(where: str, key: str, value: Any, lo: float, lo_open: bool, fix: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(f"{where}: {key} = {value!r} is not a number; {fix}")
    x = float(value)
    if not math.isfinite(x) or x < lo or (lo_open and x == lo):
        raise ConfigError(f"{where}: {key} = {value!r} is out of range; {fix}")
    return x


def sensors_from_dict(tree: Mapping[str, Any], where: str = "sensors") -> Sensors:
    """Validate a parsed sensors file (see the module docstring)."""
    seed = tree.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ConfigError(f"{where}: seed = {seed!r} must be a whole number ≥ 0")
    rate = _num(where, "rate", tree.get("rate", DEFAULT_RATE), 0.0, True,
                "use a sample rate > 0 Hz")
    sensors: dict[str, Sensor] = {}
    for name, table in tree.items():
        if name in ("seed", "rate"):
            continue
        if name not in SIGNALS or name == "t":
            near = difflib.get_close_matches(name, [s for s in SIGNALS if s != "t"], n=1)
            hint = f"did you mean [{near[0]}]?" if near else \
                f"use one of {', '.join(s for s in SIGNALS if s != 't')}"
            raise ConfigError(f"{where}: [{name}] is not a signal that can be measured; {hint}")
        if not isinstance(table, Mapping):
            raise ConfigError(f"{where}: {name} must be a table ([{name}] with rate, noise, ...)")
        for key in table:
            if key not in _SENSOR_KEYS:
                near = difflib.get_close_matches(key, _SENSOR_KEYS, n=1)
                hint = f"did you mean {name}.{near[0]}?" if near else \
                    f"use {', '.join(_SENSOR_KEYS)}"
                raise ConfigError(f"{where}: unknown key {name}.{key}; {hint}")
        si = SI_UNIT[SIGNALS[name]]
        kw: dict[str, Any] = {"signal": name}
        kw["rate"] = _num(where, f"{name}.rate", table.get("rate", rate), 0.0, True,
                          "use a sample rate > 0 Hz")
        for key, what in (("noise", f"a standard deviation ≥ 0 {si}"),
                          ("resolution", f"a quantisation step ≥ 0 {si} (0: none)"),
                          ("lag", "a time constant ≥ 0 s")):
            kw[key] = _num(where, f"{name}.{key}", table.get(key, 0.0), 0.0, False, f"use {what}")
        if "range" in table:
            r = table["range"]
            if (not isinstance(r, list) or len(r) != 2
                    or any(isinstance(v, bool) or not isinstance(v, (int, float)) for v in r)
                    or not all(math.isfinite(float(v)) for v in r)
                    or not float(r[0]) < float(r[1])):
                raise ConfigError(f"{where}: {name}.range = {r!r} must be [lo, hi] with lo < hi, "
                                  f"in {si}")
            kw["range"] = (float(r[0]), float(r[1]))
        unit = table.get("unit", si)
        if not isinstance(unit, str) or unit_factor(name, unit) is None:
            raise ConfigError(f"{where}: {name}.unit: "
                              + (unit_fix(name, unit) if isinstance(unit, str)
                                 else f"{unit!r} must be a unit in quotes"))
        kw["unit"] = unit
        sensors[name] = Sensor(**kw)
    if not sensors:
        raise ConfigError(f"{where}: no sensor is defined; add a table per measured signal, "
                          "e.g. [p1] noise = 1.5e4")
    return Sensors(sensors, int(seed), where)


def load_sensors(path: str | Path) -> Sensors:
    """Read and validate a sensors file."""
    p = Path(path)
    where = f"sensors {p}"
    try:
        tree = tomllib.loads(p.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ConfigError(f"{where}: no such file; check the path") from None
    except (OSError, UnicodeDecodeError) as err:
        raise ConfigError(f"{where}: cannot read it ({getattr(err, 'strerror', None) or err}); "
                          "check the file") from None
    except tomllib.TOMLDecodeError as err:
        raise ConfigError(f"{where} is not valid TOML ({err}); fix the syntax") from None
    return sensors_from_dict(tree, where)


def lag_filter(t: np.ndarray, u: np.ndarray, tau: float) -> np.ndarray:
    """First-order lag τ ẏ = u − y, y(0) = 0 (the meter at rest before the start).

    Exact for u linear between samples on a uniform grid: over a step h,
    y₁ = a y₀ + (1 − a) u₀ + (u₁ − u₀)(1 − τ(1 − a)/h), a = e^(−h/τ).
    """
    u = np.asarray(u, dtype=float)
    if tau <= 0 or len(u) < 2:
        return u.copy()
    from scipy.signal import lfilter

    h = float(t[1] - t[0])
    a = math.exp(-h / tau)
    b0 = 1.0 - tau * (1.0 - a) / h            # on u₁
    b1 = (1.0 - a) - b0                         # on u₀
    y0 = 0.0
    # y[0] = y0; y[k] = a y[k-1] + b0 u[k] + b1 u[k-1] for k ≥ 1
    y = np.empty_like(u)
    y[0] = y0
    y[1:] = lfilter([b0, b1], [1.0, -a], u[1:], zi=[a * y0 + b1 * u[0]])[0]
    return y


def sample_times(rate: float, t_end: float) -> np.ndarray:
    """The sensor's sample times k/rate in [0, t_end]."""
    n = int(math.floor(t_end * rate + 1e-9)) + 1
    return np.arange(n) / rate


def observe(t: np.ndarray, y: np.ndarray, sensor: Sensor | None,
            t_samples: np.ndarray) -> np.ndarray:
    """The sensor's noise-free reading of the signal ``y(t)`` at ``t_samples`` (lag, sampling).

    Beyond the end of ``t`` the last value is held.
    """
    if sensor is not None and sensor.lag > 0:
        y = lag_filter(t, y, sensor.lag)
    return np.interp(t_samples, t, y)


def measure(series: Mapping[str, np.ndarray], sensors: Sensors,
            seed: int | None = None) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Readings ``{signal: (t, y)}`` (SI) of a trial's series by the sensors.

    Noise, clipping and quantisation follow :func:`observe`; the same seed gives
    the same readings.
    """
    seed = sensors.seed if seed is None else seed
    t = np.asarray(series["t"], dtype=float)
    out = {}
    for name, s in sensors.sensors.items():
        if name not in series:
            raise ConfigError(f"{sensors.source}: the trial has no signal {name}; drop [{name}]")
        ts = sample_times(s.rate, float(t[-1]))
        y = observe(t, np.asarray(series[name], dtype=float), s, ts)
        rng = np.random.default_rng([seed, zlib.crc32(name.encode())])
        if s.noise > 0:
            y = y + rng.normal(0.0, s.noise, size=y.shape)
        if s.range is not None:
            y = np.clip(y, *s.range)
        if s.resolution > 0:
            y = np.round(y / s.resolution) * s.resolution
        out[name] = (ts, y)
    return out


def measured_csv(readings: Mapping[str, tuple[np.ndarray, np.ndarray]], sensors: Sensors,
                 comment: str = "") -> str:
    """The readings as a measured CSV: one row per sample time of any sensor.

    A sensor slower than the fastest leaves its cell empty where it took no
    sample; each header cell carries its unit.
    """
    names = list(readings)
    keys = {n: np.round(readings[n][0] * 1e9).astype(np.int64) for n in names}
    all_t = np.unique(np.concatenate(list(keys.values())))
    lines = [f"# {line}" for line in comment.splitlines() if line.strip()]
    for n in names:
        lines.append(f"# sensor {sensors[n].describe()}")
    lines.append(",".join(["t [s]"] + [f"{n} [{sensors[n].unit}]" for n in names]))
    cols = []
    for n in names:
        f = unit_factor(n, sensors[n].unit)
        pos = np.searchsorted(all_t, keys[n])
        cells = np.full(all_t.shape, "", dtype=object)
        # %.7g keeps a 16-bit reading exact in any of the allowed units
        cells[pos] = [f"{v / f:.7g}" for v in readings[n][1]]
        cols.append(cells)
    for i, tk in enumerate(all_t):
        lines.append(",".join([f"{tk * 1e-9:.9g}"] + [c[i] for c in cols]))
    return "\n".join(lines) + "\n"


def write_measured(result, sensors: Sensors, out: str | Path, seed: int | None = None) -> Path:
    """The trial's readings as the file ``out/measured.csv`` (a folder of its own)."""
    from ..output import write_files

    return write_files(out, {MEASURED_CSV: render_measured(result, sensors, seed)})


def render_measured(result, sensors: Sensors, seed: int | None = None) -> str:
    """``rammer-mj trial --measure``: the text of measured.csv, the trial's readings."""
    s = result.summary
    j = result.config["mechanics.elevation_deg"]
    comment = (f"measured by rammer-mj trial --measure {sensors.source.removeprefix('sensors ')} "
               f"(seed {sensors.seed if seed is None else seed}) from a {s['engine']} trial: "
               f"{s['motor']} motor, elevation {j:g}°, {s['reason']}\n"
               "t = 0 is the distributor opening; SI numbers in the configuration, people's units "
               "here")
    return measured_csv(measure(result.series, sensors, seed), sensors, comment)
