"""Scripted studies: parameter grids and Monte Carlo over configuration keys (issue 5).

A *study* is a base configuration and a list of trials, each trial the
inputs that differ from the base (``{"mechanics.elevation_deg": 35.0,
"motor": "rotary"}``).  A grid is the Cartesian product of value lists; a
Monte Carlo study draws each varied key from a distribution, reproducibly for
a seed.  Every trial runs :func:`rammer_mj.run_trial` and gives one row: its
index, the varied inputs, the trial's summary keys (without the nested
config) and an ``error`` column (empty unless the trial failed).

Rows go to ``results.csv`` as trials finish, one flushed line each, so an
interrupted sweep keeps every finished row and ``resume=True`` runs only the
trials that are missing (a trial is identified by its index and inputs, which
``study.json`` records).  When the study is complete, ``results.csv`` is
rewritten in index order, ``results.parquet`` is written if pyarrow is
installed, and ``sweep.png`` plots the study; those files are written
atomically.

Python::

    from rammer_mj.sweep import sweep, grid, monte_carlo
    table = sweep(cfg, {"mechanics.elevation_deg": "0:70:5", "motor": ["linear", "rotary"]},
                  out="rammer-runs/elevation")
    table = sweep(cfg, monte_carlo({"linear.R1": "normal(2.2e11,1e10)"}, 200, seed=1))

Command line: ``rammer-mj sweep --vary KEY=SPEC ... [--samples N --seed S]``,
see :func:`register`.
"""

from __future__ import annotations

import csv
import io
import itertools
import json
import math
import os
import re
import signal
import sys
import time
import zlib
from collections.abc import Callable, Iterable, Mapping, Sequence
from concurrent.futures import CancelledError, Executor, as_completed
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .config import PARAMS, Config, ConfigError, load_config, param, parse_override
from .results import TABLE1_SEPARATE_PROJECTILE, write_atomic

__all__ = [
    "SUMMARY_COLUMNS",
    "Choice",
    "Normal",
    "Study",
    "SweepError",
    "Uniform",
    "grid",
    "monte_carlo",
    "parse_vary",
    "register",
    "sweep",
    "wilson_interval",
]

# The summary keys of a trial that become columns (results.make_result, less "config").
SUMMARY_COLUMNS = (
    "engine", "motor", "rammed", "reason", "verdict", "t_ram", "v_shell_end", "v_rammer_end",
    "t_engage", "p1_max", "p2_max", "p1_mean_steady", "p2_mean_steady", "q_supply_mean",
    "v_shell_max", "cavitation", "t_end", "steps",
)
_STR_COLUMNS = {"engine", "motor", "reason", "verdict", "error"}
_BOOL_COLUMNS = {"rammed", "cavitation"}
_INT_COLUMNS = {"index", "steps"}

RESULTS_CSV = "results.csv"
RESULTS_PARQUET = "results.parquet"
STUDY_JSON = "study.json"
SWEEP_PNG = "sweep.png"

_MAX_TRIALS = 1_000_000
_VARY_FORMS = ("KEY=a:b:step (inclusive end), KEY=v1,v2,... or, with --samples, "
               "KEY=normal(mu,sd), uniform(a,b) or choice(v1,v2,...)")


class SweepError(RuntimeError):
    """The sweep could not go on (not a trial's failure, which is a row)."""


# --------------------------------------------------------------------------------------------
# Distributions


@dataclass(frozen=True)
class Normal:
    mu: float
    sd: float

    def draw(self, rng, n: int) -> list[float]:
        return [float(x) for x in rng.normal(self.mu, self.sd, n)]

    def __str__(self) -> str:
        return f"normal({self.mu!r},{self.sd!r})"


@dataclass(frozen=True)
class Uniform:
    lo: float
    hi: float

    def draw(self, rng, n: int) -> list[float]:
        return [float(x) for x in rng.uniform(self.lo, self.hi, n)]

    def __str__(self) -> str:
        return f"uniform({self.lo!r},{self.hi!r})"


@dataclass(frozen=True)
class Choice:
    values: tuple

    def draw(self, rng, n: int) -> list[Any]:
        return [self.values[int(i)] for i in rng.integers(0, len(self.values), n)]

    def __str__(self) -> str:
        return "choice(" + ",".join(str(v) for v in self.values) + ")"


Distribution = Normal | Uniform | Choice
_DISTRIBUTIONS = ("normal", "uniform", "choice")
_DIST_RE = re.compile(r"^\s*([A-Za-z_][\w]*)\s*\((.*)\)\s*$", re.S)


# --------------------------------------------------------------------------------------------
# Parsing --vary


def _vary_error(text: str, problem: str, fix: str) -> ConfigError:
    return ConfigError(f"--vary {text}: {problem}; {fix}")


def _key_of(text: str, key: str):
    try:
        return param(key)
    except ConfigError as err:
        msg = str(err).removeprefix("config: ")
        raise ConfigError(f"--vary {text}: {msg}", key) from None


def _number(text: str, key: str, raw: str) -> float:
    try:
        x = float(raw)
    except ValueError:
        raise _vary_error(text, f"{raw.strip()!r} is not a number",
                          f"{key} takes {param(key).range_text()}") from None
    if not math.isfinite(x):
        raise _vary_error(text, f"{raw.strip()!r} is not finite",
                          f"{key} takes {param(key).range_text()}")
    return x


def _value(text: str, key: str, raw: str) -> Any:
    """One listed value for ``key``, typed by the key's kind (range checks are the trial's)."""
    p = param(key)
    raw = raw.strip()
    if raw == "":
        raise _vary_error(text, "an empty value", "write the values separated by commas, "
                          "e.g. 0.10,0.15,0.20")
    if p.kind == "float":
        return _number(text, key, raw)
    if p.kind == "bool":
        low = raw.lower()
        if low in ("true", "false"):
            return low == "true"
        raise _vary_error(text, f"{raw!r} is not true/false", f"write {key}=true,false")
    value = parse_override(f"{key}={raw}")[1]
    if value not in p.choices:
        near = [c for c in p.choices if c.startswith(str(value)[:2])]
        hint = f"did you mean {near[0]}? " if near else ""
        raise _vary_error(text, f"{value!r} is not a {key}", f"{hint}use {p.range_text()}")
    return value


