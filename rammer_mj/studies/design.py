"""Which trials a study runs: a grid, or samples drawn from distributions.

A *trial* is the inputs that differ from the base configuration, e.g.
``{"mechanics.elevation_deg": 35.0, "motor": "rotary"}``.

- :func:`grid`: the Cartesian product of value lists, the last key fastest.
- :func:`monte_carlo`: ``samples`` trials drawn reproducibly for a seed.
  ``sampling="random"`` draws each key from its own stream (its samples
  depend on the seed and the key's name only, not on the other keys or their
  order); ``"sobol"`` (scrambled) and ``"lhs"`` (Latin hypercube) spread one
  quasi-random point set over all varied keys (sorted by name) and map it
  through each distribution's inverse CDF — more even coverage, so a mean or
  a share settles with fewer trials (Sobol: use a power of two).

Every drawn value must lie in its key's range: a distribution that reaches
outside it (a normal friction below 0) is refused before any trial runs, with
the share of draws outside and a truncated distribution to use instead.
"""

from __future__ import annotations

import itertools
import math
import warnings
import zlib
from collections.abc import Iterable, Mapping
from typing import Any

from ..config import ConfigError, param
from .distributions import DISTRIBUTION_TYPES, Choice
from .vary import MAX_TRIALS, check_value, key_of, parse_vary

__all__ = ["SAMPLINGS", "MonteCarloSamples", "grid", "monte_carlo", "normalize"]

SAMPLINGS = ("random", "sobol", "lhs")


def normalize(key: str, value: Any) -> Any:
    """A trial input as rows hold it: float keys as float, numpy scalars as Python values."""
    p = param(key)
    if hasattr(value, "item") and not isinstance(value, (str, bytes)):
        value = value.item()
    if isinstance(value, str) and p.kind == "optional" and value.strip().lower() == "none":
        return None
    if isinstance(value, str) and value.strip().lower() in p.words:
        return value.strip().lower()
    if p.kind in ("float", "optional") and isinstance(value, (int, float)) \
            and not isinstance(value, bool):
        return float(value)
    return value


def _as_values(key: str, spec: Any) -> list[Any]:
    if isinstance(spec, str):
        _, vals = parse_vary(f"{key}={spec}")
        if not isinstance(vals, list):
            raise ConfigError(f"--vary {key}={spec}: a distribution in a grid; "
                              "draw samples with monte_carlo(...) (--samples N) instead", key)
        return vals
    if isinstance(spec, DISTRIBUTION_TYPES):
        raise ConfigError(f"grid: {key} has a distribution; use monte_carlo(...) for samples",
                          key)
    vals = list(spec) if isinstance(spec, Iterable) else [spec]
    if not vals:
        raise ConfigError(f"grid: {key} has no values; give at least one", key)
    return [check_value(f"{key}=...", key, normalize(key, v)) for v in vals]


def grid(vary: Mapping[str, Any]) -> list[dict[str, Any]]:
    """The Cartesian product of value lists, the last key varying fastest.

    Each value is a list (``[0, 35, 70]``), a range, or a spec string as
    ``--vary`` takes it (``"0:70:5"``, ``"linear,rotary"``).
    """
    keys = list(vary)
    for k in keys:
        key_of(f"{k}=...", k)
    lists = [[normalize(k, v) for v in _as_values(k, vary[k])] for k in keys]
    n = math.prod(len(v) for v in lists)
    if n > MAX_TRIALS:
        raise ConfigError(f"grid: {n} trials; use coarser steps (at most {MAX_TRIALS})")
    return [dict(zip(keys, combo, strict=True)) for combo in itertools.product(*lists)]


class MonteCarloSamples(list):
    """The trials :func:`monte_carlo` drew; :func:`~rammer_mj.studies.sweep` studies them
    as a Monte Carlo study (its seed, sampling and distributions go to study.json)."""

    def __init__(self, trials, *, seed: int, vary: dict[str, str], sampling: str = "random"):
        super().__init__(trials)
        self.seed = seed
        self.vary = vary
        self.sampling = sampling


def _rng(seed: int, key: str):
    import numpy as np

    # One stream per key: a key's samples depend on the seed and its name only.
    return np.random.default_rng([int(seed), zlib.crc32(key.encode("utf-8"))])


def _unit_points(sampling: str, d: int, n: int, seed: int):
    from scipy.stats import qmc

    engine = qmc.Sobol(d, scramble=True, seed=seed) if sampling == "sobol" else \
        qmc.LatinHypercube(d, seed=seed)
    with warnings.catch_warnings():  # Sobol's "not a power of 2": the README says so instead
        warnings.simplefilter("ignore", UserWarning)
        return engine.random(n)


def _check_draws(key: str, spec: Any, drawn: list[Any]) -> None:
    bad = []
    for v in drawn:
        try:
            check_value(f"{key}={spec}", key, v)
        except ConfigError:
            bad.append(v)
    if bad:
        p = param(key)
        example = min(bad, key=lambda v: abs(v) if isinstance(v, float) else 0)
        ex = f"{example:.4g}" if isinstance(example, float) else repr(example)
        raise ConfigError(
            f"--vary {key}={spec}: {len(bad)} of {len(drawn)} draws are outside the key's range "
            f"(e.g. {ex}; {key} takes {p.range_text()}); use a distribution inside it, e.g. "
            "truncnorm(a,b,loc=,scale=) or uniform(a,b)", key)


def monte_carlo(vary: Mapping[str, Any], samples: int, seed: int = 0,
                sampling: str = "random") -> MonteCarloSamples:
    """``samples`` trials, each key drawn from its distribution, reproducibly for ``seed``.

    A value is a distribution (see :mod:`.distributions`) or a spec string such
    as ``"normal(2.2e11,1e10)"``; a plain value or list is held fixed (one
    value) or chosen among uniformly (several).
    """
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ConfigError(f"--seed {seed}: use a whole number ≥ 0")
    if isinstance(samples, bool) or not isinstance(samples, int) or samples < 1:
        raise ConfigError(f"--samples {samples}: use a whole number ≥ 1")
    if samples > MAX_TRIALS:
        raise ConfigError(f"--samples {samples}: use at most {MAX_TRIALS}")
    if sampling not in SAMPLINGS:
        raise ConfigError(f"--sampling {sampling}: use one of {', '.join(SAMPLINGS)}")
    specs: dict[str, Any] = {}
    for key, spec in vary.items():
        key_of(f"{key}=...", key)
        if isinstance(spec, str):
            _, spec = parse_vary(f"{key}={spec}")
        if not isinstance(spec, DISTRIBUTION_TYPES):
            spec = Choice(tuple(_as_values(key, spec)))
        specs[key] = spec
    points = None
    if sampling != "random" and specs:
        points = _unit_points(sampling, len(specs), samples, seed)
        dims = {k: j for j, k in enumerate(sorted(specs))}
    columns: dict[str, list[Any]] = {}
    for key, spec in specs.items():
        try:
            drawn = spec.draw(_rng(seed, key), samples) if points is None else \
                spec.ppf(points[:, dims[key]])
        except (OverflowError, ValueError) as err:  # e.g. numpy on a range beyond floats
            raise ConfigError(f"--vary {key}={spec}: cannot draw from it ({err}); "
                              "use a narrower distribution", key) from None
        drawn = [normalize(key, v) for v in drawn]
        _check_draws(key, spec, drawn)
        columns[key] = drawn
    trials = [{k: columns[k][i] for k in columns} for i in range(samples)]
    return MonteCarloSamples(trials, seed=seed, vary={k: str(v) for k, v in specs.items()},
                             sampling=sampling)
