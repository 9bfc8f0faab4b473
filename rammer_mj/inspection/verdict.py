"""The inspection's verdict: does this gun, as fitted, ram and seat at every elevation?

With the fitted parameters and their uncertainty — draws from the fitted
covariance (scrambled Sobol points through the normal quantile, so a few dozen
draws cover it evenly; a parameter the data do not determine is drawn
uniformly within its bounds) — it predicts at each elevation the end-position
velocity, its Table 1 verdict (``rammer_mj.table1.verdict`` with
``ammunition.kind``) and, when the trial's summary carries them (the seating
cycle, MODEL.md §7), the outcome and the retention margin.

Acceptance (``[acceptance]``, defaults): the velocity inside Table 1's band at
every elevation with probability ≥ 95 % — the draws' mean and spread, read as
a normal distribution, and the share of draws that ram at all —; and seated at
every elevation (nominal, and in ≥ 95 % of the draws).  A criterion the model
cannot judge (no seating cycle in this build) is "not judged", and the
inspection is then "incomplete", never "pass".
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from ..config import Config, ConfigError
from ..guards import GuardError
from ..table1 import band
from ..table1 import verdict as table1_verdict
from .fit import FitResult
from .parallel import evaluate
from .spec import Inspection

__all__ = ["draws", "predict", "verdict_task", "judge"]

_KEEP = ("rammed", "reason", "v_shell_end", "verdict", "outcome", "outcome_detail",
         "retention_margin", "f_retention", "s_max", "warnings", "suspect", "t_ram")


def draws(res: FitResult, n: int, seed: int) -> list[dict[str, float]]:
    """``n`` parameter sets drawn from the fit (see the module docstring)."""
    if n <= 0:
        return []
    from scipy.stats import norm, qmc

    p = len(res.params)
    u = qmc.Sobol(p, scramble=True, seed=seed).random(n)
    u = np.clip(u, 1e-9, 1 - 1e-9)
    lo = np.array([q.fit_bounds[0] for q in res.params])
    hi = np.array([q.fit_bounds[1] for q in res.params])
    sd = res.sd
    known = np.isfinite(sd)
    z = np.tile(res.z, (n, 1))
    if known.any():
        cov = res.cov[np.ix_(known, known)]
        w, V = np.linalg.eigh(0.5 * (cov + cov.T))
        root = V * np.sqrt(np.clip(w, 0.0, None))
        z[:, known] += norm.ppf(u[:, known]) @ root.T
    if (~known).any():
        z[:, ~known] = lo[~known] + u[:, ~known] * (hi - lo)[~known]
    z = np.clip(z, lo, hi)
    return [{q.key: q.from_fit(float(v)) for q, v in zip(res.params, row, strict=True)}
            for row in z]


def verdict_task(values: Mapping[str, Any]) -> dict[str, Any]:
    """Worker: one trial of the verdict; the summary figures it needs."""
    from ..simulation import run_trial
    from .residuals import timestep_for

    try:
        cfg = Config(dict(values))
        cfg = cfg.replace({"solver.timestep": timestep_for(cfg)})
        s = run_trial(cfg).summary
    except (ConfigError, GuardError) as err:
        return {"error": str(err)}
    out = {k: s.get(k) for k in _KEEP}
    out["error"] = None
    return out


def _gun(insp: Inspection, values: Mapping[str, float]) -> dict[str, Any]:
    """The configuration the verdict predicts with: the base, the gun's motor, the fit."""
    shell_runs = [r for r in insp.runs if r.kind != "offload"] or insp.runs
    given = {k: insp.base[k] for k in insp.base.given}
    given.update({"motor": shell_runs[0].motor, "control.mode": "cycle"})
    given.update(values)
    return given


def predict(insp: Inspection, res: FitResult, executor=None) -> dict[str, Any]:
    """Nominal and drawn trials at every elevation of ``[verdict]``."""
    elev = insp.verdict.elevations
    sets = [res.values] + draws(res, insp.verdict.samples, insp.verdict.seed)
    items = []
    for j in elev:
        for values in sets:
            items.append({**_gun(insp, values), "mechanics.elevation_deg": j})
    out = evaluate(verdict_task, items, executor)
    k = len(sets)
    return {"elevations": elev, "sets": sets,
            "trials": [out[i * k:(i + 1) * k] for i in range(len(elev))]}


def _normal_inside(v: np.ndarray, lo: float, hi: float) -> float:
    if v.size == 0:
        return 0.0
    from scipy.stats import norm

    m, s = float(np.mean(v)), float(np.std(v, ddof=1)) if v.size > 1 else 0.0
    if s <= 0:
        return float(lo <= m <= hi)
    return float(norm.cdf((hi - m) / s) - norm.cdf((lo - m) / s))


