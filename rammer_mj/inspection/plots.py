"""The inspection's figures, in people's units: measured against fitted, residuals, the verdict."""

from __future__ import annotations

import io
from collections.abc import Sequence
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..signals import AMBER, GREEN, RED, SIGNALS  # noqa: E402
from .residuals import CANDIDATE_RATE, RunProblem  # noqa: E402

__all__ = ["plot_run", "plot_verdict"]

_ORDER = ("x_rammer", "x_shell", "v_rammer", "v_shell", "p1", "p2", "q_supply")


def _png(fig, dpi: int = 110) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    plt.close(fig)
    return buf.getvalue()


def plot_run(problem: RunProblem, fitted: dict[str, Any], title: str,
             width: float = 9.0, row: float = 1.45) -> bytes:
    """Each signal of a run: measured points and the fitted reading; residual / σ beside it."""
    sigs = sorted(problem.signals, key=lambda s: _ORDER.index(s.name))
    n = len(sigs)
    fig, axes = plt.subplots(n, 2, figsize=(width, row * n + 0.7), sharex=True,
                             gridspec_kw={"width_ratios": [3.2, 1.0]}, squeeze=False,
                             constrained_layout=True)
    curves = fitted.get("curves", {})
    grid = np.arange(0.0, problem.t_end + 1e-12, 1.0 / CANDIDATE_RATE)
    for k, s in enumerate(sigs):
        meta = SIGNALS[s.name]
        ax, axr = axes[k]
        f = meta.scale
        step = max(1, len(s.t) // 400)   # a readable cloud of points, not a solid band
        ax.plot(s.t[::step], s.y[::step] * f, ".", ms=2.2, color="0.55", label="measured")
        if s.name in curves:
            ax.plot(grid[:len(curves[s.name])], np.asarray(curves[s.name]) * f, "-",
                    color=meta.colour, lw=1.3, label="fitted")
            sim = np.interp(s.t, grid[:len(curves[s.name])], curves[s.name])
            r = (sim - s.y) / s.sigma
            axr.plot(s.t[::step], r[::step], ".", ms=1.8, color=meta.colour)
            rms = float(np.sqrt(np.mean(r * r))) if r.size else float("nan")
            axr.text(0.98, 0.95, f"RMS {rms:.2f} σ", transform=axr.transAxes, ha="right",
                     va="top", fontsize=7, zorder=5,
                     bbox={"boxstyle": "round,pad=0.2", "fc": "white", "ec": "0.7", "alpha": 0.9})
        axr.axhline(0, color="0.3", lw=0.6)
        for y in (-2, 2):
            axr.axhline(y, color="0.6", lw=0.5, ls=":")
        ax.set_ylabel(f"{meta.label.split(' ')[0] if s.name in ('p1', 'p2') else meta.label}"
                      f"\n[{meta.unit}]", fontsize=8)
        axr.set_ylabel("residual / σ", fontsize=7)
        for a in (ax, axr):
            a.grid(True, lw=0.4, alpha=0.5)
            a.tick_params(labelsize=7)
        if k == 0:
            ax.legend(loc="best", fontsize=7, framealpha=0.85, markerscale=3)
    axes[-1, 0].set_xlabel("time [s]", fontsize=8)
    axes[-1, 1].set_xlabel("time [s]", fontsize=8)
    axes[-1, 0].set_xlim(0, problem.t_end * 1.01)
    fig.suptitle(title, fontsize=9)
    return _png(fig)


def plot_verdict(judged: dict[str, Any], title: str, width: float = 7.0,
                 height: float = 3.6) -> bytes:
    """The predicted end-position velocity over elevation, its 95 % band and Table 1's limits."""
    rows: Sequence[dict[str, Any]] = judged["elevations"]
    fig, ax = plt.subplots(figsize=(width, height), constrained_layout=True)
    lo, hi = judged["band"]
    olo, ohi = judged["band_outer"]
    ax.axhspan(lo, hi, color=GREEN, alpha=0.08, lw=0, label=f"Table 1: {lo:g}–{hi:g} m/s")
    if (olo, ohi) != (lo, hi):
        ax.axhspan(olo, lo, color=AMBER, alpha=0.10, lw=0, label="marginal (some sources)")
        ax.axhspan(hi, ohi, color=AMBER, alpha=0.10, lw=0)
    for y in (lo, hi):
        ax.axhline(y, color=GREEN, lw=0.8, ls="--")
    el = np.array([r["elevation_deg"] for r in rows], dtype=float)
    v = np.array([np.nan if r["v_end"] is None else r["v_end"] for r in rows], dtype=float)
    a = np.array([np.nan if r["v_end_p2_5"] is None else r["v_end_p2_5"] for r in rows])
    b = np.array([np.nan if r["v_end_p97_5"] is None else r["v_end_p97_5"] for r in rows])
    if np.isfinite(a).any():
        ax.fill_between(el, a, b, color="tab:blue", alpha=0.18, lw=0,
                        label=f"95 % of {judged['samples']} draws from the fit")
    ax.plot(el, v, "-", color="tab:blue", lw=1.4, label="fitted gun")
    for r, x, y in zip(rows, el, v, strict=True):
        ok = r["verdict"] == "within" and r["p_inside"] >= judged.get("confidence", 0.95)
        colour = GREEN if ok else (AMBER if r["verdict"] in ("within", "marginal") else RED)
        if np.isfinite(y):
            ax.plot([x], [y], "o", color=colour, ms=5, zorder=3)
        else:
            ax.plot([x], [0.0], "x", color=RED, ms=7, mew=2, zorder=3, clip_on=False)
            ax.annotate("not\nrammed", (x, 0.0), xytext=(0, 6), textcoords="offset points",
                        ha="center", va="bottom", fontsize=7, color=RED)
    top = np.nanmax(np.concatenate([b[np.isfinite(b)], v[np.isfinite(v)], [hi * 0.5]]))
    ax.set_ylim(0, max(top * 1.15, lo * 2, min(hi * 1.08, 3 * top)))
    if hi > ax.get_ylim()[1]:
        ax.annotate(f"upper limit {hi:g} m/s above", (0.99, 0.97), xycoords="axes fraction",
                    ha="right", va="top", fontsize=7, color="0.35")
    ax.set_xlabel("elevation [°]", fontsize=8)
    ax.set_ylabel("shell velocity at the end position [m/s]", fontsize=8)
    ax.set_title(title, fontsize=9)
    ax.grid(True, lw=0.4, alpha=0.5)
    ax.tick_params(labelsize=7)
    if el.size:
        ax.set_xlim(el.min() - 3, el.max() + 3)
    ax.legend(loc="upper right", fontsize=7, framealpha=0.9)
    return _png(fig)
