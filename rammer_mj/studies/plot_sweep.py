"""sweep.png: what a study shows at a glance, in people's names and units.

A grid: the shell velocity at the end position (Table 1's band of the round
studied shaded), the time to ram (from 0) and the steady pressures p1, p2
(with the source pressure they climb toward) against the first numeric varied
key, one colour per group of the other varied keys (motor, friction, …); a
trial whose shell fell back out of the cone is ringed in red at its end
velocity, one not rammed is a red cross at 0.
A Monte Carlo study: histograms of the same three, one colour per value of a
varied word (the motor), and the shares that fell back, were not rammed and lie
outside Table 1, with their Wilson intervals, in the title.
"""

from __future__ import annotations

import io
import math
from collections.abc import Mapping, Sequence
from typing import Any

from ..config import param
from ..table1 import band
from .labels import axis_label, column_label, identity, name, value_text
from .stats import OUTSIDE, outcome_shares, share
from .study import Study

__all__ = ["plot_study", "study_figure"]

COLOURS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown",
           "tab:pink", "tab:gray", "tab:olive", "tab:cyan")


def plot_study(study: Study, rows: Sequence[Mapping[str, Any]]) -> bytes:
    """sweep.png's bytes (see the module doc)."""
    buf = io.BytesIO()
    study_figure(study, rows).savefig(buf, format="png", dpi=110)
    return buf.getvalue()


def study_figure(study: Study, rows: Sequence[Mapping[str, Any]]):
    """The matplotlib Figure of :func:`plot_study`."""
    if study.mode == "monte-carlo":
        return _plot_monte_carlo(study, rows)
    return _plot_grid(study, rows)


def _figure(nrows: int, height: float, width: float = 9.0, sharex: bool = False):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), layout="constrained")
    FigureCanvasAgg(fig)
    return fig, fig.subplots(nrows, 1, squeeze=False, sharex=sharex)[:, 0]


def _kind(study: Study) -> str | None:
    """The round whose Table 1 band applies: None if the study varies it."""
    kinds = {t.get("ammunition.kind", study.base["ammunition.kind"]) for t in study.trials}
    return kinds.pop() if len(kinds) == 1 else None


def _band(ax, kind: str | None, vertical: bool = False) -> tuple[float, float]:
    if kind is None:
        return (0.3, 3.0)
    b = band(kind)
    span = ax.axvspan if vertical else ax.axhspan
    lo, hi = b.safe
    span(lo, hi, color="tab:green", alpha=0.10, lw=0,
         label=f"Table 1: {b.text()} ({b.label})")
    olo, ohi = b.outer
    for a, z in ((olo, lo), (hi, ohi)):
        if z > a:   # inside some sources' limits only: "marginal"
            span(a, z, color="tab:olive", alpha=0.08, lw=0, hatch="//")
    return b.outer


def _fmt_cell(v: Any) -> str:
    return "" if v is None else repr(v) if isinstance(v, float) else str(v)


