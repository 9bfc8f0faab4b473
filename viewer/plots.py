"""Data for the uPlot charts: velocities, chamber pressures and forces over time.

Names, units and colours come from :mod:`rammer_mj.signals`, the table
``ram.png`` uses too, so a curve looks the same in the viewer and in the plot
file.  A chart shows the signals of its kind that the runs recorded (the band
force appears once a trial records it).

uPlot (aligned mode) draws every series over one x array.  The charts hold the
current run and the one before it on a common time grid; a series is NaN
where its run has no data (after its end), which uPlot leaves undrawn because
the y scales are fixed ranges computed here (with an auto range NaN would
spoil uPlot's min/max).  A marker is a spike: its series lies below the
visible range everywhere (clipped away) and reaches the top of the range at
one extra x value, the marked time, so uPlot draws a vertical line there.
Not NaN elsewhere: uPlot merges the points that fall in one pixel column, and
a NaN among them (a grid point next to the marker) wipes the marker out.

The distributor's stretches of a cycle (switching, retract, neutral) are
shaded as in ``ram.png``, with its colours: a shade is a series drawn first
(under the curves), at the top of the range while the distributor is in that
position and out of sight below it elsewhere, filled down to the bottom of
the range (``fillTo``) with no line of its own.

People's units on screen; time in seconds (the x scale has ``time=False``,
otherwise uPlot reads the numbers as dates).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from rammer_mj.signals import SIGNALS

__all__ = ["KINDS", "MARKERS", "SHADES", "RunCurves", "PlotSet", "empty_data", "series_config",
           "scales_config"]

N_GRID = 1000   # points of the common time grid

# kind -> (title, columns always drawn, columns drawn when a run has them)
KINDS = {
    "velocity": ("Velocity (m/s)", ("v_shell", "v_rammer"), ()),
    "pressure": ("Pressure (MPa)", ("p1", "p2"), ("p_s",)),
    "force": ("Force (kN)", ("force_link",), ("force_band",)),
}
# summary key -> (legend label, colour, dash): vertical markers at moments of the trial,
# drawn as ram.png draws them (rammer_mj/plots.py: dotted grey clearance taken up, dashed
# black end position, dash-dot red reversal, solid black cycle end)
MARKERS = {
    "t_engage": ("clearance taken up", "#999999", (1, 3)),
    "t_ram": ("end position", "#000000", (5, 3)),
    "t_reverse": ("reversal", "#d62728", (7, 3, 1, 3)),
    "cycle_time": ("cycle end", "#000000", ()),
}
# distributor position -> (legend label, colour): ram.png's shading (alpha 0.6 there too)
SHADES = {"switching": ("distributor switching", "#cccccc"),
          "retract": ("distributor retract", "#ebebeb"),
          "neutral": ("distributor neutral", "#d9e4f0")}
_SHADE_ALPHA = 0.6
_FLOOR = {"velocity": 0.5, "pressure": 1.0, "force": 0.5}   # smallest top of the y range
_PREV_ALPHA = 0.45
_NOW_COLOUR = "#e64980"    # the playback time: a colour no signal and no marker has


def _rgba(hex_colour: str, alpha: float) -> str:
    h = hex_colour.lstrip("#")
    r, g, b = (int(h[i:i + 2], 16) for i in (0, 2, 4))
    return f"rgba({r},{g},{b},{alpha})"


def _all_columns() -> tuple[str, ...]:
    return tuple(c for _t, req, opt in KINDS.values() for c in (*req, *opt))


@dataclass
class RunCurves:
    """One run's curves in people's units, ending at the end of the trial."""

    label: str
    t: np.ndarray
    columns: dict[str, np.ndarray]
    t_end: float
    t_ram: float | None
    motor: str | None = None
    marks: dict[str, float] = field(default_factory=dict)   # MARKERS key -> time
    # the distributor's stretches: (position, t_start, t_stop), extend left out
    stretches: list[tuple[str, float, float]] = field(default_factory=list)

    @classmethod
    def from_result(cls, result, label: str) -> RunCurves:
        s = result.series
        summary = result.summary
        t = np.asarray(s["t"], dtype=float)
        cols = {c: np.asarray(s[c], dtype=float) * SIGNALS[c].scale
                for c in _all_columns() if c in s}
        t_ram = summary.get("t_ram") if summary.get("rammed") else None
        t_end = summary.get("t_end")
        t_end = float(t_end if t_end is not None else (t_ram if t_ram is not None else t[-1]))
        t_end = max(t_end, t_ram or 0.0)
        if t_end > t[-1]:
            # The trial ends inside its last step: close the curves there.
            end = {"v_shell": summary.get("v_shell_end"), "v_rammer": summary.get("v_rammer_end")}
            t = np.append(t, t_end)
            cols = {k: np.append(v, v[-1] if end.get(k) is None else end[k])
                    for k, v in cols.items()}
        marks = {k: float(summary[k]) for k in MARKERS
                 if isinstance(summary.get(k), (int, float)) and not isinstance(summary[k], bool)}
        if t_ram is None:
            marks.pop("t_ram", None)
        stretches = _stretches(np.asarray(s["t"], dtype=float), s.get("distributor"), t_end) \
            if "distributor" in s else []
        return cls(label, t, cols, t_end, None if t_ram is None else float(t_ram),
                   summary.get("motor"), marks, stretches)

    def at(self, column: str, x: np.ndarray) -> np.ndarray:
        """The column at times ``x`` (NaN outside the run, or if it was not recorded)."""
        if column not in self.columns:
            return np.full(np.shape(x), np.nan)
        y = np.interp(x, self.t, self.columns[column], left=np.nan, right=np.nan)
        return np.where(x > self.t_end + 1e-12, np.nan, y)


def _stretches(t: np.ndarray, words, t_end: float) -> list[tuple[str, float, float]]:
    """The runs of equal distributor words but extend, as (word, start, stop) in time.

    A stretch starts at its first sample and stops at the next stretch's first
    sample (the last at ``t_end``), as ram.png shades them.
    """
    w = np.asarray(words).astype(str)
    if w.size == 0 or w.size != t.size:
        return []
    change = np.flatnonzero(w[1:] != w[:-1]) + 1
    starts = np.concatenate([[0], change])
    stops = np.concatenate([change, [w.size]])
    out = []
    for a, b in zip(starts, stops, strict=True):
        if w[a] in SHADES:
            out.append((str(w[a]), float(t[a]), float(t[b]) if b < t.size else float(t_end)))
    return out


def _nice_range(values: list[np.ndarray], floor_hi: float) -> tuple[float, float]:
    finite = [v[np.isfinite(v)] for v in values]
    finite = [v for v in finite if v.size]
    lo = min([0.0] + [float(v.min()) for v in finite])
    hi = max([floor_hi] + [float(v.max()) for v in finite])
    pad = 0.06 * (hi - lo)
    return lo - pad, hi + pad


def columns_of(kind: str, runs: list[RunCurves]) -> tuple[str, ...]:
    """The kind's columns the runs have (the required ones always)."""
    _title, req, opt = KINDS[kind]
    return (*req, *(c for c in opt if any(c in r.columns for r in runs)))


