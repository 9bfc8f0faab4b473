"""Figures in people's units: the ram (paper Figs. 5–8) and the motor comparison."""

from __future__ import annotations

import io
import textwrap
from typing import TYPE_CHECKING

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .signals import OUTCOME_COLOURS, VERDICT_COLOURS, signal  # noqa: E402
from .table1 import TABLE1_SEPARATE_PROJECTILE, band  # noqa: E402

if TYPE_CHECKING:  # the plot reads a result; it does not import the module that makes one
    from .results import TrialResult

# plot_compare: rammer_mj.studies.plot_compare (still importable here)
__all__ = ["plot_ram", "identity", "verdict_text", "outcome_text"]


def _png(fig) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=120)
    plt.close(fig)
    return buf.getvalue()


def identity(s: dict) -> str:
    """Which run this is: round, tray friction, linkage, supply, elevation, motor (one line)."""
    c = s["config"]
    am, me, src = c["ammunition"], c["mechanics"], c["source"]
    kind = band(am["kind"]).label
    preset = "" if am["preset"] == "custom" else f"{am['preset']} "
    supply = f"{src['pressure_mean'] / 1e6:.2f} MPa"
    if src["pressure_amplitude"] > 0:
        supply += (f" ± {src['pressure_amplitude'] / 1e6:.2f} MPa at "
                   f"{src['pulsation_frequency']:g} Hz")
    if src.get("kind") == "pump":   # MODEL.md §8: the supply node instead of eq. 15
        sp = c["supply"]
        cut = sp["compensator_pressure"] + sp["compensator_band"]
        supply = f"pump {sp['pump_flow'] * 1e3:.2g} L/s, {cut / 1e6:.2f} MPa"
    if c.get("linear", {}).get("circuit") == "differential" and s["motor"] == "linear":
        supply += ", differential"
    return (f"{s['motor']} motor, {preset}round {am['projectile_mass']:g} kg ({kind}), "
            f"elevation {me['elevation_deg']:g}°, tray friction f = {me['tray_friction']:g}, "
            f"k_RAM = {me['linkage_stiffness'] / 1e3:g} kN/m, supply {supply}")


def verdict_text(s: dict) -> tuple[str, str]:
    """(the ram's Table 1 verdict in words, its colour); a suspect run is amber, never green."""
    lo, hi = s.get("table1_band") or TABLE1_SEPARATE_PROJECTILE
    if s["rammed"]:
        text = (f"end position at {s['t_ram']:.3f} s, {s['v_shell_end']:.2f} m/s: "
                f"{s['verdict']} Table 1 ({lo:g}–{hi:g} m/s)")
    else:
        text = f"not rammed: {s['reason']}"
    key = s["verdict"]
    if s.get("suspect"):
        text += " — SUSPECT (warnings)"
        key = "suspect" if key in ("within", "marginal") else key
    return text, VERDICT_COLOURS.get(key, VERDICT_COLOURS["not rammed"])


def outcome_text(s: dict) -> tuple[str, str] | None:
    """(the cycle's outcome in words, its colour), None for a ram."""
    if s.get("outcome") is None:
        return None
    text = f"outcome: {s['outcome_detail'] or s['outcome']}"
    if s.get("cycle_time") is not None:
        text += f"; cycle {s['cycle_time']:.2f} s, oil {s['oil_cycle'] * 1e3:.2f} L"
    else:
        text += f"; cycle not complete ({s['reason']})"
    colour = OUTCOME_COLOURS.get(s["outcome"], OUTCOME_COLOURS[None])
    if s.get("suspect") and s["outcome"] == "seated":
        colour = VERDICT_COLOURS["suspect"]
    return text, colour


def _line(ax, r: TrialResult, column: str, values=None, **kw):
    sig = signal(column)
    y = r[column] if values is None else values
    return ax.plot(r["t"], sig.display(y), color=sig.colour, label=f"{sig.label} [{sig.unit}]",
                   **kw)


