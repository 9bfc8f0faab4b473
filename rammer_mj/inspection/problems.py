"""From measured runs to fitting problems: which samples count, and how much each weighs.

Each signal is weighted by its noise: the standard deviation given in
``[fit.noise]``, else the run's sensors file (noise and quantisation,
√(σ² + Δ²/12)), else an estimate from the data itself — the robust scatter of
the second differences, which for a signal sampled densely is the noise
(a smooth signal's second difference is far smaller), and never below the
quantisation step the readings show.

Samples that carry no information are left out: readings at a sensor's range
limits (saturated), and — for an off-load run — the approach to the front stop,
where the trial ends and the measured trace may go on.
"""

from __future__ import annotations

import math

import numpy as np

from .residuals import RunProblem, SignalData
from .spec import Inspection, RunSpec
from .traces import Channel

__all__ = ["estimate_sigma", "build_problems", "STOP_MARGIN"]

STOP_MARGIN = 0.03   # s: an off-load run's fitted span ends this long before its trace


def estimate_sigma(ch: Channel) -> float:
    """The noise of a channel from its second differences (σ of white noise: MAD·1.4826/√6)."""
    y = ch.y
    d2 = np.diff(y, 2)
    mad = float(np.median(np.abs(d2 - np.median(d2)))) if d2.size else 0.0
    sigma = 1.4826 * mad / math.sqrt(6.0)
    # quantised readings: no error smaller than the step's own Δ/√12
    u = np.unique(y)
    if u.size > 1:
        step = float(np.min(np.diff(u)))
        sigma = max(sigma, step / math.sqrt(12.0))
    span = float(np.ptp(y)) if y.size else 0.0
    return max(sigma, 1e-6 * span, 1e-300)


def _fit_end(run: RunSpec) -> float:
    t_end = run.trace.t_end
    if run.kind != "offload":
        return t_end
    end = t_end - STOP_MARGIN
    x = run.trace.channels.get("x_rammer")
    if x is not None:
        h = run.config["linear.stroke"]
        k = np.flatnonzero(x.y >= 0.97 * h)
        if k.size:
            end = min(end, float(x.t[k[0]]))
    return end


def build_problems(insp: Inspection) -> list[RunProblem]:
    out = []
    for run in insp.runs:
        end = _fit_end(run)
        cfg_values = {k: run.config[k] for k in run.config.given}
        for k in ("mechanics.elevation_deg", "motor", "control.mode"):
            cfg_values[k] = run.config[k]
        prob = RunProblem(run.name, run.kind, cfg_values, end)
        for name, ch in run.trace.channels.items():
            sensor = run.sensors[name] if run.sensors is not None and name in run.sensors \
                else None
            if name in insp.fit.noise:
                sigma, src = insp.fit.noise[name], "fit.noise"
            elif sensor is not None and sensor.sigma > 0:
                sigma, src = sensor.sigma, "sensors file"
            else:
                sigma, src = estimate_sigma(ch), "estimated from the data"
            use = ch.t <= end + 1e-12
            if sensor is not None:
                use &= ~sensor.saturated(ch.y)
            prob.signals.append(SignalData(name, ch.t[use], ch.y[use], float(sigma),
                                           sensor.lag if sensor is not None else 0.0, src))
        out.append(prob)
    return out
