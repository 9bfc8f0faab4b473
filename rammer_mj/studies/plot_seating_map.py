"""seating_map.png: where the shell is seated, falls back or is not rammed, both motors.

One panel per motor, elevation across, supply pressure (or tray friction) up;
each grid point a cell in its category's colour (seated green, fell back red
and hatched, not rammed grey, failed white), a dot on a suspect trial (one
that carries warnings), and the boundary between seated and not seated drawn
in black along the cell edges that part them.  The title gives the run's
identity (round, tray friction, linkage, supply — whichever the map does not
vary) and the band–cone parameters it rests on, labelled assumed (MODEL.md §7a).
"""

from __future__ import annotations

import io

from ..config import param
from .labels import identity
from .seating_map import AXES, CATEGORIES, SeatingMap

__all__ = ["boundary_segments", "map_figure", "plot_seating_map", "title_lines"]

COLOURS = {"seated": "#2ca02c", "fell back": "#d62728", "not rammed": "#b0b0b0",
           "failed": "#ffffff"}
_MOTOR = {"linear": "linear motor (regenerative cylinder)",
          "rotary": "rotary motor (pinion and rack)"}


def plot_seating_map(m: SeatingMap) -> bytes:
    buf = io.BytesIO()
    map_figure(m).savefig(buf, format="png", dpi=110)
    return buf.getvalue()


def _edges(vals: list[float]) -> list[float]:
    """Cell edges around centres ``vals`` (midpoints; half a step beyond the ends)."""
    if len(vals) == 1:
        h = abs(vals[0]) * 0.1 or 0.5
        return [vals[0] - h, vals[0] + h]
    mids = [(a + b) / 2 for a, b in zip(vals, vals[1:], strict=False)]
    return [2 * vals[0] - mids[0], *mids, 2 * vals[-1] - mids[-1]]


def title_lines(m: SeatingMap) -> list[str]:
    """The run's identity and the assumed parameters, as the title says them."""
    c = m.study.base
    ident = identity(c, [m.key])
    switch = ("pressure switch at 0.9 × supply" if "control.reverse_pressure" not in c.given
              else f"pressure switch at {c['control.reverse_pressure'] / 1e6:g} MPa")
    if c["control.reverse_position"] is not None:
        switch = f"position switch at {c['control.reverse_position']:g} m (flick)"
    ke, eta = "seating.engraving_stiffness", "seating.retention_ratio"
    marks = [f"k_e = {c[ke] / 1e3:g} kN/m ({param(ke).source if ke not in c.given else 'set'})",
             f"η = {c[eta]:g} ({param(eta).source if eta not in c.given else 'set'})"]
    what = "supply pressure" if m.axis == "pressure" else "tray friction"
    n = len(m.rows)
    return [f"Seating map over elevation × {what}: {n} cycles, {', '.join(m.motors)} motor"
            + ("s" if len(m.motors) > 1 else ""),
            f"{ident}; {switch}",
            "band in the cone (MODEL.md §7a): " + ", ".join(marks)
            + f"; solver.duration {c['solver.duration']:g} s"]


def map_figure(m: SeatingMap):
    """The matplotlib Figure of :func:`plot_seating_map`."""
    import numpy as np
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.colors import BoundaryNorm, ListedColormap
    from matplotlib.figure import Figure
    from matplotlib.patches import Patch

    n = len(m.motors)
    fig = Figure(figsize=(max(5.6 * n, 9.0), 6.0), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, n, sharey=True, squeeze=False)[0]
    scale, unit = AXES[m.axis][1], AXES[m.axis][2]
    xs = list(m.elevations)
    ys = [y * scale for y in m.ys]
    xe, ye = _edges(xs), _edges(ys)
    cmap = ListedColormap([COLOURS[c] for c in CATEGORIES])
    norm = BoundaryNorm(np.arange(len(CATEGORIES) + 1) - 0.5, len(CATEGORIES))
    for ax, motor in zip(axes, m.motors, strict=True):
        cells = m.cells(motor)
        code = np.ma.masked_invalid(np.array(
            [[np.nan if c is None else CATEGORIES.index(c) for c in row] for row in cells],
            dtype=float))
        ax.pcolormesh(xe, ye, code, cmap=cmap, norm=norm, edgecolors="white", linewidth=0.6)
        for i, row in enumerate(cells):
            for k, c in enumerate(row):
                if c == "fell back":   # hatched as well as red: legible without colour
                    ax.add_patch(_cell_patch(xe, ye, k, i, hatch="xxx"))
                elif c == "failed":
                    ax.text(xs[k], ys[i], "?", ha="center", va="center", fontsize=8)
        sus = m.suspect(motor)
        pts = [(xs[k], ys[i]) for i, row in enumerate(sus) for k, s in enumerate(row) if s]
        if pts:
            ax.plot(*zip(*pts, strict=True), "o", color="k", mec="white", ms=5, ls="none")
        for seg in boundary_segments(cells, xe, ye):
            ax.plot(*seg, color="k", lw=2.2, solid_capstyle="projecting")
        ax.set_xlim(xe[0], xe[-1])
        ax.set_ylim(ye[0], ye[-1])
        ax.set_xticks(xs if len(xs) <= 16 else xs[::2])
        ax.set_title(_MOTOR.get(motor, f"{motor} motor"), fontsize=10)
        ax.set_xlabel("elevation [°]")
    axes[0].set_ylabel(("supply pressure p_mean" if m.axis == "pressure" else "tray friction f")
                       + (f" [{unit}]" if unit else ""))
    from matplotlib.lines import Line2D

    handles = [Patch(facecolor=COLOURS["seated"], label="seated (held in the cone)"),
               Patch(facecolor=COLOURS["fell back"], hatch="xxx", edgecolor="k",
                     label="fell back out of the cone"),
               Patch(facecolor=COLOURS["not rammed"],
                     label="not rammed (never at the end position)"),
               Line2D([], [], color="k", lw=2.2, label="boundary: seated / not"),
               Line2D([], [], marker="o", color="k", mec="white", ms=5, ls="none",
                      label="suspect (carries warnings)")]
    if any(r.get("error") for r in m.rows):
        handles.append(Patch(facecolor="white", edgecolor="k", label="? trial failed"))
    fig.legend(handles=handles, loc="outside lower center", ncols=len(handles), fontsize=8,
               frameon=False)
    fig.suptitle("\n".join(title_lines(m)), fontsize=9)
    return fig


def boundary_segments(cells, xe, ye) -> list[tuple[list[float], list[float]]]:
    """The cell edges between a seated cell and a neighbour that is not (the map's boundary),
    each as ([x0, x1], [y0, y1])."""
    out = []
    ny, nx = len(cells), len(cells[0]) if cells else 0
    for i in range(ny):
        for k in range(nx):
            here = cells[i][k] == "seated"
            if k + 1 < nx and cells[i][k + 1] is not None and cells[i][k] is not None \
                    and here != (cells[i][k + 1] == "seated"):
                out.append(([xe[k + 1], xe[k + 1]], [ye[i], ye[i + 1]]))
            if i + 1 < ny and cells[i + 1][k] is not None and cells[i][k] is not None \
                    and here != (cells[i + 1][k] == "seated"):
                out.append(([xe[k], xe[k + 1]], [ye[i + 1], ye[i + 1]]))
    return out


def _cell_patch(xe, ye, k: int, i: int, hatch: str):
    from matplotlib.patches import Rectangle

    return Rectangle((xe[k], ye[i]), xe[k + 1] - xe[k], ye[i + 1] - ye[i], fill=False,
                     hatch=hatch, edgecolor="k", lw=0.0, alpha=0.55)
