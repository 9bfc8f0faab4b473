"""compare.png: the two motors side by side (the paper's Figs. 5–8), any number of elevations.

One column per motor (or design), velocities at the top, pressures below
them, and the forces at the bottom — the drive's (F_RAM, or M_T/i at the rack,
whose level against the seated shell is the held thrust) and the band's in the
cone — time from 0, over the whole cycle.  At one elevation the signals have
ram.png's colours; at several, each elevation has one colour (a sequential
map, low to high) and the signals are told apart by line style (shell, p1 and
the drive solid; rammer, p2 and the band dashed).  The legend stands outside
the axes, so no curve is hidden behind it; a dot marks each end position.
"""

from __future__ import annotations

import io
from collections.abc import Sequence

from ..results import TrialResult
from ..table1 import band

__all__ = ["compare_figure", "plot_compare"]

_MOTOR = {"linear": "linear motor (regenerative cylinder)",
          "rotary": "rotary motor (pinion and rack)"}
# ram.png's colours, for a single elevation
_SIGNAL = {"v_shell": "tab:green", "v_rammer": "tab:blue", "p1": "tab:red", "p2": "tab:purple",
           "force_ram": "#17becf", "force_band": "#8c564b"}


def _elevation(r: TrialResult) -> float:
    return float(r.summary["config"]["mechanics"]["elevation_deg"])


def _end_text(r: TrialResult) -> str:
    s = r.summary
    sus = ", SUSPECT" if s.get("suspect") else ""
    if s["rammed"]:
        text = f"rammed in {s['t_ram']:.3f} s at {s['v_shell_end']:.2f} m/s ({s['verdict']}{sus})"
        if s.get("outcome"):
            text += f"\n{s['outcome']}"
            if s.get("s_max") is not None:
                text += f" {s['s_max'] * 1e3:.1f} mm deep"
            if s.get("f_held") is not None:
                text += f", held thrust {s['f_held'] / 1e3:.2f} kN"
        return text
    return f"not rammed: {s['reason']}{sus}"


def plot_compare(columns: Sequence[Sequence[TrialResult]],
                 titles: Sequence[str] | None = None) -> bytes:
    """compare.png's bytes: ``columns`` = [linear results, rotary results] (or a design's
    each), an elevation each; ``titles`` the columns' titles (default: by motor)."""
    buf = io.BytesIO()
    compare_figure(columns, titles).savefig(buf, format="png", dpi=110)
    return buf.getvalue()


def compare_figure(columns: Sequence[Sequence[TrialResult]],
                   titles: Sequence[str] | None = None):
    """The matplotlib Figure of :func:`plot_compare`."""
    from matplotlib import colormaps
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D

    n = len(columns)
    elevations = sorted({_elevation(r) for results in columns for r in results})
    many = len(elevations) > 1
    cmap = colormaps["viridis"]

    def colour(j: float, signal: str) -> str:
        if not many:
            return _SIGNAL[signal]
        k = elevations.index(j) / max(len(elevations) - 1, 1)
        return cmap(0.9 * k)

    fig = Figure(figsize=(6.0 * n + (2.2 if many else 0.0), 9.5), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(3, n, sharex=True, sharey="row", squeeze=False)
    kind = columns[0][0].config["ammunition.kind"] if columns and columns[0] else "projectile"
    b = band(kind)
    for c, results in enumerate(columns):
        ax_v, ax_p, ax_f = axes[:, c]
        lo, hi = b.safe
        ax_v.axhspan(lo, hi, color="tab:green", alpha=0.07, lw=0)
        for r in sorted(results, key=_elevation):
            j, t, s = _elevation(r), r["t"], r.summary
            ax_v.plot(t, r["v_shell"], "-", color=colour(j, "v_shell"), lw=1.5)
            ax_v.plot(t, r["v_rammer"], "--", color=colour(j, "v_rammer"), lw=1.0)
            ax_p.plot(t, r["p1"] / 1e6, "-", color=colour(j, "p1"), lw=1.2)
            ax_p.plot(t, r["p2"] / 1e6, "--", color=colour(j, "p2"), lw=1.0)
            ax_f.plot(t, r["force_ram"] / 1e3, "-", color=colour(j, "force_ram"), lw=1.2)
            ax_f.plot(t, r["force_band"] / 1e3, "--", color=colour(j, "force_band"), lw=1.0)
            if s["rammed"]:
                ax_v.plot([s["t_ram"]], [s["v_shell_end"]], "o", color=colour(j, "v_shell"),
                          ms=5, mec="k", mew=0.5)
        motor = results[0].summary["motor"] if results else "?"
        title = titles[c] if titles is not None else _MOTOR.get(motor, f"{motor} motor")
        if not many and results:
            title += f", elevation {elevations[0]:g}°\n{_end_text(results[0])}"
        ax_v.set_title(title, fontsize=10)
        ax_f.set_xlabel("time [s]")
        for ax in (ax_v, ax_p, ax_f):
            ax.grid(True, lw=0.4, alpha=0.6)
    axes[0, 0].set_ylabel("velocity [m/s]")
    axes[1, 0].set_ylabel("pressure [MPa]")
    axes[2, 0].set_ylabel("force [kN]")
    t_end = max((r["t"][-1] for results in columns for r in results), default=1.0)
    axes[1, 0].set_xlim(0.0, t_end * 1.02)
    axes[0, 0].set_ylim(bottom=min(0.0, *(float(min(r["v_shell"].min(), r["v_rammer"].min()))
                                          for results in columns for r in results)))
    axes[1, 0].set_ylim(bottom=min(0.0, *(float(min(r["p1"].min(), r["p2"].min())) / 1e6
                                          for results in columns for r in results)))

    handles = []
    if many:
        handles += [Line2D([], [], color=colour(j, ""), lw=2.5, label=f"{j:g}°")
                    for j in elevations]
        grey = "0.35"
        handles += [Line2D([], [], color=grey, ls="-", lw=1.5,
                           label="shell $v_s$, $p_1$ input,\ndrive force (held thrust)"),
                    Line2D([], [], color=grey, ls="--", lw=1.0,
                           label="rammer $v_r$, $p_2$ output,\nband force in the cone")]
    else:
        handles += [Line2D([], [], color=_SIGNAL["v_shell"], lw=1.5, label="shell $v_s$"),
                    Line2D([], [], color=_SIGNAL["v_rammer"], ls="--", lw=1.0,
                           label="rammer $v_r$"),
                    Line2D([], [], color=_SIGNAL["p1"], lw=1.2, label="$p_1$ input"),
                    Line2D([], [], color=_SIGNAL["p2"], ls="--", lw=1.0, label="$p_2$ output"),
                    Line2D([], [], color=_SIGNAL["force_ram"], lw=1.2,
                           label="drive force F_RAM\n(its level against the\nshell: held thrust)"),
                    Line2D([], [], color=_SIGNAL["force_band"], ls="--", lw=1.0,
                           label="band force in the cone")]
    handles += [Line2D([], [], color="tab:green", alpha=0.3, lw=8,
                       label=f"Table 1: {b.text()}\n({b.label})"),
                Line2D([], [], marker="o", ls="none", color="0.5", mec="k", mew=0.5,
                       label="end position")]
    first = next((r for results in columns for r in results), None)
    if first is not None:
        from .labels import identity

        fig.suptitle(identity(first.config, ["motor", "mechanics.elevation_deg"])
                     + ("" if many else f", elevation {elevations[0]:g}°"), fontsize=10)
    fig.legend(handles=handles, loc="outside right upper", fontsize=8,
               title="elevation" if many else None, title_fontsize=8, frameon=False)
    return fig