def judge(insp: Inspection, pred: dict[str, Any]) -> dict[str, Any]:
    """Per elevation figures, each criterion and the overall status (see the module docstring)."""
    acc = insp.acceptance
    kind = insp.base["ammunition.kind"]
    b = band(kind)
    lo, hi = b.safe
    rows = []
    fails: list[str] = []
    unjudged: list[str] = []
    warnings: list[str] = []
    seat_known = True
    for j, trials in zip(pred["elevations"], pred["trials"], strict=True):
        nom, drawn = trials[0], trials[1:]
        if nom.get("error"):
            raise ConfigError(f"inspection: the fitted gun cannot be simulated at {j:g}° "
                              f"({nom['error']})")
        ok = [t for t in drawn if not t.get("error")]
        v = np.array([t["v_shell_end"] for t in ok if t.get("rammed")
                      and t.get("v_shell_end") is not None])
        rammed_share = (len(v) / len(ok)) if ok else float(bool(nom.get("rammed")))
        p_in = rammed_share * _normal_inside(v, lo, hi) if ok else \
            float(nom.get("verdict") == "within")
        row: dict[str, Any] = {
            "elevation_deg": j,
            "v_end": nom.get("v_shell_end"),
            "verdict": table1_verdict(nom.get("v_shell_end"), bool(nom.get("rammed")), kind),
            "reason": nom.get("reason"),
            "v_end_p2_5": float(np.percentile(v, 2.5)) if v.size else None,
            "v_end_p97_5": float(np.percentile(v, 97.5)) if v.size else None,
            "v_end_sd": float(np.std(v, ddof=1)) if v.size > 1 else None,
            "p_inside": p_in,
            "draws": len(ok),
            "rammed_share": rammed_share,
            "outcome": nom.get("outcome"),
            "retention_margin": nom.get("retention_margin"),
            "warnings": list(nom.get("warnings") or []),
        }
        have_seat = nom.get("outcome") is not None
        seat_known &= have_seat
        if have_seat:
            seated = [t.get("outcome") == "seated" for t in ok]
            row["seated_share"] = float(np.mean(seated)) if seated else \
                float(nom["outcome"] == "seated")
            margins = [t["retention_margin"] for t in ok if t.get("retention_margin") is not None]
            row["retention_margin_p5"] = float(np.percentile(margins, 5)) if margins else None
        for w in row["warnings"]:
            warnings.append(f"at {j:g}°: {w}")
        rows.append(row)
    crit: dict[str, Any] = {}
    conf = acc.confidence
    if acc.velocity:
        bad = [r for r in rows if r["verdict"] != "within" or r["p_inside"] < conf]
        text = [f"{r['elevation_deg']:g}°: {_vtext(r)}, P(inside {lo:g}–{hi:g} m/s) = "
                f"{r['p_inside']:.2f}" for r in bad]
        crit["velocity"] = {"status": "fail" if bad else "pass",
                            "rule": f"end velocity inside Table 1 ({b.label}: {b.text()}) at "
                                    f"every elevation with probability ≥ {conf:g}",
                            "failed": text}
        if bad:
            fails.append("velocity outside Table 1 at " + "; ".join(text))
    if acc.seated:
        rule = f"seated at every elevation (nominal, and in ≥ {conf:g} of the draws)"
        if not seat_known:
            crit["seated"] = {"status": "not judged", "rule": rule,
                              "why": "this build of rammer-mj does not simulate the seating "
                                     "cycle (MODEL.md §7); set acceptance.seated = false to "
                                     "judge the velocity alone"}
            unjudged.append("seating not judged: this build does not simulate the seating "
                            "cycle (MODEL.md §7)")
        else:
            bad = [r for r in rows if r["outcome"] != "seated" or r["seated_share"] < conf]
            text = [f"{r['elevation_deg']:g}°: {r['outcome']} (seated in "
                    f"{100 * r['seated_share']:.0f} % of the draws)" for r in bad]
            crit["seated"] = {"status": "fail" if bad else "pass", "rule": rule, "failed": text}
            if bad:
                fails.append("not seated at " + "; ".join(text))
    if acc.retention_margin_min is not None:
        m_min = acc.retention_margin_min
        rule = f"retention margin ≥ {m_min:g} at every elevation above 0° (5th percentile)"
        if not seat_known:
            crit["retention_margin"] = {"status": "not judged", "rule": rule,
                                        "why": "no seating cycle in this build"}
            unjudged.append("retention margin not judged: no seating cycle in this build")
        else:
            bad = [r for r in rows if r["elevation_deg"] > 0 and (
                r.get("retention_margin_p5") is None or r["retention_margin_p5"] < m_min)]
            text = [f"{r['elevation_deg']:g}°: {r.get('retention_margin_p5')}" for r in bad]
            crit["retention_margin"] = {"status": "fail" if bad else "pass", "rule": rule,
                                        "failed": text}
            if bad:
                fails.append("retention margin below " + f"{m_min:g} at " + "; ".join(text))
    if not rows:
        status = "incomplete"
        unjudged.append("no elevations to judge (verdict.elevations = [])")
    else:
        status = "fail" if fails else ("incomplete" if unjudged else "pass")
    held = [_HELD[name] for name, c in crit.items() if c["status"] == "pass"]
    reason = "; ".join(fails) if fails else "; ".join(held + unjudged)
    return {"status": status, "reason": reason, "criteria": crit, "elevations": rows,
            "band": [lo, hi], "band_outer": list(b.outer), "kind": kind, "confidence": conf,
            "samples": insp.verdict.samples, "seed": insp.verdict.seed,
            "warnings": warnings, "seating_modelled": bool(rows) and seat_known}


_HELD = {"velocity": "end velocity inside Table 1 at every elevation",
         "seated": "seated at every elevation",
         "retention_margin": "retention margin above the minimum at every elevation"}


def _vtext(r: dict[str, Any]) -> str:
    if r["v_end"] is None:
        return f"not rammed ({r['reason']})"
    span = "" if r["v_end_p2_5"] is None else \
        f" (95 % of draws {r['v_end_p2_5']:.3f}–{r['v_end_p97_5']:.3f})"
    return f"{r['v_end']:.3f} m/s{span}"