def _clean(x: float) -> float:
    """Round a grid value to 12 significant digits (0.1 + 2·0.1 is 0.3)."""
    return float(f"{x:.12g}")


def _range(text: str, key: str, spec: str) -> list[float]:
    p = param(key)
    parts = spec.split(":")
    if p.kind != "float":
        example = ",".join(str(c) for c in p.choices) if p.choices else "true,false"
        raise _vary_error(text, f"a:b:step needs a numeric key, and {key} takes "
                          f"{p.range_text()}", f"list the values: {key}={example}")
    if len(parts) != 3:
        raise _vary_error(text, f"{spec!r} is not a:b:step",
                          f"write start:end:step (end included), e.g. {key}=0:70:5")
    a, b, step = (_number(text, key, s) for s in parts)
    if not all(math.isfinite(v) for v in (a, b, step)):
        raise _vary_error(text, "the range is not finite", "use finite numbers")
    if step != 0 and not math.isfinite((b - a) / step):
        raise _vary_error(text, f"{a:g}:{b:g}:{step:g} has too many values", "use a larger step")
    if step == 0 or (b - a) / step < 0:
        good = (abs(step) or 1.0) * (1 if b >= a else -1)
        raise _vary_error(text, f"step {step:g} does not go from {a:g} to {b:g}",
                          f"give the step the sign of end - start, e.g. {key}={a:g}:{b:g}:{good:g}")
    n = int(math.floor((b - a) / step + 1e-9)) + 1
    if n > _MAX_TRIALS:
        raise _vary_error(text, f"{n} values", "use a larger step")
    return [_clean(a + i * step) for i in range(n)]


def _distribution(text: str, key: str, name: str, args: str) -> Distribution:
    p = param(key)
    if name not in _DISTRIBUTIONS:
        raise _vary_error(text, f"unknown distribution {name!r}",
                          "use normal(mu,sd), uniform(a,b) or choice(v1,v2,...)")
    raw = [s for s in args.split(",")]
    if name == "choice":
        values = tuple(_value(text, key, s) for s in raw)
        return Choice(values)
    if p.kind != "float":
        raise _vary_error(text, f"{name}() needs a numeric key, and {key} takes {p.range_text()}",
                          f"use {key}=choice({','.join(map(str, p.choices)) or 'true,false'})")
    if len(raw) != 2:
        form = "normal(mu,sd)" if name == "normal" else "uniform(a,b)"
        raise _vary_error(text, f"{name}() takes 2 numbers, not {len(raw)}", f"write {form}")
    x, y = (_number(text, key, s) for s in raw)
    if not (math.isfinite(x) and math.isfinite(y)):
        raise _vary_error(text, "the parameters are not finite", "use finite numbers")
    if name == "normal":
        if y < 0:
            raise _vary_error(text, f"the standard deviation {y:g} is negative",
                              "use sd ≥ 0")
        return Normal(x, y)
    if y < x:
        raise _vary_error(text, f"uniform({x:g},{y:g}) has its bounds reversed",
                          f"write uniform({y:g},{x:g})")
    return Uniform(x, y)


def parse_vary(text: str) -> tuple[str, list[Any] | Distribution]:
    """``"KEY=SPEC"`` -> ``(key, [values])`` for a grid or ``(key, Distribution)``.

    SPEC is ``a:b:step`` (end included), ``v1,v2,...`` (one value is fine),
    ``normal(mu,sd)``, ``uniform(a,b)`` or ``choice(v1,v2,...)``.  Unknown keys,
    bad syntax and unknown distributions raise :class:`ConfigError`; whether a
    value is in its key's range is each trial's own check (a failing trial is
    an error row).
    """
    if "=" not in text:
        raise ConfigError(f"--vary {text}: no '='; write {_VARY_FORMS}, "
                          "e.g. --vary mechanics.elevation_deg=0:70:5")
    key, spec = (s.strip() for s in text.split("=", 1))
    if not key:
        raise _vary_error(text, "no key before '='", "see `rammer-mj keys` for the keys")
    _key_of(text, key)
    if not spec:
        raise _vary_error(text, "no values after '='", f"write {_VARY_FORMS}")
    m = _DIST_RE.match(spec)
    if m:
        return key, _distribution(text, key, m.group(1).lower(), m.group(2))
    if "(" in spec or ")" in spec:
        raise _vary_error(text, f"{spec!r} is not a distribution",
                          "write normal(mu,sd), uniform(a,b) or choice(v1,v2,...)")
    if ":" in spec:
        return key, _range(text, key, spec)
    return key, [_value(text, key, s) for s in spec.split(",")]


# --------------------------------------------------------------------------------------------
# Studies


def _normalize(key: str, value: Any) -> Any:
    """A trial input as rows hold it: float keys as float, numpy scalars as Python values."""
    p = param(key)
    if hasattr(value, "item") and not isinstance(value, (str, bytes)):
        value = value.item()
    if p.kind == "float" and isinstance(value, (int, float)) and not isinstance(value, bool):
        return float(value)
    return value


def _as_values(key: str, spec: Any) -> list[Any]:
    if isinstance(spec, str):
        k, vals = parse_vary(f"{key}={spec}")
        if not isinstance(vals, list):
            raise ConfigError(f"--vary {key}={spec}: a distribution in a grid; "
                              "draw samples with monte_carlo(...) (--samples N) instead")
        return vals
    if isinstance(spec, (Normal, Uniform, Choice)):
        raise ConfigError(f"grid: {key} has a distribution; use monte_carlo(...) for samples")
    if isinstance(spec, Iterable):
        vals = list(spec)
    else:
        vals = [spec]
    if not vals:
        raise ConfigError(f"grid: {key} has no values; give at least one")
    return vals


def grid(vary: Mapping[str, Any]) -> list[dict[str, Any]]:
    """The Cartesian product of value lists, the last key varying fastest.

    Each value is a list (``[0, 35, 70]``), a range, or a spec string as
    ``--vary`` takes it (``"0:70:5"``, ``"linear,rotary"``).
    """
    param_keys = [k for k in vary]
    for k in param_keys:
        _key_of(f"{k}=...", k)
    lists = [[_normalize(k, v) for v in _as_values(k, vary[k])] for k in param_keys]
    n = math.prod(len(v) for v in lists)
    if n > _MAX_TRIALS:
        raise ConfigError(f"grid: {n} trials; use coarser steps (at most {_MAX_TRIALS})")
    return [dict(zip(param_keys, combo, strict=True)) for combo in itertools.product(*lists)]


