"""Stage 2: the parameters by least squares on the simulated against the measured traces.

The residual is every used sample of every signal of every run,
(simulated reading − measured reading)/σ, so each signal counts by its noise
and the sum of squares is −2 ln(likelihood) for Gaussian noise.  Parameters
with a positive lower bound are fitted as ln(value).  The Jacobian is by
forward differences, one trial per run and parameter, evaluated as one batch
(:func:`~rammer_mj.inspection.parallel.evaluate`).

At the optimum ẑ the covariance is s² (JᵀJ)⁻¹ with s² = Σr²/(N − p) (the
residual scale: exactly 1 when the noise is as weighted and the model fits);
95 % intervals are ẑ ± 1.96 σ_z, mapped back through the scale (so a log-scale
interval is asymmetric and never negative).

Those intervals are a linearisation.  To see where it fails — a parameter whose
cost is flat on one side and a wall on the other, which the local slope cannot
tell — the cost is evaluated at each interval's ends (one batch of 2p trials)
and compared with the quadratic model's ½ δ² (JᵀJ)_jj: :attr:`FitResult.curvature`
is that ratio for the lower and the upper end (1 where the linearisation holds).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..config import ConfigError
from .parallel import evaluate
from .parameters import FitParameter
from .residuals import RunProblem, task

__all__ = ["FitResult", "fit", "Z95", "FD_STEP"]

Z95 = 1.959963984540054
FD_STEP = 1e-3          # forward-difference step in the fit scale (0.1 % of a log parameter,
                        # 0.1 % of the bounds' span of a linear one)


@dataclass
class FitResult:
    params: list[FitParameter]
    z: np.ndarray                      # the optimum in the fit scale
    cov: np.ndarray                    # covariance in the fit scale (inf where not determined)
    jac: np.ndarray                    # J at the optimum (weighted residuals per fit unit)
    residual: np.ndarray               # weighted residuals at the optimum
    s2: float                          # residual scale Σr²/(N − p)
    nfev: int
    njev: int
    status: str
    success: bool
    wall: float
    dt: float                          # the solver step at the optimum [s]
    base: dict[str, Any] = field(default_factory=dict)       # the worker's output at ẑ
    columns: list[dict[str, Any]] = field(default_factory=list)  # ... at ẑ + h e_j
    h: np.ndarray | None = None
    curvature: list[tuple[float, float]] = field(default_factory=list)

    @property
    def values(self) -> dict[str, float]:
        return {p.key: p.from_fit(float(z)) for p, z in zip(self.params, self.z, strict=True)}

    @property
    def sd(self) -> np.ndarray:
        return np.sqrt(np.diag(self.cov))

    def ci95(self) -> list[tuple[float, float]]:
        out = []
        for p, z, s in zip(self.params, self.z, self.sd, strict=True):
            if not math.isfinite(s):
                out.append((-math.inf if not p.log else 0.0, math.inf))
                continue
            lo, hi = z - Z95 * s, z + Z95 * s
            out.append((p.from_fit(lo), p.from_fit(hi)) if (not p.log or hi < 700) else
                       (p.from_fit(lo), math.inf))
        return out

    @property
    def correlation(self) -> np.ndarray:
        sd = self.sd
        with np.errstate(invalid="ignore", divide="ignore"):
            c = self.cov / np.outer(sd, sd)
        c[~np.isfinite(c)] = np.nan
        np.fill_diagonal(c, 1.0)
        return c


def covariance(J: np.ndarray, r: np.ndarray) -> tuple[np.ndarray, float]:
    """s² (JᵀJ)⁻¹ by SVD; directions J does not see get infinite variance."""
    n, p = J.shape
    s2 = float(r @ r) / max(n - p, 1)
    U, S, Vt = np.linalg.svd(J, full_matrices=False)
    tol = S.max() * 1e-9 if S.size else 0.0
    good = S > tol
    inv = np.zeros_like(S)
    inv[good] = 1.0 / S[good] ** 2
    cov = s2 * (Vt.T * inv) @ Vt
    if not np.all(good):
        null = Vt[~good]
        blind = np.any(np.abs(null) > 1e-6, axis=0)
        cov[blind, :] = np.inf
        cov[:, blind] = np.inf
    return cov, s2


class _Objective:
    """fun and jac for least_squares, with one batch of trials each."""

    def __init__(self, problems: list[RunProblem], params: list[FitParameter], cap: float,
                 executor, progress: Callable[[str], None] | None):
        self.problems, self.params, self.cap = problems, params, cap
        self.executor = executor
        self.progress = progress
        self.cache: dict[bytes, np.ndarray] = {}
        self.nfev = self.njev = 0
        self.errors: list[str] = []

    def values(self, z: np.ndarray) -> dict[str, float]:
        return {p.key: p.from_fit(float(v)) for p, v in zip(self.params, z, strict=True)}

    def run(self, points: list[np.ndarray], want: bool = False) -> list[list[dict[str, Any]]]:
        items = [(prob, self.values(z), self.cap, want) for z in points for prob in self.problems]
        out = evaluate(task, items, self.executor)
        k = len(self.problems)
        for o in out:
            if o["error"]:
                self.errors.append(o["error"])
        return [out[i * k:(i + 1) * k] for i in range(len(points))]

    def fun(self, z: np.ndarray) -> np.ndarray:
        key = z.tobytes()
        if key not in self.cache:
            (res,) = self.run([z])
            self.cache[key] = np.concatenate([o["r"] for o in res])
            self.nfev += 1
            if self.progress is not None:
                cost = 0.5 * float(self.cache[key] @ self.cache[key])
                self.progress(f"fit: evaluation {self.nfev}, cost {cost:.6g}")
        return self.cache[key]

    def steps(self, z: np.ndarray) -> np.ndarray:
        hi = np.array([p.fit_bounds[1] for p in self.params])
        h = np.full(len(z), FD_STEP)
        return np.where(z + h > hi, -h, h)   # step inward at an upper bound

    def jac(self, z: np.ndarray) -> np.ndarray:
        r0 = self.fun(z)
        h = self.steps(z)
        pts = [z + h[j] * np.eye(len(z))[j] for j in range(len(z))]
        cols = self.run(pts)
        self.njev += 1
        J = np.empty((len(r0), len(z)))
        for j, res in enumerate(cols):
            J[:, j] = (np.concatenate([o["r"] for o in res]) - r0) / h[j]
        return J


def fit(problems: list[RunProblem], params: list[FitParameter], *, cap: float,
        max_iterations: int = 40, executor=None,
        progress: Callable[[str], None] | None = None) -> FitResult:
    """Fit ``params`` to the problems; the covariance and the traces at the optimum."""
    from scipy.optimize import least_squares

    t0 = time.perf_counter()
    obj = _Objective(problems, params, cap, executor, progress)
    z0 = np.array([p.to_fit(p.start) for p in params])
    r0 = obj.fun(z0)
    if obj.errors:
        raise ConfigError(f"inspection: the trial at the start values cannot run "
                          f"({obj.errors[0]}); change fit.start or the configuration")
    lo = np.array([p.fit_bounds[0] for p in params])
    hi = np.array([p.fit_bounds[1] for p in params])
    if len(r0) <= len(params):
        raise ConfigError(f"inspection: {len(r0)} measured samples cannot fit {len(params)} "
                          "parameters; measure more signals or fit fewer parameters")
    res = least_squares(obj.fun, z0, jac=obj.jac, bounds=(lo, hi), method="trf",
                        x_scale=1.0, max_nfev=max_iterations, xtol=1e-6, ftol=1e-8, gtol=1e-8)
    z = np.clip(res.x, lo, hi)
    # the traces, residuals and Jacobian at the optimum, with what the sensor advice needs
    h = obj.steps(z)
    pts = [z] + [z + h[j] * np.eye(len(z))[j] for j in range(len(z))]
    batches = obj.run(pts, want=True)
    base = batches[0]
    r = np.concatenate([o["r"] for o in base])
    J = np.empty((len(r), len(z)))
    for j, res_j in enumerate(batches[1:]):
        J[:, j] = (np.concatenate([o["r"] for o in res_j]) - r) / h[j]
    cov, s2 = covariance(J, r)
    dt = float(np.nanmin([o["dt"] for o in base])) if base else math.nan
    curv = _curvature(obj, z, r, J, cov, lo, hi)
    return FitResult(params, z, cov, J, r, s2, obj.nfev, obj.njev + 1, res.message,
                     bool(res.success), time.perf_counter() - t0, dt,
                     base={"runs": base}, columns=[{"runs": b} for b in batches[1:]], h=h,
                     curvature=curv)


def _curvature(obj: _Objective, z: np.ndarray, r: np.ndarray, J: np.ndarray, cov: np.ndarray,
               lo: np.ndarray, hi: np.ndarray) -> list[tuple[float, float]]:
    """True over predicted cost rise at each end of each interval (see the module docstring)."""
    sd = np.sqrt(np.diag(cov))
    pts, where = [], []
    for j in range(len(z)):
        if not math.isfinite(sd[j]):
            continue
        for sign in (-1.0, 1.0):
            zz = z.copy()
            zz[j] = float(np.clip(z[j] + sign * Z95 * sd[j], lo[j], hi[j]))
            if zz[j] != z[j]:
                pts.append(zz)
                where.append((j, sign, zz[j] - z[j]))
    out = [(math.nan, math.nan)] * len(z)
    if not pts:
        return out
    c0 = 0.5 * float(r @ r)
    ends: dict[tuple[int, float], float] = {}
    for (j, sign, d), res in zip(where, obj.run(pts), strict=True):
        rr = np.concatenate([o["r"] for o in res])
        predicted = 0.5 * d * d * float(J[:, j] @ J[:, j])
        ends[(j, sign)] = (0.5 * float(rr @ rr) - c0) / predicted if predicted > 0 else math.nan
    return [(ends.get((j, -1.0), math.nan), ends.get((j, 1.0), math.nan)) for j in range(len(z))]
