"""Data for the two uPlot charts: velocities and chamber pressures over time.

uPlot (aligned mode) draws every series over one x array.  The charts hold the
current run and the one before it on a common time grid; a series is NaN
where its run has no data (after its end), which uPlot leaves undrawn because
both y scales are fixed ranges computed here (with an auto range NaN would
spoil uPlot's min/max).  The markers are vertical segments: two extra x
values at the marked time, where the marker series goes from the bottom of
the range to the top and is NaN everywhere else.

People's units on screen: m/s and MPa; time in seconds (the x scale has
``time=False``, otherwise uPlot reads the numbers as dates).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["KINDS", "RunCurves", "PlotSet", "empty_data", "series_config", "scales_config"]

N_GRID = 1000   # points of the common time grid

# kind -> (title, unit, ((column, label, colour), ...))
KINDS = {
    "velocity": ("Velocity (m/s)", "m/s", (("v_shell", "shell", "#1c7ed6"),
                                          ("v_rammer", "rammer", "#e8590c"))),
    "pressure": ("Pressure (MPa)", "MPa", (("p1", "p1", "#2f9e44"),
                                          ("p2", "p2", "#9c36b5"))),
}
# What p1 and p2 are, by drive train (MODEL.md §3a, §3b).
PRESSURE_NAMES = {"linear": ("p1 cap side", "p2 rod side"),
                  "rotary": ("p1 inlet", "p2 outlet")}
_PREV_ALPHA = 0.45
_NOW_COLOUR = "#e03131"
_END_COLOUR = "#343a40"


def _rgba(hex_colour: str, alpha: float) -> str:
    h = hex_colour.lstrip("#")
    r, g, b = (int(h[i:i + 2], 16) for i in (0, 2, 4))
    return f"rgba({r},{g},{b},{alpha})"


@dataclass
class RunCurves:
    """One run's curves in people's units, ending at the end of the trial."""

    label: str
    t: np.ndarray
    columns: dict[str, np.ndarray]
    t_end: float
    t_ram: float | None
    motor: str | None = None

    @classmethod
    def from_result(cls, result, label: str) -> RunCurves:
        s = result.series
        summary = result.summary
        t = np.asarray(s["t"], dtype=float)
        cols = {
            "v_shell": np.asarray(s["v_shell"], dtype=float),
            "v_rammer": np.asarray(s["v_rammer"], dtype=float),
            "p1": np.asarray(s["p1"], dtype=float) / 1e6,
            "p2": np.asarray(s["p2"], dtype=float) / 1e6,
        }
        t_ram = summary.get("t_ram") if summary.get("rammed") else None
        t_end = float(t_ram if t_ram is not None else summary.get("t_end", t[-1]))
        if t_ram is not None and t_ram > t[-1]:
            # The end position is reached inside the last step: close the curves there.
            end = {"v_shell": summary["v_shell_end"], "v_rammer": summary["v_rammer_end"]}
            t = np.append(t, t_ram)
            cols = {k: np.append(v, end.get(k, v[-1])) for k, v in cols.items()}
        return cls(label, t, cols, t_end, None if t_ram is None else float(t_ram),
                   summary.get("motor"))

    def at(self, column: str, x: np.ndarray) -> np.ndarray:
        """The column at times ``x`` (NaN outside the run)."""
        y = np.interp(x, self.t, self.columns[column], left=np.nan, right=np.nan)
        return np.where(x > self.t_end + 1e-12, np.nan, y)


def _nice_range(values: list[np.ndarray], floor_hi: float) -> tuple[float, float]:
    finite = [v[np.isfinite(v)] for v in values]
    finite = [v for v in finite if v.size]
    lo = min([0.0] + [float(v.min()) for v in finite])
    hi = max([floor_hi] + [float(v.max()) for v in finite])
    pad = 0.06 * (hi - lo)
    return lo - pad, hi + pad


def series_config(kind: str, motor: str | None = None) -> tuple[dict, ...]:
    """uPlot series: x, two current curves, the same two for the previous run, markers.

    The legend stays short (the runs' names are in the chart's title); ``motor``
    names the pressures (cap/rod side, or inlet/outlet).
    """
    _title, _unit, cols = KINDS[kind]
    labels = [label for _c, label, _k in cols]
    if kind == "pressure" and motor in PRESSURE_NAMES:
        labels = list(PRESSURE_NAMES[motor])
    out: list[dict] = [{"label": "t (s)"}]
    for (_col, _l, colour), label in zip(cols, labels, strict=True):
        out.append({"label": label, "stroke": colour, "width": 2, "points": {"show": False}})
    for (_col, _l, colour), label in zip(cols, labels, strict=True):
        out.append({"label": f"{label}, prev.", "stroke": _rgba(colour, _PREV_ALPHA),
                    "width": 1.5, "dash": (6, 4), "points": {"show": False}})
    out.append({"label": "now", "stroke": _NOW_COLOUR, "width": 1.5, "points": {"show": False}})
    out.append({"label": "end", "stroke": _END_COLOUR, "width": 1, "dash": (3, 3),
                "points": {"show": False}})
    return tuple(out)


def scales_config(x_max: float, y_range: tuple[float, float]) -> dict:
    return {"x": {"time": False, "range": (0.0, float(x_max) * 1.02)},
            "y": {"range": (float(y_range[0]), float(y_range[1]))}}


def empty_data(kind: str) -> tuple[np.ndarray, ...]:
    """A chart with nothing on it yet (all series NaN)."""
    x = np.array([0.0, 1.0])
    n = 2 * len(KINDS[kind][2]) + 2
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
        self.ranges: dict[str, tuple[float, float]] = {}
        for kind, (_t, _u, cols) in KINDS.items():
            vals = [r.columns[c] for r in runs for c, _l, _k in cols]
            self.ranges[kind] = _nice_range(vals, 0.5 if kind == "velocity" else 1.0)

    def series(self, kind: str) -> tuple[dict, ...]:
        return series_config(kind, self.current.motor)

    def title(self, kind: str) -> str:
        """The chart's title: the quantity, and which run is solid and which dashed."""
        text = f"{KINDS[kind][0]}: {self.current.label}"
        if self.previous is not None:
            text += f"; dashed: {self.previous.label}"
        return text

    def scales(self, kind: str) -> dict:
        return scales_config(self.x_max, self.ranges[kind])

    def data(self, kind: str, t_now: float) -> tuple[np.ndarray, ...]:
        """(x, current curves, previous curves, now marker, end marker) at playback time t_now."""
        _t, _u, cols = KINDS[kind]
        lo, hi = self.ranges[kind]
        t_now = float(min(max(t_now, 0.0), self.x_max))
        t_mark = self.current.t_ram
        extra = [t_now, t_now] + ([t_mark, t_mark] if t_mark is not None else [])
        x_all = np.concatenate([self.grid, np.asarray(extra, dtype=float)])
        order = np.argsort(x_all, kind="stable")
        x = x_all[order]
        where = np.empty_like(order)
        where[order] = np.arange(order.size)          # position of each original point in x
        n = self.grid.size
        out = [x]
        for run in (self.current, self.previous):
            for col, _l, _k in cols:
                out.append(run.at(col, x) if run is not None else np.full(x.size, np.nan))
        now = np.full(x.size, np.nan)
        now[where[n]], now[where[n + 1]] = lo, hi
        end = np.full(x.size, np.nan)
        if t_mark is not None:
            end[where[n + 2]], end[where[n + 3]] = lo, hi
        out += [now, end]
        return tuple(out)