def _rng(seed: int, key: str):
    import numpy as np

    # One stream per key: a key's samples depend on the seed and its name only,
    # not on the order of --vary or on the other keys.
    return np.random.default_rng([int(seed), zlib.crc32(key.encode("utf-8"))])


def monte_carlo(vary: Mapping[str, Any], samples: int, seed: int = 0) -> list[dict[str, Any]]:
    """``samples`` trials, each key drawn from its distribution, reproducibly for ``seed``.

    A value is a :class:`Normal`, :class:`Uniform` or :class:`Choice`, or a spec
    string such as ``"normal(2.2e11,1e10)"``; a plain value or list is held
    fixed (one value) or chosen among uniformly (several).
    """
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ConfigError(f"--seed {seed}: use a whole number ≥ 0")
    if isinstance(samples, bool) or not isinstance(samples, int) or samples < 1:
        raise ConfigError(f"--samples {samples}: use a whole number ≥ 1")
    if samples > _MAX_TRIALS:
        raise ConfigError(f"--samples {samples}: use at most {_MAX_TRIALS}")
    columns: dict[str, list[Any]] = {}
    for key, spec in vary.items():
        _key_of(f"{key}=...", key)
        if isinstance(spec, str):
            _, spec = parse_vary(f"{key}={spec}")
        if not isinstance(spec, (Normal, Uniform, Choice)):
            spec = Choice(tuple(_as_values(key, spec)))
        try:
            drawn = spec.draw(_rng(seed, key), samples)
        except (OverflowError, ValueError) as err:  # e.g. numpy on a range beyond floats
            raise ConfigError(f"--vary {key}={spec}: cannot draw from it ({_one_line(err)}); "
                              "use a narrower distribution") from None
        columns[key] = [_normalize(key, v) for v in drawn]
    return MonteCarloSamples([{k: columns[k][i] for k in columns} for i in range(samples)],
                             seed=seed, vary={k: str(v) for k, v in vary.items()})


class MonteCarloSamples(list):
    """The trials :func:`monte_carlo` drew; :func:`sweep` studies them as Monte Carlo."""

    def __init__(self, trials, *, seed: int, vary: dict[str, str]):
        super().__init__(trials)
        self.seed = seed
        self.vary = vary


@dataclass
class Study:
    """A base configuration and its trials (inputs that differ from the base)."""

    base: Config
    trials: list[dict[str, Any]]
    mode: str = "grid"                     # "grid", "monte-carlo" or "list"
    meta: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self):
        self.trials = [{k: _normalize(k, v) for k, v in t.items()} for t in self.trials]
        if not self.trials:
            raise ConfigError("no trials; give at least one --vary value")

    @property
    def keys(self) -> list[str]:
        seen: dict[str, None] = {}
        for t in self.trials:
            for k in t:
                seen.setdefault(k, None)
        return list(seen)

    @property
    def columns(self) -> list[str]:
        keys = self.keys
        return ["index", *keys, *(c for c in SUMMARY_COLUMNS if c not in keys), "error"]

    def to_json(self) -> dict[str, Any]:
        return {"format": "rammer-mj sweep 1", "mode": self.mode, **self.meta,
                "keys": self.keys, "base": dict(self.base), "trials": self.trials}

    @classmethod
    def from_json(cls, doc: Mapping[str, Any]) -> Study:
        meta = {k: v for k, v in doc.items()
                if k not in ("format", "mode", "keys", "base", "trials")}
        return cls(Config(doc["base"]), list(doc["trials"]), doc.get("mode", "list"), meta)


def study_from_vary(base: Config, vary: Sequence[str], samples: int | None = None,
                    seed: int | None = None) -> Study:
    """The study of ``--vary`` options (a grid, or Monte Carlo with ``samples``)."""
    if not vary:
        raise ConfigError("nothing to vary; add --vary KEY=SPEC, "
                          "e.g. --vary mechanics.elevation_deg=0:70:5")
    parsed: dict[str, Any] = {}
    for text in vary:
        key, spec = parse_vary(text)
        if key in parsed:
            raise _vary_error(text, f"{key} is varied twice", "give each key one --vary")
        if samples is None and not isinstance(spec, list):
            raise _vary_error(text, f"{text.split('=', 1)[1].strip()} is a distribution",
                              "add --samples N (Monte Carlo), or list grid values a:b:step")
        if samples is not None and isinstance(spec, list) and len(spec) > 1:
            raise _vary_error(text, "a grid in a Monte Carlo study",
                              "use a distribution, e.g. uniform(a,b) or choice(v1,v2,...), "
                              "or drop --samples for a grid")
        parsed[key] = spec
    if samples is None:
        if seed is not None:
            raise ConfigError("--seed applies to Monte Carlo; add --samples N, or drop --seed")
        return Study(base, grid(parsed), "grid", {"vary": list(vary)})
    seed = 0 if seed is None else seed
    return Study(base, monte_carlo(parsed, samples, seed), "monte-carlo",
                 {"vary": list(vary), "samples": samples, "seed": seed})


# --------------------------------------------------------------------------------------------
# Running trials


def _one_line(err: BaseException) -> str:
    text = str(err) if isinstance(err, ConfigError) else f"{type(err).__name__}: {err}"
    return " ".join(text.split()) or type(err).__name__


def _run_one(base: Mapping[str, Any], inputs: Mapping[str, Any]) -> dict[str, Any]:
    """One trial, in whichever process runs it: summary columns, or the error."""
    try:
        from .simulation import run_trial

        cfg = Config({**base, **inputs})
        s = run_trial(cfg).summary
    except Exception as err:  # the trial's failure is its row; interrupts are not caught
        return {"error": _one_line(err)}
    return {**{k: s.get(k) for k in SUMMARY_COLUMNS}, "error": None}