def series_config(kind: str, columns: tuple[str, ...] | None = None,
                  marks: tuple[str, ...] = ("t_ram",), shades: tuple[str, ...] = (),
                  y_lo: float = 0.0) -> tuple[dict, ...]:
    """uPlot series: x, the distributor's shades, the current curves, the same for the
    previous run, the "now" marker, the event markers.

    Labels and colours are the signals' own (rammer_mj.signals) and ram.png's.
    """
    cols = columns if columns is not None else KINDS[kind][1]
    out: list[dict] = [{"label": "t (s)"}]
    for name in shades:
        label, colour = SHADES[name]
        out.append({"label": label, "stroke": "rgba(0,0,0,0)", "width": 0,
                    "fill": _rgba(colour, _SHADE_ALPHA), "fillTo": float(y_lo),
                    "points": {"show": False}})
    for c in cols:
        sig = SIGNALS[c]
        out.append({"label": sig.label, "stroke": sig.colour, "width": 2,
                    "points": {"show": False}})
    for c in cols:
        sig = SIGNALS[c]
        out.append({"label": f"{sig.label}, prev.", "stroke": _rgba(sig.colour, _PREV_ALPHA),
                    "width": 1.5, "dash": (6, 4), "points": {"show": False}})
    out.append({"label": "now", "stroke": _NOW_COLOUR, "width": 1.5, "points": {"show": False}})
    for m in marks:
        label, colour, dash = MARKERS[m]
        entry = {"label": label, "stroke": colour, "width": 1.2, "points": {"show": False}}
        if dash:
            entry["dash"] = dash
        out.append(entry)
    return tuple(out)


def scales_config(x_max: float, y_range: tuple[float, float]) -> dict:
    return {"x": {"time": False, "range": (0.0, float(x_max) * 1.02)},
            "y": {"range": (float(y_range[0]), float(y_range[1]))}}


def empty_data(kind: str) -> tuple[np.ndarray, ...]:
    """A chart with nothing on it yet (all series NaN), shaped as series_config(kind)."""
    x = np.array([0.0, 1.0])
    n = len(series_config(kind)) - 1
    return (x, *[np.full(2, np.nan) for _ in range(n)])


