"""Distributions a Monte Carlo study draws a key from.

Any ``scipy.stats`` distribution by name with its own parameters, positional or
by keyword, as SciPy defines them::

    truncnorm(-2,2,loc=0.15,scale=0.02)    normal(0.15, 0.02) cut at ±2 standard deviations
    triang(0.5,loc=0.10,scale=0.10)        triangular on 0.10…0.20, peak at 0.15
    lognorm(0.05,scale=2.2e11)             lognormal, median 2.2e11, σ of ln 0.05
    norm(loc=2.2e11,scale=1e10)

and three spellings of the project's own, kept as they were:
``normal(mu,sd)``, ``uniform(a,b)`` (the bounds a…b, not SciPy's loc and
scale) and ``choice(v1,v2,...)`` (each value equally likely; the only one for
words such as a motor).

A distribution draws ``n`` values from a NumPy generator (:meth:`draw`, the
pseudo-random samples) or maps quasi-random points ``u`` in [0, 1) to values by
its inverse CDF (:meth:`ppf`, for Sobol and Latin hypercube samples).
"""

from __future__ import annotations

import difflib
import math
from dataclasses import dataclass
from functools import cached_property
from typing import Any

__all__ = ["Choice", "Distribution", "Normal", "ScipyDistribution", "Uniform", "parse_args",
           "scipy_distribution", "scipy_names"]


@dataclass(frozen=True)
class Normal:
    """``normal(mu,sd)``: the normal distribution (scipy's ``norm(loc=mu, scale=sd)``)."""

    mu: float
    sd: float

    def draw(self, rng, n: int) -> list[float]:
        return [float(x) for x in rng.normal(self.mu, self.sd, n)]

    def ppf(self, u) -> list[float]:
        from scipy.stats import norm

        if self.sd == 0:
            return [float(self.mu)] * len(u)
        return [float(x) for x in norm.ppf(u, loc=self.mu, scale=self.sd)]

    def __str__(self) -> str:
        return f"normal({self.mu!r},{self.sd!r})"


@dataclass(frozen=True)
class Uniform:
    """``uniform(a,b)``: uniform on the bounds a…b."""

    lo: float
    hi: float

    def draw(self, rng, n: int) -> list[float]:
        return [float(x) for x in rng.uniform(self.lo, self.hi, n)]

    def ppf(self, u) -> list[float]:
        return [float(self.lo + (self.hi - self.lo) * x) for x in u]

    def __str__(self) -> str:
        return f"uniform({self.lo!r},{self.hi!r})"


@dataclass(frozen=True)
class Choice:
    """``choice(v1,v2,...)``: one of the values, each equally likely."""

    values: tuple

    def draw(self, rng, n: int) -> list[Any]:
        return [self.values[int(i)] for i in rng.integers(0, len(self.values), n)]

    def ppf(self, u) -> list[Any]:
        k = len(self.values)
        return [self.values[min(int(x * k), k - 1)] for x in u]

    def __str__(self) -> str:
        return "choice(" + ",".join("none" if v is None else str(v) for v in self.values) + ")"


@dataclass(frozen=True)
class ScipyDistribution:
    """A ``scipy.stats`` distribution by name with its own parameters."""

    name: str
    args: tuple[float, ...] = ()
    kwargs: tuple[tuple[str, float], ...] = ()

    @cached_property
    def frozen(self):
        import scipy.stats as st

        return getattr(st, self.name)(*self.args, **dict(self.kwargs))

    def draw(self, rng, n: int) -> list[float]:
        return [float(x) for x in self.frozen.rvs(size=n, random_state=rng)]

    def ppf(self, u) -> list[float]:
        return [float(x) for x in self.frozen.ppf(u)]

    def __str__(self) -> str:
        parts = [repr(a) for a in self.args] + [f"{k}={v!r}" for k, v in self.kwargs]
        return f"{self.name}({','.join(parts)})"


Distribution = Normal | Uniform | Choice | ScipyDistribution
DISTRIBUTION_TYPES = (Normal, Uniform, Choice, ScipyDistribution)


def scipy_names() -> list[str]:
    """The names of scipy.stats' distributions (continuous and discrete)."""
    import scipy.stats as st

    return sorted(n for n in dir(st) if not n.startswith("_")
                  and isinstance(getattr(st, n), (st.rv_continuous, st.rv_discrete)))


def signature(name: str) -> str:
    """A scipy distribution's parameters in words, e.g. ``truncnorm(a, b, loc=0, scale=1)``."""
    import scipy.stats as st

    dist = getattr(st, name)
    shapes = [s.strip() for s in (dist.shapes or "").split(",") if s.strip()]
    tail = ["loc=0"] + (["scale=1"] if isinstance(dist, st.rv_continuous) else [])
    return f"{name}({', '.join(shapes + tail)})"


def parse_args(raw: str) -> tuple[list[str], list[tuple[str, str]]]:
    """``"-2, 2, loc=0.15"`` -> (["-2", "2"], [("loc", "0.15")]); positional before keywords."""
    pos: list[str] = []
    kw: list[tuple[str, str]] = []
    for part in raw.split(","):
        if "=" in part:
            k, v = (s.strip() for s in part.split("=", 1))
            kw.append((k, v))
        elif kw:
            raise ValueError("a positional parameter after a keyword one")
        else:
            pos.append(part)
    return pos, kw


def unknown(name: str) -> str:
    """The hint for an unknown distribution name."""
    near = difflib.get_close_matches(name, ["normal", "uniform", "choice", *scipy_names()], n=1,
                                     cutoff=0.6)
    hint = f"did you mean {near[0]}? " if near else ""
    return (f"{hint}use normal(mu,sd), uniform(a,b), choice(v1,v2,...) or a scipy.stats "
            "distribution with its parameters, e.g. truncnorm(-2,2,loc=0.15,scale=0.02)")


def scipy_distribution(name: str, args: list[float],
                       kwargs: list[tuple[str, float]]) -> ScipyDistribution:
    """A validated scipy distribution; ValueError with the fix in words if it is not one."""
    import numpy as np

    d = ScipyDistribution(name, tuple(args), tuple(kwargs))
    try:
        with np.errstate(all="ignore"):
            q = d.frozen.ppf([0.001, 0.5, 0.999])
    except TypeError as err:  # wrong number or names of parameters
        why = str(err).split(")", 1)[-1].strip() or str(err)
        raise ValueError(f"{d}: {why}; write {signature(name)}") from None
    if not np.all(np.isfinite(q)):
        raise ValueError(f"{d} has invalid parameters (scipy gives no values for them); "
                         f"write {signature(name)} with valid ones")
    if not math.isfinite(float(q[1])):
        raise ValueError(f"{d}: no median; write {signature(name)}")
    return d