def _worker_init() -> None:
    # The parent handles Ctrl-C and stops the workers; a worker must not die
    # half-way through a trial on the terminal's SIGINT.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    # A parent killed outright (SIGKILL) cannot stop its pool: have Linux send
    # SIGTERM to the worker when the parent dies, so no orphan keeps computing.
    try:
        import ctypes

        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):  # not Linux: the pool's own shutdown must do
        pass


def default_workers() -> int:
    try:
        return len(os.sched_getaffinity(0)) or 1
    except (AttributeError, OSError):
        return os.cpu_count() or 1


def _stop_pool(ex) -> None:
    """Cancel what has not started and end the pool's processes now."""
    procs = list((getattr(ex, "_processes", None) or {}).values())
    ex.shutdown(wait=False, cancel_futures=True)
    for p in procs:
        try:
            p.terminate()
        except Exception:  # noqa: BLE001 - already gone
            pass
    for p in procs:
        p.join(timeout=5)


def _execute(base: dict[str, Any], trials: list[dict[str, Any]], todo: list[int], executor,
             workers: int, on_row: Callable[[int, dict[str, Any]], None]) -> None:
    if executor is None and (workers <= 1 or len(todo) <= 1):
        for i in todo:
            on_row(i, _run_one(base, trials[i]))
        return
    own = executor is None
    if own:
        from concurrent.futures import ProcessPoolExecutor

        executor = ProcessPoolExecutor(max_workers=min(workers, len(todo)),
                                       initializer=_worker_init)
    elif not isinstance(executor, Executor) and hasattr(executor, "get_executor"):
        executor = executor.get_executor()  # a distributed.Client
    futures = {}
    lost: list[str] = []   # trials the executor lost: no row, so --resume runs them again
    try:
        for i in todo:
            futures[executor.submit(_run_one, base, trials[i])] = i
        for fut in as_completed(futures):
            i = futures[fut]
            try:
                res = fut.result()
            except CancelledError:
                lost.append("cancelled by the executor")
                continue
            except Exception as err:
                # _run_one turns every failure of the trial itself into its row,
                # so this is the executor's: a dead worker, a lost scheduler.
                if type(err).__name__ == "BrokenProcessPool":
                    raise SweepError(f"a worker process died ({_one_line(err)}); "
                                     "the finished rows are kept: run again with --resume") \
                        from None
                lost.append(_one_line(err))
                continue
            on_row(i, res)
        if lost:
            raise SweepError(f"{len(lost)} trials did not run ({lost[0]}); the finished rows "
                             "are kept: run again with --resume")
    except BaseException:
        for fut in futures:
            fut.cancel()
        if own:
            _stop_pool(executor)
        raise
    else:
        if own:
            executor.shutdown(wait=True)


# --------------------------------------------------------------------------------------------
# Rows and files


def _fmt(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, float):
        return repr(v)
    return str(v)


def _parse_cell(column: str, text: str) -> Any:
    if text == "":
        return None
    if column in _INT_COLUMNS:
        return int(text)
    if column in _BOOL_COLUMNS:
        return text == "True"
    if column in _STR_COLUMNS:
        return text
    if column in _SUMMARY_FLOATS:
        return float(text)
    p = _PARAM_KIND.get(column)
    if p == "bool" and text in ("True", "False"):
        return text == "True"
    if p == "float":
        try:
            return float(text)
        except ValueError:
            return text
    return text


_SUMMARY_FLOATS = set(SUMMARY_COLUMNS) - _STR_COLUMNS - _BOOL_COLUMNS - _INT_COLUMNS
_PARAM_KIND = {p.key: p.kind for p in PARAMS}


def _csv_line(values: Sequence[Any]) -> str:
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow([_fmt(v) for v in values])
    return buf.getvalue()


def table_csv(rows: Sequence[Mapping[str, Any]], columns: Sequence[str]) -> str:
    return _csv_line(columns) + "".join(_csv_line([r.get(c) for c in columns]) for r in rows)


def read_rows(path: Path, columns: Sequence[str] | None = None) -> list[dict[str, Any]]:
    """The rows of a results.csv (typed), skipping a torn last line."""
    text = Path(path).read_text(encoding="utf-8")
    if text and not text.endswith("\n"):
        text = text[: text.rfind("\n") + 1]
    reader = csv.reader(io.StringIO(text))
    header = next(reader, None)
    if header is None:
        return []
    if columns is not None and list(header) != list(columns):
        raise ConfigError(f"{path}: its columns are not this study's; "
                          "use a new --out, or resume with the same study")
    rows = []
    for cells in reader:
        if len(cells) != len(header):
            continue
        rows.append({c: _parse_cell(c, s) for c, s in zip(header, cells, strict=True)})
    return rows


def _parquet_bytes(rows: Sequence[Mapping[str, Any]], columns: Sequence[str]) -> bytes | None:
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        return None
    arrays = {}
    for c in columns:
        vals = [r.get(c) for r in rows]
        kinds = {type(v) for v in vals if v is not None}
        if kinds == {int, float}:
            vals = [None if v is None else float(v) for v in vals]
        elif len(kinds) > 1:
            vals = [None if v is None else str(v) for v in vals]
        arrays[c] = pa.array(vals)
    sink = pa.BufferOutputStream()
    pq.write_table(pa.table(arrays), sink)
    return sink.getvalue().to_pybytes()


def _identity(row: Mapping[str, Any], keys: Sequence[str]) -> tuple[str, ...]:
    return tuple(_fmt(row.get(k)) for k in keys)


def _same_study(a: Mapping[str, Any], b: Mapping[str, Any]) -> bool:
    def norm(d):
        return json.loads(json.dumps({"base": d["base"], "trials": d["trials"]}))
    return norm(a) == norm(b)


def _make_progress(total: int, initial: int, enabled: bool | None):
    if enabled is None:
        enabled = sys.stderr.isatty()
    if not enabled:
        return None
    from tqdm import tqdm

    class _Bar(tqdm):
        monitor_interval = 0  # no monitor thread: the bar starts before the pool forks

    return _Bar(total=total, initial=initial, desc="sweep", unit="trial", file=sys.stderr,
                dynamic_ncols=True, smoothing=0.1)