def _marks(axes, s: dict, t_end: float) -> None:
    """Dotted: clearance taken up; dashed: end position; dash-dot: reversal; solid: cycle end."""
    for ax in axes:
        if s["t_engage"] is not None:
            ax.axvline(s["t_engage"], color="0.6", lw=0.8, ls=":")
        if s["rammed"]:
            ax.axvline(s["t_ram"], color="k", lw=1.0, ls="--")
        if s.get("t_reverse") is not None:
            ax.axvline(s["t_reverse"], color="tab:red", lw=0.9, ls="-.")
        if s.get("cycle_time") is not None:
            ax.axvline(s["cycle_time"], color="k", lw=0.9, ls="-")


def _distributor_bands(ax, r: TrialResult) -> None:
    """Shade the distributor's switching, retract and neutral stretches."""
    if "distributor" not in r.series:
        return
    words = r["distributor"]
    t = r["t"]
    shades = {"switching": "0.80", "retract": "0.92", "neutral": "#d9e4f0"}
    start = 0
    for k in range(1, len(words) + 1):
        if k == len(words) or words[k] != words[start]:
            if words[start] in shades:
                ax.axvspan(t[start], t[min(k, len(t) - 1)], color=shades[words[start]],
                           alpha=0.6, lw=0, zorder=0)
            start = k