class PlotSet:
    """The charts' data for one pair (current run, previous run or None)."""

    def __init__(self, current: RunCurves, previous: RunCurves | None = None,
                 n_grid: int = N_GRID):
        self.current = current
        self.previous = previous
        runs = [r for r in (current, previous) if r is not None]
        self.x_max = max(r.t_end for r in runs)
        self.grid = np.linspace(0.0, self.x_max, n_grid)
        self.columns = {kind: columns_of(kind, runs) for kind in KINDS}
        self.marks = tuple(m for m in MARKERS if m in current.marks)
        self.shades = tuple(name for name in SHADES
                            if any(st[0] == name for st in current.stretches))
        self.ranges: dict[str, tuple[float, float]] = {}
        for kind, cols in self.columns.items():
            vals = [r.columns[c] for r in runs for c in cols if c in r.columns]
            self.ranges[kind] = _nice_range(vals, _FLOOR[kind])

    def series(self, kind: str) -> tuple[dict, ...]:
        return series_config(kind, self.columns[kind], self.marks, self.shades,
                             self.ranges[kind][0])

    def labels(self, kind: str) -> list[str]:
        """The label of each entry of :meth:`data` (x first)."""
        return [e["label"] for e in self.series(kind)]

    def title(self, kind: str) -> str:
        """The chart's title: the quantity, and which run is solid and which dashed."""
        text = f"{KINDS[kind][0]}: {self.current.label}"
        if self.previous is not None:
            text += f"; dashed: {self.previous.label}"
        return text

    def scales(self, kind: str) -> dict:
        return scales_config(self.x_max, self.ranges[kind])

    def data(self, kind: str, t_now: float) -> tuple[np.ndarray, ...]:
        """(x, shades, current curves, previous curves, now marker, event markers) at t_now."""
        cols = self.columns[kind]
        lo, hi = self.ranges[kind]
        below = lo - 4.0 * (hi - lo)                  # out of sight: the plot area clips it
        t_now = float(min(max(t_now, 0.0), self.x_max))
        extra = [t_now] + [self.current.marks[m] for m in self.marks]
        x_all = np.concatenate([self.grid, np.asarray(extra, dtype=float)])
        order = np.argsort(x_all, kind="stable")
        x = x_all[order]
        where = np.empty_like(order)
        where[order] = np.arange(order.size)          # position of each original point in x
        n = self.grid.size
        out = [x]
        for name in self.shades:
            on = np.zeros(x.size, dtype=bool)
            for st, t0, t1 in self.current.stretches:
                if st == name:
                    on |= (x >= t0) & (x <= t1)
            out.append(np.where(on, hi, below))
        for run in (self.current, self.previous):
            for col in cols:
                out.append(run.at(col, x) if run is not None else np.full(x.size, np.nan))
        for i in range(len(extra)):                   # "now", then the event markers
            spike = np.full(x.size, below)
            spike[where[n + i]] = hi
            out.append(spike)
        return tuple(out)


def _swatch(colour: str, style: str = "solid", width: int = 2) -> str:
    return (f'<span style="display:inline-block;width:16px;vertical-align:middle;'
            f'border-top:{width}px {style} {colour};margin-right:3px"></span>')


def _box(colour: str) -> str:
    return (f'<span style="display:inline-block;width:12px;height:9px;vertical-align:middle;'
            f'background:{_rgba(colour, _SHADE_ALPHA)};border:1px solid #adb5bd;'
            f'margin-right:3px"></span>')


def key_html(kind: str, plotset: PlotSet | None) -> str:
    """The key of a chart's curves (``kind``), or of the markers and shades ("events").

    uPlot's own legends are off: with the markers and shades they took more room
    than the charts.  Each chart gets a line of its curves; one key under the
    charts says the markers and the distributor's shades, which every chart shares.
    """
    items: list[str] = []
    if kind == "events":
        marks = plotset.marks if plotset is not None else ()
        items.append(_swatch(_NOW_COLOUR) + "now")
        for m in marks:
            name, colour, dash = MARKERS[m]
            style = "solid" if not dash else ("dotted" if dash[0] <= 1 else "dashed")
            items.append(_swatch(colour, style, 2) + name)
        for name in (plotset.shades if plotset is not None else ()):
            label, colour = SHADES[name]
            items.append(_box(colour) + label.replace("distributor ", ""))
        if plotset is not None and plotset.shades:
            items.insert(len(items) - len(plotset.shades), "<b>distributor:</b>")
    else:
        cols = plotset.columns[kind] if plotset is not None else KINDS[kind][1]
        for c in cols:
            sig = SIGNALS[c]
            items.append(_swatch(sig.colour) + sig.label)
        if plotset is not None and plotset.previous is not None:
            items.append(_swatch("#868e96", "dashed") + "previous run")
    body = " &nbsp; ".join(f'<span style="white-space:nowrap">{i}</span>' for i in items)
    return (f'<div class="rammer-key" data-kind="{kind}" style="padding:0 0.75em 0.4em;'
            f'font-size:0.75em;line-height:1.6;color:#495057">{body}</div>')