def run_study(study: Study, executor=None, out: str | Path | None = None, *,
              workers: int | None = None, resume: bool = False, progress: bool | None = None,
              plot: bool = True, on_start: Callable[[int, int], None] | None = None,
              ) -> list[dict[str, Any]]:
    """Run the missing trials of ``study``; return all its rows in index order."""
    keys, columns = study.keys, study.columns
    base = dict(study.base)
    n = len(study.trials)
    workers = default_workers() if workers is None else workers
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ConfigError(f"--workers {workers}: use a whole number ≥ 1")
    done: dict[int, dict[str, Any]] = {}
    csv_path = None
    if out is not None:
        out = Path(out)
        csv_path = out / RESULTS_CSV
        study_path = out / STUDY_JSON
        doc = study.to_json()
        if resume and study_path.is_file():
            saved = json.loads(study_path.read_text(encoding="utf-8"))
            if not _same_study(saved, doc):
                raise ConfigError(f"{out} holds a different study; resume with the same "
                                  f"arguments (or --resume --out {out} alone), or use a new --out")
        elif csv_path.exists() or study_path.exists():
            raise ConfigError(f"{out} already holds a sweep; add --resume to complete it, "
                              "or choose another --out")
        try:
            out.mkdir(parents=True, exist_ok=True)
        except OSError as err:
            raise ConfigError(f"cannot create {out}: {err.strerror or err}; "
                              "choose another --out") from None
        if not study_path.is_file():
            write_atomic(study_path, json.dumps(doc, indent=1) + "\n")
        if csv_path.is_file():
            rows = read_rows(csv_path, columns)
            for row in rows:
                i = row.get("index")
                if not isinstance(i, int) or not 0 <= i < n or \
                        _identity(row, keys) != _identity(study.trials[i], keys):
                    raise ConfigError(f"{csv_path}: row {i} is not a trial of this study; "
                                      "use a new --out")
                done.setdefault(i, row)
            # Drop a torn last line and duplicates before appending.
            write_atomic(csv_path, table_csv(list(done.values()), columns))
        else:
            write_atomic(csv_path, _csv_line(columns))
    elif resume:
        raise ConfigError("resume needs the output folder; give --out DIR")

    todo = [i for i in range(n) if i not in done]
    if on_start is not None:
        on_start(len(done), len(todo))
    fh = open(csv_path, "a", encoding="utf-8", newline="") if csv_path else None
    bar = _make_progress(n, len(done), progress) if todo else None
    n_err = 0

    def on_row(i: int, res: dict[str, Any]) -> None:
        nonlocal n_err
        trial = study.trials[i]
        row: dict[str, Any] = {"index": i, **{k: trial.get(k) for k in keys}}  # None: the base
        for c in columns[1 + len(keys):]:
            row[c] = res.get(c)
        done[i] = row
        if fh is not None:
            fh.write(_csv_line([row.get(c) for c in columns]))
            fh.flush()
        if row["error"]:
            n_err += 1
        if bar is not None:
            if n_err:
                bar.set_postfix_str(f"{n_err} failed", refresh=False)
            bar.update(1)

    try:
        _execute(base, study.trials, todo, executor, workers, on_row)
    finally:
        if fh is not None:
            fh.close()
        if bar is not None:
            bar.close()

    rows = [done[i] for i in range(n)]
    if out is not None:
        write_atomic(csv_path, table_csv(rows, columns))
        pq = _parquet_bytes(rows, columns)
        if pq is not None:
            write_atomic(out / RESULTS_PARQUET, pq)
        if plot:
            write_atomic(out / SWEEP_PNG, plot_study(study, rows))
    return rows


def _as_frame(rows, columns, as_frame: bool | None):
    if as_frame is False:
        return rows
    try:
        import pandas as pd
    except ImportError:
        if as_frame:
            raise
        return rows
    return pd.DataFrame(rows, columns=columns)


def sweep(config: Config | Mapping[str, Any] | None = None,
          grid_or_samples: Mapping[str, Any] | Sequence[Mapping[str, Any]] | None = None,
          executor=None, out: str | Path | None = None, *, workers: int | None = None,
          resume: bool = False, progress: bool | None = None, plot: bool = True,
          as_frame: bool | None = None):
    """Run a study and return its table.

    ``grid_or_samples`` is a mapping ``{key: values}`` (a grid; values a list
    or a spec string such as ``"0:70:5"``), or a sequence of trial inputs such
    as :func:`monte_carlo` returns.  ``executor`` is any
    ``concurrent.futures`` executor (e.g. ``distributed.Client(...).get_executor()``;
    a ``distributed.Client`` works too); without one, trials run in a process pool
    of ``workers`` processes (default: the CPU count; 1 runs them in this process).
    ``out`` is a folder for results.csv, results.parquet, study.json and
    sweep.png; ``resume=True`` runs only the trials missing there.

    Returns one row per trial in index order: a pandas DataFrame if pandas is
    installed (``as_frame=False`` for a list of dicts), else a list of dicts.
    """
    if isinstance(config, Config) or config is None:
        base = config if config is not None else load_config()
    else:
        base = load_config(overrides=config)
    if grid_or_samples is None:
        raise ConfigError("give a grid {key: values} or a list of trial inputs")
    if isinstance(grid_or_samples, Mapping):
        study = Study(base, grid(grid_or_samples), "grid")
    else:
        trials = [dict(t) for t in grid_or_samples]
        for t in trials:
            for k in t:
                _key_of(f"{k}=...", k)
        if isinstance(grid_or_samples, MonteCarloSamples):
            study = Study(base, trials, "monte-carlo",
                          {"seed": grid_or_samples.seed, "samples": len(trials),
                           "vary": [f"{k}={v}" for k, v in grid_or_samples.vary.items()]})
        else:
            study = Study(base, trials, "list")
    rows = run_study(study, executor, out, workers=workers, resume=resume, progress=progress,
                     plot=plot)
    return _as_frame(rows, study.columns, as_frame)


# --------------------------------------------------------------------------------------------
# Statistics and plots


def wilson_interval(k: int, n: int, z: float = 1.959963984540054) -> tuple[float, float]:
    """Wilson score interval of a proportion k/n (default 95 %)."""
    if n <= 0:
        return (0.0, 1.0)
    p = k / n
    z2 = z * z
    centre = (p + z2 / (2 * n)) / (1 + z2 / n)
    half = z / (1 + z2 / n) * math.sqrt(p * (1 - p) / n + z2 / (4 * n * n))
    lo = 0.0 if k == 0 else max(0.0, centre - half)
    hi = 1.0 if k == n else min(1.0, centre + half)
    return (lo, hi)


