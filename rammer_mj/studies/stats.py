"""What a study's rows say: shares with their Wilson intervals, and summaries per group.

A sweep over both motors and eight elevations is not one population: its
mean end velocity says nothing.  :func:`groups` splits the rows by the varied
keys other than the one on the x axis (motor, friction, …) and
:func:`group_summary` gives each group its own figures.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

__all__ = ["FAILURES", "Share", "group_summary", "groups", "outcome_share", "outcome_shares",
           "outside_share", "share", "wilson_interval"]

# Below/above Table 1 or not rammed: outside the recommendation of every source.
OUTSIDE = ("below", "above", "not rammed")
# The cycle's outcomes (MODEL.md §7d) a designer needs the rate of: the reliability figures.
FAILURES = ("fell back", "not rammed")


def wilson_interval(k: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """Wilson score interval of a proportion k/n (scipy's ``binomtest(...).proportion_ci``)."""
    if n <= 0:
        return (0.0, 1.0)
    from scipy.stats import binomtest

    ci = binomtest(int(k), int(n)).proportion_ci(confidence_level=confidence, method="wilson")
    return (float(ci.low), float(ci.high))


@dataclass(frozen=True)
class Share:
    """k of n trials, with the 95 % Wilson interval of the share."""

    k: int
    n: int
    lo: float
    hi: float

    @property
    def value(self) -> float:
        return self.k / self.n if self.n else math.nan

    def text(self) -> str:
        if not self.n:
            return "n/a (no trial ran)"
        return (f"{self.k} of {self.n} = {100 * self.value:.1f} % "
                f"(95 % Wilson CI {100 * self.lo:.1f}–{100 * self.hi:.1f} %)")


def share(rows: Sequence[Mapping[str, Any]], pred) -> Share:
    """The share of trials without an error for which ``pred(row)`` holds."""
    ok = [r for r in rows if not r.get("error")]
    k = sum(1 for r in ok if pred(r))
    return Share(k, len(ok), *wilson_interval(k, len(ok)))


def outcome_share(rows: Sequence[Mapping[str, Any]], outcome: str) -> Share:
    """The share of trials that ended ``outcome`` among those with an outcome (no error; a
    trial run with ``control.mode = "ram"`` has none, so a ram-mode study gives 0 of 0)."""
    return share([r for r in rows if r.get("outcome") is not None],
                 lambda r: r.get("outcome") == outcome)


def outcome_shares(rows: Sequence[Mapping[str, Any]]) -> dict[str, Share]:
    """``{"fell back": Share, "not rammed": Share}`` (:data:`FAILURES`)."""
    return {o: outcome_share(rows, o) for o in FAILURES}


def outside_share(rows: Sequence[Mapping[str, Any]]) -> tuple[int, int, tuple[float, float]]:
    """Trials outside Table 1 (below, above or not rammed) among those without an error."""
    s = share(rows, lambda r: r.get("verdict") in OUTSIDE)
    return s.k, s.n, (s.lo, s.hi)


def groups(rows: Sequence[Mapping[str, Any]], keys: Sequence[str]
           ) -> dict[tuple, list[Mapping[str, Any]]]:
    """Rows split by the values of ``keys`` (in the order the values first appear)."""
    out: dict[tuple, list[Mapping[str, Any]]] = {}
    for r in rows:
        out.setdefault(tuple(r.get(k) for k in keys), []).append(r)
    return out


def _stats(xs: list[float]) -> dict[str, float]:
    n = len(xs)
    mean = sum(xs) / n
    sd = math.sqrt(sum((x - mean) ** 2 for x in xs) / (n - 1)) if n > 1 else 0.0
    return {"mean": mean, "sd": sd, "min": min(xs), "max": max(xs)}


def group_summary(rows: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """One group's figures: counts of verdicts and of outcomes, the shares that fell back
    and were not rammed (:func:`outcome_shares`), and the end velocity, time to ram and
    peak p1 over the rammed trials."""
    ok = [r for r in rows if not r.get("error")]
    rammed = [r for r in ok if r.get("rammed")]
    verdicts: dict[str, int] = {}
    for r in ok:
        verdicts[r.get("verdict")] = verdicts.get(r.get("verdict"), 0) + 1
    outcomes: dict[str, int] = {}
    for r in ok:
        if r.get("outcome") is not None:
            outcomes[r["outcome"]] = outcomes.get(r["outcome"], 0) + 1
    out: dict[str, Any] = {"n": len(rows), "failed": len(rows) - len(ok), "rammed": len(rammed),
                           "verdicts": verdicts, "outcomes": outcomes,
                           "shares": outcome_shares(rows),
                           "warned": sum(1 for r in ok if r.get("warnings"))}
    for col in ("v_shell_end", "t_ram"):
        xs = [float(r[col]) for r in rammed if r.get(col) is not None]
        out[col] = _stats(xs) if xs else None
    xs = [float(r["p1_max"]) for r in ok if r.get("p1_max") is not None]
    out["p1_max"] = _stats(xs) if xs else None
    return out