def _plot_grid(study: Study, rows: Sequence[Mapping[str, Any]]) -> bytes:
    keys = study.keys
    distinct = {k: list(dict.fromkeys(_fmt_cell(t.get(k)) for t in study.trials)) for k in keys}
    varied = [k for k in keys if len(distinct[k]) > 1] or keys[:1]
    numeric = [k for k in varied if param(k).kind in ("float", "optional")
               and all(isinstance(t.get(k), float) for t in study.trials)]
    x_key = numeric[0] if numeric else varied[0]
    group_keys = [k for k in varied if k != x_key]
    categorical = x_key not in numeric
    cats = distinct[x_key]
    from .labels import display

    x_scale = display(x_key)[0]

    def xval(row):
        v = row.get(x_key)
        if categorical:
            return cats.index(_fmt_cell(v))
        return v * x_scale if isinstance(v, float) else math.nan

    groups: dict[tuple, list[Mapping[str, Any]]] = {}
    for r in rows:
        groups.setdefault(tuple(_fmt_cell(r.get(k)) for k in group_keys), []).append(r)
    many = len(groups) > 3 or len(group_keys) > 1
    fig, (ax_v, ax_t, ax_p) = _figure(3, 9.2, 12.5 if many else 9.0, sharex=True)
    kind = _kind(study)
    lo_out, hi_out = _band(ax_v, kind)
    failed_x: list[float] = []
    not_rammed_x: list[float] = []
    fell_back: list[tuple[float, float]] = []
    style = "o" if categorical else "o-"     # no lines between categories
    ms = 7 if categorical else 4
    for g, grows in enumerate(groups.values()):
        grows = sorted(grows, key=xval)
        label = ", ".join(value_text(k, grows[0].get(k)) for k in group_keys) or "trials"
        xs = [xval(r) for r in grows]
        colour = COLOURS[g % len(COLOURS)]

        def col(c, rammed_only=True, rows_=grows):
            return [r[c] * column_label(c)[2] if r.get(c) is not None and
                    (r.get("rammed") or not rammed_only) else math.nan for r in rows_]

        if all(r.get("error") for r in grows):
            failed_x.extend(xs)
            continue
        ax_v.plot(xs, col("v_shell_end"), style, color=colour, ms=ms, lw=1.4, label=label)
        ax_t.plot(xs, col("t_ram"), style, color=colour, ms=ms, lw=1.4)
        ax_p.plot(xs, col("p1_mean_steady", False), style, color=colour, ms=ms, lw=1.4)
        ax_p.plot(xs, col("p2_mean_steady", False), "s--" if not categorical else "s",
                  color=colour, ms=ms - 1, lw=1.0, mfc="none")
        for r, x in zip(grows, xs, strict=True):
            if r.get("error"):
                failed_x.append(x)
            elif not r.get("rammed"):
                not_rammed_x.append(x)
            elif r.get("outcome") == "fell back":
                fell_back.append((x, r["v_shell_end"]))
    if fell_back:
        ax_v.plot(*zip(*fell_back, strict=True), "o", mfc="none", color="tab:red", ms=11,
                  mew=1.6, label="fell back out of the cone")
    if not_rammed_x:
        ax_v.plot(not_rammed_x, [0.0] * len(not_rammed_x), "x", color="tab:red", ms=7, mew=2,
                  label="not rammed")
    if failed_x:
        ax_v.plot(failed_x, [0.0] * len(failed_x), "s", mfc="none", color="k", ms=7,
                  label="trial failed (see the error column)")
    vmax = max([r["v_shell_end"] for r in rows if r.get("v_shell_end") is not None] or [0.0])
    ax_v.set_ylim(0.0, max(hi_out * 1.15, vmax * 1.1))
    ax_v.set_ylabel("shell velocity at\nthe end position [m/s]")
    ax_t.set_ylabel("time to ram [s]")
    ax_t.set_ylim(bottom=0.0)
    ax_p.set_ylabel("steady pressure [MPa]")
    p_top = max([r[c] / 1e6 for r in rows for c in ("p1_mean_steady", "p2_mean_steady")
                 if r.get(c) is not None] or [1.0])
    if not any(k == "source.pressure_mean" for k in keys):
        p_g = study.base["source.pressure_mean"] / 1e6
        p_top = max(p_top, p_g)
        ax_p.axhline(p_g, color="0.4", lw=0.9, ls=":")
        ax_p.annotate(f"source pressure {p_g:g} MPa", (0.01, p_g), xycoords=("axes fraction",
                      "data"), textcoords="offset points", xytext=(0, 3), fontsize=7, color="0.3")
    ax_p.set_ylim(0.0, p_top * 1.12)
    ax_p.plot([], [], "o-", color="0.3", ms=4, label="p1 (input)")
    ax_p.plot([], [], "s--", color="0.3", ms=3, mfc="none", lw=1.0, label="p2 (output)")
    ax_p.legend(loc="upper right", fontsize=8, framealpha=0.9)
    ax_p.set_xlabel(axis_label(x_key))
    n_err = sum(1 for r in rows if r.get("error"))
    n_ram = sum(1 for r in rows if r.get("rammed"))
    over = " and ".join(name(k) for k in varied)
    ax_v.set_title(f"Sweep over {over}: {len(rows)} trials, {n_ram} rammed"
                   + (f", {n_err} failed" if n_err else "")
                   + f"\n{identity(study.base, keys)}", fontsize=9)
    for ax in (ax_v, ax_t, ax_p):
        ax.grid(True, lw=0.4, alpha=0.6)
        if categorical:
            ax.set_xticks(range(len(cats)), cats)
            ax.margins(x=0.25)
    if many:
        ax_v.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, framealpha=0.9,
                    borderaxespad=0.0)
    else:
        ax_v.legend(loc="lower left", fontsize=8, framealpha=0.9)
    return fig