def outside_share(rows: Sequence[Mapping[str, Any]]) -> tuple[int, int, tuple[float, float]]:
    """Trials outside Table 1 (below, above or not rammed) among those without an error."""
    ok = [r for r in rows if not r.get("error")]
    k = sum(1 for r in ok if r.get("verdict") != "within")
    return k, len(ok), wilson_interval(k, len(ok))


def _display(key: str) -> tuple[float, str]:
    """People's units for a key: (scale from SI, unit) — MPa for pressures, mm for small lengths."""
    p = param(key)
    if p.unit == "Pa":
        return 1e-6, "MPa"
    if p.unit == "m" and isinstance(p.default, float) and p.default < 1.0:
        return 1e3, "mm"
    return 1.0, p.unit


def _label(key: str) -> str:
    unit = _display(key)[1]
    return f"{param(key).doc} ({key})" + (f" [{unit}]" if unit else "")


def _value_text(key: str, v: Any) -> str:
    if key == "motor":
        return f"{v} motor"
    short = key.rsplit(".", 1)[-1]
    if isinstance(v, float):
        scale, unit = _display(key)
        return f"{short} = {v * scale:g} {unit}".rstrip()
    return f"{short} = {v}"


def plot_study(study: Study, rows: Sequence[Mapping[str, Any]]) -> bytes:
    """sweep.png: end velocity and time to ram against the swept key (grid), or histograms."""
    if study.mode == "monte-carlo":
        return _plot_monte_carlo(study, rows)
    return _plot_grid(study, rows)


def _figure(nrows: int, height: float, sharex: bool = False):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(9, height), layout="constrained")
    FigureCanvasAgg(fig)
    return fig, fig.subplots(nrows, 1, squeeze=False, sharex=sharex)[:, 0]


def _png(fig) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=120)
    return buf.getvalue()


def _band(ax, vertical: bool = False) -> None:
    lo, hi = TABLE1_SEPARATE_PROJECTILE
    label = f"Table 1: {lo:g}–{hi:g} m/s (separate-loading projectile)"
    if vertical:
        ax.axvspan(lo, hi, color="tab:green", alpha=0.10, lw=0, label=label)
    else:
        ax.axhspan(lo, hi, color="tab:green", alpha=0.10, lw=0, label=label)


def _plot_grid(study: Study, rows: Sequence[Mapping[str, Any]]) -> bytes:
    keys = study.keys
    distinct = {k: list(dict.fromkeys(_fmt(t.get(k)) for t in study.trials)) for k in keys}
    varied = [k for k in keys if len(distinct[k]) > 1] or keys[:1]
    numeric = [k for k in varied if param(k).kind == "float"]
    x_key = numeric[0] if numeric else varied[0]
    group_keys = [k for k in varied if k != x_key]
    categorical = param(x_key).kind != "float"
    cats = distinct[x_key]

    x_scale = _display(x_key)[0]

    def xval(row):
        v = row.get(x_key)
        if categorical:
            return cats.index(_fmt(v))
        return v * x_scale if isinstance(v, float) else math.nan

    groups: dict[tuple, list[Mapping[str, Any]]] = {}
    for r in rows:
        groups.setdefault(tuple(_fmt(r.get(k)) for k in group_keys), []).append(r)

    fig, (ax_v, ax_t) = _figure(2, 6.8, sharex=True)
    _band(ax_v)
    cmap = ["tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown",
            "tab:pink", "tab:gray", "tab:olive", "tab:cyan"]
    failed_x: list[float] = []
    not_rammed_x: list[float] = []
    shown = 0
    for g, grows in enumerate(groups.values()):
        grows = sorted(grows, key=xval)
        if all(r.get("error") for r in grows):
            failed_x.extend(xval(r) for r in grows)
            continue
        shown += 1
        label = ", ".join(_value_text(k, grows[0].get(k)) for k in group_keys) or "trials"
        xs = [xval(r) for r in grows]
        v = [r["v_shell_end"] if r.get("rammed") and r.get("v_shell_end") is not None
             else math.nan for r in grows]
        t = [r["t_ram"] if r.get("rammed") and r.get("t_ram") is not None else math.nan
             for r in grows]
        color = cmap[g % len(cmap)]
        style = "o" if categorical else "o-"     # no lines between categories
        ms = 7 if categorical else 4
        ax_v.plot(xs, v, style, color=color, ms=ms, lw=1.4, label=label)
        ax_t.plot(xs, t, style, color=color, ms=ms, lw=1.4, label=label)
        for r, x in zip(grows, xs, strict=True):
            if r.get("error"):
                failed_x.append(x)
            elif not r.get("rammed"):
                not_rammed_x.append(x)
    if not_rammed_x:
        ax_v.plot(not_rammed_x, [0.0] * len(not_rammed_x), "x", color="tab:red", ms=7, mew=2,
                  label="not rammed")
    if failed_x:
        ax_v.plot(failed_x, [0.0] * len(failed_x), "s", mfc="none", color="k", ms=7,
                  label="trial failed (see error column)")
    vmax = max([r["v_shell_end"] for r in rows if r.get("v_shell_end") is not None] or [0.0])
    ax_v.set_ylim(0.0, max(TABLE1_SEPARATE_PROJECTILE[1] * 1.15, vmax * 1.1))
    ax_v.set_ylabel("shell velocity at the end position [m/s]")
    ax_t.set_ylabel("time to ram [s]")
    ax_t.set_xlabel(_label(x_key))
    n_err = sum(1 for r in rows if r.get("error"))
    n_ram = sum(1 for r in rows if r.get("rammed"))
    ax_v.set_title(f"Sweep over {x_key}: {len(rows)} trials, {n_ram} rammed"
                   + (f", {n_err} failed" if n_err else ""), fontsize=10)
    for ax in (ax_v, ax_t):
        ax.grid(True, lw=0.4, alpha=0.6)
        if categorical:
            ax.set_xticks(range(len(cats)), cats)
            ax.margins(x=0.25)
    if shown > 3 or len(group_keys) > 1:
        # Many lines: one legend beside the plots, for both panels.
        fig.set_size_inches(12.5, 6.8)
        ax_v.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, framealpha=0.9,
                    borderaxespad=0.0)
    else:
        ax_v.legend(loc="lower left", fontsize=8, framealpha=0.9)
        if group_keys:
            ax_t.legend(loc="best", fontsize=8, framealpha=0.9)
    return _png(fig)


