"""Which parameters these measurements do not settle, and which sensor would.

A parameter is flagged when

- its 95 % interval is wider than its bounds (the data hardly constrain it: not
  identifiable), or spans more than a factor 2 either way (poorly determined),
- the cost at its interval's ends is far from what the linearisation predicts
  (the interval does not hold: a flat side, a wall on the other),
- the fit ended on one of its bounds (the data pull it further), or
- it is correlated with another beyond |r| > 0.95 (the data fix a combination) — a
  warning unless both are still determined within ±10 %, then a note.

For each, the advice tries every sensor the inspection could add — each signal
not yet measured in a run, or measured there at less than CANDIDATE_RATE — at
1 kHz with the noise of the same kind of sensor elsewhere in the inspection (or
a typical one), and says which one narrows the interval most.  It adds the
Fisher information of that sensor, SᵀS/σ² with S the sensitivity of its
reading to the parameters at the optimum, to that of the present measurements,
JᵀJ/s² (the inverse of the fit's covariance).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .fit import Z95, FitResult
from .residuals import CANDIDATE_RATE, RunProblem
from .sensors import Sensor, lag_filter
from .units import LABELS

__all__ = ["Flag", "identifiability", "CORRELATION_LIMIT", "DEFAULT_NOISE"]

CORRELATION_LIMIT = 0.95
DETERMINED = 0.10           # a correlated pair both within ±10 %: a note, not a warning
POORLY = 1.0                # an interval beyond a factor 2 either way: poorly determined
QUADRATIC = 3.0             # the cost at an interval's end within ×/÷3 of the linearised one
DEFAULT_FLOW_LAG = 0.03     # s, a turbine flow meter
# a typical sensor's noise (SI) for a signal the inspection does not measure yet
DEFAULT_NOISE = {"x_rammer": 2e-4, "x_shell": 5e-4, "v_rammer": 5e-3, "v_shell": 5e-3,
                 "p1": 1.5e4, "p2": 1.5e4, "q_supply": 3e-5}
_UNITS = {"x_rammer": ("mm", 1e3), "x_shell": ("mm", 1e3), "v_rammer": ("m/s", 1.0),
          "v_shell": ("m/s", 1.0), "p1": ("kPa", 1e-3), "p2": ("kPa", 1e-3),
          "q_supply": ("L/s", 1e3)}


@dataclass
class Flag:
    key: str
    problem: str  # not identifiable, poorly determined, interval unreliable, at bound, correlated
    message: str
    severity: str = "warning"  # "note": correlated, but both still determined
    sensor: str | None = None
    ci95_with_sensor: tuple[float, float] | None = None
    partner: str | None = None
    correlation: float | None = None

    def to_json(self) -> dict[str, Any]:
        out = {"parameter": self.key, "problem": self.problem, "severity": self.severity,
               "message": self.message, "sensor": self.sensor}
        if self.ci95_with_sensor is not None:
            out["ci95_with_sensor"] = list(self.ci95_with_sensor)
        if self.partner is not None:
            out["partner"], out["correlation"] = self.partner, self.correlation
        return out


@dataclass
class _Candidate:
    run: str
    signal: str
    sensor: Sensor
    info: np.ndarray          # SᵀS/σ²

    def text(self) -> str:
        unit, f = _UNITS[self.signal]
        lag = f", lag {self.sensor.lag * 1e3:g} ms" if self.sensor.lag else ""
        return (f"{LABELS[self.signal]} in run '{self.run}' at {self.sensor.rate:g} Hz from "
                f"the distributor opening (noise {self.sensor.noise * f:.3g} {unit}{lag})")


def _candidates(res: FitResult, problems: list[RunProblem]) -> list[_Candidate]:
    sigma_of: dict[str, float] = {}
    for prob in problems:
        for s in prob.signals:
            sigma_of.setdefault(s.name, s.sigma)
    out = []
    for i, prob in enumerate(problems):
        base = res.base["runs"][i].get("traces")
        if not base or any("traces" not in col["runs"][i] for col in res.columns):
            continue  # a trial that could not run: no sensitivity to offer
        have = {s.name: s for s in prob.signals}
        for name, y0 in base.items():
            s = have.get(name)
            if s is not None and len(s.t) > 1 and \
                    (len(s.t) - 1) / max(s.t[-1] - s.t[0], 1e-12) >= 0.5 * CANDIDATE_RATE:
                continue  # already measured densely here
            sigma = s.sigma if s is not None else sigma_of.get(name, DEFAULT_NOISE[name])
            lag = s.lag if s is not None else (DEFAULT_FLOW_LAG if name == "q_supply" else 0.0)
            t = np.arange(len(y0)) / CANDIDATE_RATE
            S = np.empty((len(y0), len(res.params)))
            for j, col in enumerate(res.columns):
                d = (col["runs"][i]["traces"][name] - y0) / res.h[j]
                S[:, j] = lag_filter(t, d, lag) if lag > 0 else d
            info = S.T @ S / sigma ** 2
            out.append(_Candidate(prob.name, name,
                                  Sensor(name, CANDIDATE_RATE, sigma, 0.0, None, lag), info))
    return out


def _pinv_cov(info: np.ndarray) -> np.ndarray:
    w, V = np.linalg.eigh(0.5 * (info + info.T))
    tol = max(float(w.max()), 0.0) * 1e-12
    inv = np.where(w > tol, 1.0 / np.where(w > tol, w, 1.0), np.inf)
    cov = (V * np.where(np.isfinite(inv), inv, 0.0)) @ V.T
    blind = np.any((np.abs(V[:, ~np.isfinite(inv)]) > 1e-6), axis=1)
    cov[blind, :] = np.inf
    cov[:, blind] = np.inf
    return cov


def _ci(res: FitResult, j: int, sd: float) -> tuple[float, float]:
    p, z = res.params[j], res.z[j]
    if not math.isfinite(sd):
        return (0.0 if p.log else -math.inf, math.inf)
    return p.from_fit(z - Z95 * sd), p.from_fit(min(z + Z95 * sd, 700.0) if p.log else
                                                z + Z95 * sd)


def _width_text(res: FitResult, j: int, sd: float) -> str:
    p = res.params[j]
    if not math.isfinite(sd):
        return "unbounded"
    if p.log:
        return f"×/÷ {math.exp(Z95 * sd):.3g}" if Z95 * sd > 0.2 else \
            f"±{100 * (math.exp(Z95 * sd) - 1):.2g} %"
    return f"±{Z95 * sd * (p.hi - p.lo):.3g} {p.unit}".rstrip()


def identifiability(res: FitResult, problems: list[RunProblem]) -> list[Flag]:
    params, z, sd = res.params, res.z, res.sd
    flags: list[Flag] = []
    corr = res.correlation
    for j, p in enumerate(params):
        lo, hi = p.fit_bounds
        if not math.isfinite(sd[j]) or 2 * Z95 * sd[j] > hi - lo:
            flags.append(Flag(p.key, "not identifiable",
                              f"{p.symbol} ({p.key}) is not identifiable from these "
                              f"measurements: its 95 % interval ({_width_text(res, j, sd[j])}) "
                              "is wider than its bounds"))
        elif not _determined(res, j, POORLY):
            flags.append(Flag(p.key, "poorly determined",
                              f"{p.symbol} ({p.key}) is poorly determined by these "
                              f"measurements: 95 % interval {_width_text(res, j, sd[j])}"))
        elif not _quadratic(res, j):
            a, b = res.curvature[j]
            flags.append(Flag(p.key, "interval unreliable",
                              f"{p.symbol} ({p.key}): the cost at the ends of its 95 % interval "
                              f"rises {_ratio(a)} and {_ratio(b)} of what the linearised fit "
                              "assumes, so the interval does not hold: the data constrain it "
                              "on one side only, or hardly at all"))
        elif min(z[j] - lo, hi - z[j]) <= 1e-6 * (hi - lo):
            side = "lower" if z[j] - lo <= hi - z[j] else "upper"
            flags.append(Flag(p.key, "at bound",
                              f"{p.symbol} ({p.key}) ended on its {side} bound "
                              f"{p.from_fit(z[j]):.4g}: the data pull it further; widen "
                              f"fit.bounds.{p.key}, or the model misses something there"))
    for a in range(len(params)):
        for b in range(a + 1, len(params)):
            r = corr[a, b]
            if math.isfinite(r) and abs(r) > CORRELATION_LIMIT:
                pa, pb = params[a], params[b]
                msg = (f"{pa.symbol} and {pb.symbol} are correlated ({r:+.2f}): these "
                       "measurements fix a combination of them better than each")
                if _determined(res, a, DETERMINED) and _determined(res, b, DETERMINED):
                    flags.append(Flag(pa.key, "correlated", msg + "; both are still determined "
                                      f"({pa.symbol} {_width_text(res, a, sd[a])}, {pb.symbol} "
                                      f"{_width_text(res, b, sd[b])}), and their intervals "
                                      "include the correlation", "note", partner=pb.key,
                                      correlation=float(r)))
                else:
                    flags.append(Flag(pa.key, "correlated", msg, partner=pb.key,
                                      correlation=float(r)))
    if not flags:
        return flags
    cands = _candidates(res, problems)
    info0 = _pinv_info(res)
    for f in flags:
        if f.problem == "at bound" or f.severity == "note":
            continue
        js = [next(i for i, p in enumerate(params) if p.key == f.key)]
        if f.partner is not None:
            js.append(next(i for i, p in enumerate(params) if p.key == f.partner))
        best, best_score, best_cov = None, math.inf, None
        for c in cands:
            cov = _pinv_cov(info0 + c.info)
            score = max(cov[j, j] for j in js)
            if score < best_score:
                best, best_score, best_cov = c, score, cov
        now = max(res.cov[j, j] for j in js)
        if best is None or not (best_score < 0.25 * now):   # at least halves the interval
            f.message += ("; no single added sensor settles it: measure it another way and fix "
                          f"it (fit.start.{f.key} with {f.key} out of fit.parameters)")
            continue
        j0 = js[0]
        new_sd = math.sqrt(best_cov[j0, j0])
        f.sensor = best.text()
        f.ci95_with_sensor = _ci(res, j0, new_sd)
        if f.partner is not None:
            j1 = js[1]
            r_new = best_cov[j0, j1] / math.sqrt(best_cov[j0, j0] * best_cov[j1, j1])
            f.message += (f"; measuring {best.text()} would settle it (correlation "
                          f"{r_new:+.2f}, {params[j0].symbol} {_width_text(res, j0, new_sd)})")
        else:
            f.message += (f"; measuring {best.text()} would settle it "
                          f"({_width_text(res, j0, new_sd)})")
    return flags


def _quadratic(res: FitResult, j: int) -> bool:
    """The cost at both ends of the interval rises as the linearisation predicts (within a
    factor QUADRATIC either way; an end on a bound is not judged)."""
    if not res.curvature:
        return True
    return all(not math.isfinite(c) or 1.0 / QUADRATIC <= c <= QUADRATIC
               for c in res.curvature[j])


def _ratio(c: float) -> str:
    return "as predicted" if not math.isfinite(c) else f"{c:.2g}×"


def _determined(res: FitResult, j: int, within: float = 0.10) -> bool:
    """A 95 % interval within a factor (1 + ``within``) either way (linear scale: half-width
    within ``within``/2 of the bounds' span)."""
    p, sd = res.params[j], res.sd[j]
    if not math.isfinite(sd):
        return False
    if p.log:
        return Z95 * sd <= math.log1p(within)
    lo, hi = p.fit_bounds
    return Z95 * sd <= 0.5 * within * (hi - lo)


def _pinv_info(res: FitResult) -> np.ndarray:
    """JᵀJ/s², the information the present measurements carry."""
    return res.jac.T @ res.jac / max(res.s2, 1e-300)