def plot_ram(r: TrialResult) -> bytes:
    """The trial as PNG bytes: velocities (Figs. 5, 7), pressures (Figs. 6, 8), and the
    forces on the shell with the gap head to shell (the regime at the end position);
    a cycle also shows the distributor's stretches, the reversal and the cycle's end."""
    s = r.summary
    fig, axes = plt.subplots(3, 1, figsize=(10, 9.4), sharex=True,
                             gridspec_kw={"height_ratios": [1.15, 1.0, 1.0]})
    ax_v, ax_p, ax_f = axes
    t = r["t"]
    t_end = float(t[-1]) if len(t) else 1.0
    for ax in axes:
        _distributor_bands(ax, r)
    _line(ax_v, r, "v_shell", lw=1.6)
    _line(ax_v, r, "v_rammer", lw=1.1)
    lo, hi = s.get("table1_band") or TABLE1_SEPARATE_PROJECTILE
    # Table 1 judges the velocity at the end position: its band spans the ram only
    t_judge = s["t_ram"] if s["rammed"] else t_end
    ax_v.fill_between([0.0, t_judge], lo, hi, color=VERDICT_COLOURS["within"], alpha=0.09, lw=0,
                      label=f"Table 1: {lo:g}–{hi:g} m/s "
                            f"({band(r.config['ammunition.kind']).label})")
    ax_v.axhline(0.0, color="0.5", lw=0.5)
    if s["rammed"]:
        ax_v.plot([s["t_ram"]], [s["v_shell_end"]], "o", color=signal("v_shell").colour, ms=5)
        regime = "engaged" if s.get("engaged_at_end") else \
            f"shell {s['gap_at_end'] * 1e3:.0f} mm ahead of the head" \
            if s.get("gap_at_end") is not None else ""
        ax_v.annotate(f"end position {s['t_ram']:.3f} s\n{s['v_shell_end']:.2f} m/s, {regime}",
                      (s["t_ram"], s["v_shell_end"]), textcoords="offset points",
                      xytext=(-8, -36), ha="right", fontsize=8)
    k_peak = int(np.argmax(r["v_shell"])) if len(t) else 0
    if s.get("warnings") and any(w.startswith("peak shell velocity") for w in s["warnings"]):
        ax_v.plot([t[k_peak]], [r["v_shell"][k_peak]], "v", color=VERDICT_COLOURS["suspect"],
                  ms=7, label=f"peak {r['v_shell'][k_peak]:.2f} m/s above Table 1")
    ax_v.set_ylabel("velocity [m/s]")

    _line(ax_p, r, "p1", lw=1.1)
    _line(ax_p, r, "p2", lw=1.1)
    if "p_s" in r.series:
        _line(ax_p, r, "p_s", lw=0.9, ls="--")
    if s.get("t_reverse") is not None and r.config["control.reverse_position"] is None:
        ax_p.axhline(r.config["control.reverse_pressure"] / 1e6, color="tab:red", lw=0.7,
                     ls=":", label="pressure switch")
    ax_p.set_ylabel("pressure [MPa]")

    _line(ax_f, r, "force_link", lw=1.1)
    if "force_band" in r.series and np.any(r["force_band"]):
        _line(ax_f, r, "force_band", lw=1.3)
    _line(ax_f, r, "force_ram", lw=0.8, alpha=0.7)
    ax_f.axhline(0.0, color="0.5", lw=0.5)
    ax_f.set_ylabel("force [kN]")
    ax_g = ax_f.twinx()
    gap = np.maximum(0.0, r["x_shell"] - r["x_rammer"] + r.config["mechanics.clearance"])
    # the gap tells the ram's regime (engaged, or the shell coasting ahead); once the
    # rammer reverses it only grows with the return stroke, so it is drawn up to there
    shown = t <= s["t_reverse"] if s.get("t_reverse") is not None else np.ones(len(t), bool)
    sig = signal("gap")
    ax_g.plot(t[shown], sig.display(gap[shown]), color=sig.colour, lw=0.9, ls="--",
              label=f"{sig.label} [{sig.unit}] (right)")
    ax_g.set_ylabel(f"gap [{sig.unit}]", color=sig.colour)
    ax_g.set_ylim(bottom=0)
    ax_f.set_xlabel("time [s]")
    for ax in axes:
        ax.grid(True, lw=0.4, alpha=0.6)
    _marks(axes, s, t_end)
    ax_v.legend(loc="upper right", fontsize=7.5, framealpha=0.85)
    ax_p.legend(loc="upper right", fontsize=7.5, framealpha=0.85)
    h1, l1 = ax_f.get_legend_handles_labels()
    h2, l2 = ax_g.get_legend_handles_labels()
    ax_f.legend(h1 + h2, l1 + l2, loc="upper right", fontsize=7.5, framealpha=0.85)
    ax_f.set_xlim(0, t_end * 1.02)

    # the run's identity, its verdict and its outcome, side by side, in their colours
    fig.text(0.01, 0.988, identity(s), fontsize=8.5, va="top")
    vt, vc = verdict_text(s)
    fig.text(0.01, 0.966, "Table 1 verdict: " + vt, fontsize=9.5, va="top", color=vc,
             weight="bold")
    top = 0.945
    ot = outcome_text(s)
    if ot is not None:
        fig.text(0.01, top, ot[0], fontsize=9.5, va="top", color=ot[1], weight="bold")
        top -= 0.021
    warnings = s.get("warnings") or []
    if warnings:
        text = "\n".join(textwrap.fill(f"⚠ {w}", 150) for w in warnings)
        fig.text(0.01, top, text, fontsize=7.5, va="top", color=VERDICT_COLOURS["suspect"])
        top -= 0.0135 * (text.count("\n") + 1) + 0.004
    legend = ("dotted: clearance taken up; dashed: end position" +
              ("; dash-dot: reversal; solid: cycle end; shading: distributor switching "
               "(dark), retract (light), neutral (blue)" if s.get("outcome") is not None else ""))
    fig.text(0.01, 0.005, legend, fontsize=7, color="0.4")
    fig.subplots_adjust(left=0.075, right=0.93, top=top, bottom=0.06, hspace=0.08)
    return _png(fig)


def __getattr__(name: str):
    if name == "plot_compare":  # moved to the studies package (compare.png)
        from .studies.plot_compare import plot_compare

        return plot_compare
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