def _plot_monte_carlo(study: Study, rows: Sequence[Mapping[str, Any]]) -> bytes:
    import numpy as np

    ok = [r for r in rows if not r.get("error")]
    v = np.array([r["v_shell_end"] for r in ok if r.get("rammed")], dtype=float)
    t = np.array([r["t_ram"] for r in ok if r.get("rammed")], dtype=float)
    k, n, (lo, hi) = outside_share(rows)
    fig, (ax_v, ax_t) = _figure(2, 6.8)
    _band(ax_v, vertical=True)
    bins = max(10, min(60, int(math.sqrt(max(len(v), 1))) * 2))
    if len(v):
        ax_v.hist(v, bins=bins, color="tab:blue", alpha=0.8, label="rammed trials")
        ax_t.hist(t, bins=bins, color="tab:purple", alpha=0.8)
    share = f"{100 * k / n:.1f} %" if n else "n/a"
    seed = study.meta.get("seed")
    keys = ", ".join(study.keys)
    ax_v.set_title(f"Monte Carlo over {keys}: {len(rows)} samples (seed {seed})\n"
                   f"outside Table 1: {k} of {n} = {share} (95 % Wilson CI {100 * lo:.1f}–"
                   f"{100 * hi:.1f} %; not rammed counts as outside)", fontsize=10)
    n_not = sum(1 for r in ok if not r.get("rammed"))
    if n_not:
        ax_v.plot([], [], " ", label=f"{n_not} not rammed (not shown)")
    n_err = len(rows) - len(ok)
    if n_err:
        ax_v.plot([], [], " ", label=f"{n_err} failed (see error column)")
    ax_v.set_xlabel("shell velocity at the end position [m/s]")
    ax_t.set_xlabel("time to ram [s]")
    for ax in (ax_v, ax_t):
        ax.set_ylabel("trials")
        ax.grid(True, lw=0.4, alpha=0.6)
    lo_x = min([TABLE1_SEPARATE_PROJECTILE[0] - 0.1, *(v.tolist() or [0.0])])
    hi_x = max([TABLE1_SEPARATE_PROJECTILE[1] + 0.1, *(v.tolist() or [0.0])])
    ax_v.set_xlim(max(0.0, lo_x), hi_x)
    ax_v.legend(loc="upper right", fontsize=8, framealpha=0.9)
    return _png(fig)


# --------------------------------------------------------------------------------------------
# Command line


def _print_table(rows: Sequence[Mapping[str, Any]], keys: Sequence[str]) -> None:
    heads = ["#", *keys, "verdict", "t_ram [s]", "v_end [m/s]", "p1 max [MPa]", "error"]
    body = []
    for r in rows:
        cells = [str(r["index"])]
        cells += [f"{r[k]:g}" if isinstance(r.get(k), float) else str(r.get(k)) for k in keys]
        if r.get("error"):
            cells += ["-", "-", "-", "-", r["error"][:70]]
        else:
            cells += [r.get("verdict") or "",
                      f"{r['t_ram']:.3f}" if r.get("t_ram") is not None else "-",
                      f"{r['v_shell_end']:.3f}" if r.get("v_shell_end") is not None else "-",
                      f"{r['p1_max'] / 1e6:.2f}" if r.get("p1_max") is not None else "-", ""]
        body.append(cells)
    widths = [max(len(h), *(len(b[i]) for b in body)) for i, h in enumerate(heads)]
    print("  " + "  ".join(h.ljust(w) for h, w in zip(heads, widths, strict=True)).rstrip())
    for b in body:
        print("  " + "  ".join(c.ljust(w) for c, w in zip(b, widths, strict=True)).rstrip())


def _report(study: Study, rows: Sequence[Mapping[str, Any]]) -> None:
    import numpy as np

    ok = [r for r in rows if not r.get("error")]
    counts: dict[str, int] = {}
    for r in ok:
        counts[r.get("verdict")] = counts.get(r.get("verdict"), 0) + 1
    if study.mode != "monte-carlo" and len(rows) <= 40:
        _print_table(rows, study.keys)
    verdicts = ", ".join(f"{v} {c}" for v, c in sorted(counts.items()))
    print(f"  verdicts           {verdicts or 'none'}"
          + (f"; {len(rows) - len(ok)} failed" if len(rows) > len(ok) else ""))
    v = np.array([r["v_shell_end"] for r in ok if r.get("rammed")], dtype=float)
    if len(v):
        print(f"  shell velocity     {v.mean():.3f} ± {v.std(ddof=1) if len(v) > 1 else 0:.3f}"
              f" m/s (min {v.min():.3f}, max {v.max():.3f}) over {len(v)} rammed trials")
    if study.mode == "monte-carlo":
        k, n, (lo, hi) = outside_share(rows)
        lo_t, hi_t = TABLE1_SEPARATE_PROJECTILE
        if n:
            print(f"  outside Table 1    {k} of {n} = {100 * k / n:.1f} % "
                  f"(95 % Wilson CI {100 * lo:.1f}–{100 * hi:.1f} %; "
                  f"{lo_t:g}–{hi_t:g} m/s, not rammed counts as outside)")


def _dask_executor(address: str, workers: int):
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise ConfigError("--dask needs dask.distributed; install it with pip install "
                          "'dask[distributed]' (from a clone: pip install '.[dask]')") from None
    import logging

    if address == "local":
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                               dashboard_address=None, silence_logs=logging.ERROR)
        client = Client(cluster)
        return client, cluster
    try:
        client = Client(address, timeout="10s")
    except (OSError, TimeoutError, ValueError) as err:
        raise ConfigError(f"--dask {address}: cannot reach the scheduler "
                          f"({_one_line(err)}); check the address (e.g. tcp://host:8786) "
                          "or use --dask local") from None
    return client, None