def _plot_monte_carlo(study: Study, rows: Sequence[Mapping[str, Any]]) -> bytes:
    import numpy as np

    ok = [r for r in rows if not r.get("error")]
    words = [k for k in study.keys if param(k).kind in ("choice", "bool")
             and len({t.get(k) for t in study.trials}) > 1][:1]
    split: dict[str, list[Mapping[str, Any]]] = {}
    for r in ok:
        split.setdefault(value_text(words[0], r.get(words[0])) if words else "", []).append(r)
    fig, (ax_v, ax_t, ax_p) = _figure(3, 9.2)
    kind = _kind(study)
    lo_out, hi_out = _band(ax_v, kind, vertical=True)
    v_all = [r["v_shell_end"] for r in ok if r.get("rammed")]
    bins = max(10, min(60, int(math.sqrt(max(len(v_all), 1))) * 2))
    for g, (label, grows) in enumerate(split.items()):
        colour = COLOURS[g % len(COLOURS)]
        v = np.array([r["v_shell_end"] for r in grows if r.get("rammed")], dtype=float)
        t = np.array([r["t_ram"] for r in grows if r.get("rammed")], dtype=float)
        p1 = np.array([r["p1_mean_steady"] for r in grows], dtype=float) / 1e6
        p2 = np.array([r["p2_mean_steady"] for r in grows], dtype=float) / 1e6
        tag = f"{label}: " if label else ""
        if len(v):
            ax_v.hist(v, bins=bins, color=colour, alpha=0.6, label=f"{tag}rammed trials")
            ax_t.hist(t, bins=bins, color=colour, alpha=0.6)
        ax_p.hist(p1, bins=bins, color=colour, alpha=0.6, label=f"{tag}p1 (input)")
        ax_p.hist(p2, bins=bins, color=colour, alpha=0.9, histtype="step", lw=1.4, ls="--",
                  label=f"{tag}p2 (output)")
    out = share(rows, lambda r: r.get("verdict") in OUTSIDE)
    marg = share(rows, lambda r: r.get("verdict") == "marginal")
    seed = study.meta.get("seed")
    how = study.meta.get("sampling", "random")
    over = ", ".join(name(k) for k in study.keys)
    title = (f"Monte Carlo over {over}: {len(rows)} samples ({how}, seed {seed})\n"
             f"{identity(study.base, study.keys)}\n"
             f"outside Table 1 (below, above or not rammed): {out.text()}")
    for o, sh in outcome_shares(rows).items():
        if sh.n:
            title += f"\n{o}: {sh.text()}"
    if marg.k:
        title += f"\nmarginal (inside some sources' limits only): {marg.text()}"
    ax_v.set_title(title, fontsize=9)
    n_not = sum(1 for r in ok if not r.get("rammed"))
    if n_not:
        ax_v.plot([], [], " ", label=f"{n_not} not rammed (not shown)")
    n_err = len(rows) - len(ok)
    if n_err:
        ax_v.plot([], [], " ", label=f"{n_err} failed (see the error column)")
    ax_v.set_xlabel("shell velocity at the end position [m/s]")
    ax_t.set_xlabel("time to ram [s]")
    ax_p.set_xlabel("steady pressure [MPa]")
    for ax in (ax_v, ax_t, ax_p):
        ax.set_ylabel("trials")
        ax.grid(True, lw=0.4, alpha=0.6)
    ax_v.set_xlim(max(0.0, min([lo_out - 0.1, *v_all])), max([hi_out + 0.1, *v_all]))
    t_all = [r["t_ram"] for r in ok if r.get("rammed")]
    ax_t.set_xlim(0.0, max(t_all or [1.0]) * 1.05)
    ax_p.set_xlim(left=0.0)
    ax_v.legend(loc="upper right", fontsize=8, framealpha=0.9)
    ax_p.legend(loc="upper right", fontsize=8, framealpha=0.9)
    return fig
