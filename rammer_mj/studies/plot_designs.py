"""compare.png of ``rammer-mj compare --designs``: the shell's end velocity against the pump's
flow limit, a line per design and elevation, Table 1's band, and where the paper's remark holds.

Filled markers are good trials (within Table 1, and seated in a cycle), open ones
are not (drawn at 0 when the shell never reached the end position); a dashed line
is the same design on eq. 15's unlimited source; the shaded span is the flow limits
at which the original design fails and the regenerative one does not.
"""

from __future__ import annotations

import io

from ..table1 import band

__all__ = ["designs_figure", "plot_designs"]

_COLOUR = {"original": "tab:red", "regenerative": "tab:blue", "rotary": "tab:green"}


def plot_designs(report) -> bytes:
    buf = io.BytesIO()
    designs_figure(report).savefig(buf, format="png", dpi=110)
    return buf.getvalue()


def designs_figure(report):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.ticker import NullFormatter, ScalarFormatter

    from .designs import LABELS

    elevations = report["elevations"]
    fig = Figure(figsize=(7.5, 3.6 * len(elevations) + 0.6), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(len(elevations), 1, squeeze=False)[:, 0]
    b = band(report["config"]["ammunition.kind"])
    for ax, j in zip(axes, elevations, strict=True):
        swept = {r["design"] for r in report["sweep"]}
        for d in [d for d in report["designs"] if d in swept]:   # in the order asked
            pts = [r for r in report["sweep"] if r["design"] == d and r["elevation_deg"] == j]
            q = [r["pump_flow"] * 1e3 for r in pts]
            v = [r["v_shell_end"] if r.get("v_shell_end") is not None else 0.0 for r in pts]
            c = _COLOUR[d]
            ax.plot(q, v, "-", color=c, lw=1.2, label=LABELS[d] + ", pump supply")
            for qi, vi, r in zip(q, v, pts, strict=True):
                ax.plot([qi], [vi], "o", ms=5, color=c, mfc=c if r["good"] else "white")
            ideal = [r for r in report["rows"] if r["design"] == d and r["elevation_deg"] == j]
            if ideal and ideal[0].get("v_shell_end") is not None \
                    and report["config"]["source.kind"] != "pump":
                ax.axhline(ideal[0]["v_shell_end"], color=c, lw=0.9, ls="--",
                           label=f"{LABELS[d]}, eq. 15 source (no flow limit)")
        ax.axhspan(b.safe[0], b.safe[1], color="tab:green", alpha=0.07, lw=0,
                   label=f"Table 1: {b.text()}")
        ax.axhline(b.safe[0], color="tab:green", lw=0.7)
        if report.get("v_min") is not None:
            ax.axhline(report["v_min"], color="k", lw=0.8, ls=":",
                       label=f"design velocity {report['v_min']:g} m/s")
        th = report["thresholds"]
        if (j, "original") in th and (j, "regenerative") in th:
            o_hi, r_hi = th[(j, "original")][1], th[(j, "regenerative")][1]
            top = o_hi if o_hi is not None else report["flows"][-1]
            if r_hi is not None and r_hi < top:
                ax.axvspan(r_hi * 1e3, top * 1e3, color="0.5", alpha=0.18, lw=0,
                           label="the paper's remark holds: original fails, regenerative not")
        ax.set_xscale("log")
        ax.xaxis.set_major_formatter(ScalarFormatter())
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_xticks([q for q in (0.3, 0.5, 1, 1.5, 2, 3, 4.5)
                       if report["flows"][0] * 1e3 <= q <= report["flows"][-1] * 1e3])
        ax.set_xlabel("pump flow limit supply.pump_flow [L/s]")
        ax.set_ylabel("shell velocity at the end position [m/s]")
        ax.set_title(f"elevation {j:g}°  (filled: within Table 1"
                     + ("" if report.get("v_min") is None else f", ≥ {report['v_min']:g} m/s")
                     + (" and seated" if report["cycle"] else "")
                     + "; open: fails, at 0 if not rammed)", fontsize=9)
        ax.set_ylim(bottom=0)
        ax.grid(True, which="both", lw=0.4, alpha=0.5)
        ax.legend(fontsize=7, loc="upper left")
    return fig