def _on_sigterm(signum, frame):
    raise KeyboardInterrupt


def cmd_sweep(args) -> int:
    from .cli import config_from_args, default_out

    if args.workers is not None and args.workers < 1:
        raise ConfigError(f"--workers {args.workers}: use a whole number ≥ 1")
    if args.samples is not None and args.samples < 1:
        raise ConfigError(f"--samples {args.samples}: use a whole number ≥ 1")
    if args.resume and not args.out:
        raise ConfigError("--resume needs the folder of the sweep; give --out DIR")
    out = Path(args.out) if args.out else default_out("sweep")
    if args.resume and not args.vary:
        if args.config or args.overrides or args.samples is not None or args.seed is not None:
            raise ConfigError("--resume without --vary takes the study from "
                              f"{out / STUDY_JSON}; drop --config/--set/--samples/--seed, "
                              "or repeat the whole command")
        try:
            doc = json.loads((out / STUDY_JSON).read_text(encoding="utf-8"))
        except FileNotFoundError:
            raise ConfigError(f"--resume: {out / STUDY_JSON} does not exist; "
                              "give the --out of an earlier sweep") from None
        except (OSError, ValueError) as err:
            raise ConfigError(f"--resume: cannot read {out / STUDY_JSON} ({_one_line(err)}); "
                              "start a new sweep with another --out") from None
        study = Study.from_json(doc)
    else:
        base = config_from_args(args)
        study = study_from_vary(base, args.vary, args.samples, args.seed)
    workers = args.workers or default_workers()
    quiet = args.quiet

    client = cluster = executor = None
    old_term = signal.signal(signal.SIGTERM, _on_sigterm)
    t0 = time.perf_counter()
    ran = [0]
    try:
        if args.dask:
            client, cluster = _dask_executor(args.dask, workers)
            executor = client.get_executor()

        def on_start(n_done: int, n_todo: int) -> None:
            ran[0] = n_todo
            if quiet:
                return
            where = (f"Dask {args.dask}" + (f" ({workers} workers)" if args.dask == "local"
                                             else "") if args.dask else
                     f"{min(workers, max(n_todo, 1))} worker" +
                     ("s" if min(workers, max(n_todo, 1)) > 1 else ""))
            what = ("Monte Carlo, seed " + str(study.meta.get("seed"))
                    if study.mode == "monte-carlo" else study.mode)
            head = f"sweep: {len(study.trials)} trials ({what} over {', '.join(study.keys)})"
            if n_done:
                head += f"; resuming: {n_done} done, running {n_todo}"
            print(f"{head} on {where} -> {out}", file=sys.stderr)

        rows = run_study(study, executor, out, workers=workers, resume=args.resume,
                         progress=False if quiet else None, plot=not args.no_plot,
                         on_start=on_start)
    except SweepError as err:
        print(f"rammer-mj sweep: {err}", file=sys.stderr)
        return 1
    finally:
        signal.signal(signal.SIGTERM, old_term)
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()
    n_err = sum(1 for r in rows if r.get("error"))
    if not quiet:
        dt = time.perf_counter() - t0
        _report(study, rows)
        files = [RESULTS_CSV]
        if (out / RESULTS_PARQUET).is_file():
            files.append(RESULTS_PARQUET)
        if not args.no_plot:
            files.append(SWEEP_PNG)
        print(f"  ran                {ran[0]} trials in {dt:.1f} s"
              + (f" ({ran[0] / dt:.1f} trials/s)" if dt > 0 and ran[0] else ""))
        print(f"  written            {out}/" + ", ".join(files))
    if n_err:
        first = next(r for r in rows if r.get("error"))
        print(f"rammer-mj sweep: {n_err} of {len(rows)} trials failed (see the error column), "
              f"e.g. #{first['index']}: {first['error']}", file=sys.stderr)
        return 1
    return 0


def register(subparsers) -> None:
    """Add ``rammer-mj sweep`` to the command line."""
    from .cli import add_config_options

    p = subparsers.add_parser(
        "sweep", help="run a grid or Monte Carlo study over configuration keys",
        description="Run many trials over configuration keys, in parallel: one row per trial\n"
                    "in results.csv (streamed as trials finish), results.parquet (with pyarrow),\n"
                    "study.json and sweep.png in --out.",
        epilog="examples:\n"
               "  rammer-mj sweep --vary mechanics.elevation_deg=0:70:5 "
               "--vary motor=linear,rotary\n"
               "  rammer-mj sweep --samples 200 --seed 1 "
               "--vary 'linear.R1=normal(2.2e11,1e10)' \\\n"
               "      --vary 'mechanics.tray_friction=uniform(0.1,0.2)'   (quote the brackets)\n"
               "  rammer-mj sweep --resume --out DIR     (run what an interrupted sweep missed)\n"
               "exit status: 0 all trials ran, 1 some trial failed (its row has the error), "
               "2 bad input",
        formatter_class=__import__("argparse").RawDescriptionHelpFormatter)
    add_config_options(p)
    p.add_argument("--vary", action="append", default=[], metavar="KEY=SPEC",
                   help="a key and its values: a:b:step (end included), v1,v2,... ; with "
                        "--samples: normal(mu,sd), uniform(a,b), choice(v1,v2,...) (repeatable)")
    p.add_argument("--samples", type=int, metavar="N", help="Monte Carlo: draw N trials")
    p.add_argument("--seed", type=int, metavar="S", help="Monte Carlo seed (default 0)")
    p.add_argument("--workers", type=int, metavar="N",
                   help=f"parallel processes (default the CPU count, {default_workers()} here; "
                        "1 runs the trials in this process)")
    p.add_argument("--dask", metavar="ADDRESS",
                   help="run the trials on a Dask cluster: a scheduler address (its workers "
                        "need rammer-mj installed), or 'local' for a local cluster of "
                        "--workers processes")
    p.add_argument("--out", metavar="DIR", help="output folder (default rammer-runs/sweep-<time>)")
    p.add_argument("--resume", action="store_true",
                   help="complete the sweep in --out: run only the trials missing there")
    p.add_argument("--no-plot", action="store_true", help="skip sweep.png")
    p.add_argument("--quiet", "-q", action="store_true", help="no progress bar, no report")
    p.set_defaults(func=cmd_sweep)
