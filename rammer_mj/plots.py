"""Figures in people's units: the ram (paper Figs. 5–8) and the motor comparison."""

from __future__ import annotations

import io

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from .results import TABLE1_SEPARATE_PROJECTILE, TrialResult  # noqa: E402

__all__ = ["plot_ram"]  # plot_compare: rammer_mj.studies.plot_compare (still importable here)


def _title(r: TrialResult) -> str:
    s = r.summary
    j = s["config"]["mechanics"]["elevation_deg"]
    if s["rammed"]:
        end = f"rammed in {s['t_ram']:.3f} s at {s['v_shell_end']:.2f} m/s ({s['verdict']} Table 1)"
    else:
        end = f"not rammed: {s['reason']}"
    return f"{s['motor']} motor, elevation {j:g}°: {end}"


def _panels(axes, r: TrialResult, label: str = "", style: str = "-",
            annotate: bool = True) -> None:
    t = r["t"]
    ax_v, ax_p = axes
    suffix = f" ({label})" if label else ""
    ax_v.plot(t, r["v_shell"], style, color="tab:green", lw=1.6, label=f"shell $v_s${suffix}")
    ax_v.plot(t, r["v_rammer"], style, color="tab:blue", lw=1.2, label=f"rammer $v_r${suffix}")
    ax_p.plot(t, r["p1"] / 1e6, style, color="tab:red", lw=1.2, label=f"$p_1$ input{suffix}")
    ax_p.plot(t, r["p2"] / 1e6, style, color="tab:purple", lw=1.2, label=f"$p_2$ output{suffix}")
    s = r.summary
    for ax in axes:
        if s["t_engage"] is not None:
            ax.axvline(s["t_engage"], color="0.6", lw=0.8, ls=":")
        if s["rammed"]:
            ax.axvline(s["t_ram"], color="k", lw=1.0, ls="--")
    if s["rammed"]:
        ax_v.plot([s["t_ram"]], [s["v_shell_end"]], "o", color="tab:green", ms=5)
    if s["rammed"] and annotate:
        ax_v.annotate(f"end position\n{s['t_ram']:.3f} s, {s['v_shell_end']:.2f} m/s",
                      (s["t_ram"], s["v_shell_end"]), textcoords="offset points",
                      xytext=(-8, -34), ha="right", fontsize=8)


def _decorate(ax_v, ax_p) -> None:
    lo, hi = TABLE1_SEPARATE_PROJECTILE
    ax_v.axhspan(lo, hi, color="tab:green", alpha=0.07, lw=0,
                 label=f"Table 1: {lo:g}–{hi:g} m/s (projectile)")
    ax_v.set_ylabel("velocity [m/s]")
    ax_p.set_ylabel("pressure [MPa]")
    ax_p.set_xlabel("time [s]")
    for ax in (ax_v, ax_p):
        ax.grid(True, lw=0.4, alpha=0.6)
        ax.legend(loc="best", fontsize=8, framealpha=0.85)


def _png(fig) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=120)
    plt.close(fig)
    return buf.getvalue()


def plot_ram(r: TrialResult) -> bytes:
    """Shell and rammer velocity (Figs. 5, 7) and p1/p2 (Figs. 6, 8), as PNG bytes."""
    fig, axes = plt.subplots(2, 1, figsize=(9, 6.5), sharex=True, constrained_layout=True)
    _panels(axes, r)
    _decorate(*axes)
    axes[1].set_xlim(0, r["t"][-1] * 1.02)
    axes[0].set_title(_title(r), fontsize=10)
    axes[1].annotate("dotted: clearance taken up; dashed: end position", (0.01, 0.02),
                     xycoords="axes fraction", fontsize=7, color="0.4")
    return _png(fig)


def __getattr__(name: str):
    if name == "plot_compare":  # moved to the studies package (compare.png)
        from .studies.plot_compare import plot_compare

        return plot_compare
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
