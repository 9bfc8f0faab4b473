"""The paper's Fig. 4: the static resisting force on the shell over elevation.

A shell pushed forward along the tray is resisted by its weight component and
the tray friction (eq. 7, MODEL.md §2)::

    F_f = G (sin j + f cos j),   G = m_s g

for the 152 mm (43.5 kg, paper) and the 122 mm (21.76 kg, assumed, MODEL.md §5)
projectiles.  :func:`simulated_resistance` measures the same force in the
MuJoCo model: a known constant force pushes the shell up the tray and the
resistance is ``F − m_s a`` from the shell's acceleration.

Command line: ``rammer-mj static-force [--elevation 0:70:1] [--friction F]``.
"""

from __future__ import annotations

import io
import math
from collections.abc import Iterable, Sequence
from typing import Any

from .config import PROJECTILE_PRESETS, Config, ConfigError, load_config
from .model import GRAVITY
from .output import check_out_dir, out_arg, write_files

__all__ = [
    "PROJECTILES",
    "parse_elevations",
    "plot_static_force",
    "register",
    "resisting_force",
    "simulated_resistance",
    "static_force_table",
]


# Fig. 4's projectiles: (column, label, mass [kg], source).
PROJECTILES = tuple(
    (f"F_{name}", f"{name[:-2]} mm, {p['mass']:g} kg", float(p["mass"]), p["source"])
    for name, p in sorted(PROJECTILE_PRESETS.items(), key=lambda kv: -kv[1]["mass"])
)


def resisting_force(mass: float, elevation_deg, friction: float):
    """G (sin j + f cos j) in N for a projectile of ``mass`` kg (numpy arrays work too)."""
    import numpy as np

    j = np.radians(elevation_deg)
    out = mass * GRAVITY * (np.sin(j) + friction * np.cos(j))
    return float(out) if np.ndim(out) == 0 else out


def static_force_table(elevations: Iterable[float], friction: float) -> list[dict[str, float]]:
    """One row per elevation: ``elevation_deg`` and ``F_152mm``, ``F_122mm`` in N."""
    rows = []
    for e in elevations:
        row = {"elevation_deg": float(e)}
        for col, _, mass, _ in PROJECTILES:
            row[col] = resisting_force(mass, e, friction)
        rows.append(row)
    return rows


def simulated_resistance(config: Config | None = None, force: float | None = None, *,
                         settle: float = 0.02, window: float = 0.1) -> dict[str, float]:
    """Push the shell of ``config`` up the tray in MuJoCo and measure what resists it.

    A constant ``force`` (default: twice the expected resistance plus 50 N, so
    the shell slides) acts on the ``shell_slide`` joint; after ``settle``
    seconds the mean acceleration over ``window`` seconds gives the
    resistance ``F − m_s a``.  Returns ``{"force", "acceleration",
    "resistance", "expected", "displacement"}`` (SI).
    """
    import mujoco

    from .model import Handles, build_model

    cfg = config if config is not None else load_config()
    m_s = cfg["ammunition.projectile_mass"]
    j = cfg["mechanics.elevation_deg"]
    f = cfg["mechanics.tray_friction"]
    expected = m_s * GRAVITY * (math.sin(math.radians(j)) + f * math.cos(math.radians(j)))
    if force is None:
        force = 2.0 * expected + 50.0
    model = build_model(cfg)
    data = mujoco.MjData(model)
    hd = Handles(model)
    dt = model.opt.timestep
    data.ctrl[:] = 0.0                       # no drive: the rammer rests on its back stop
    data.qfrc_applied[hd.shell_dof] = force
    mujoco.mj_forward(model, data)
    n_settle = int(round(settle / dt))
    n_window = max(1, int(round(window / dt)))
    for _ in range(n_settle):
        mujoco.mj_step(model, data)
    v0, t0 = float(data.qvel[hd.shell_dof]), float(data.time)
    for _ in range(n_window):
        mujoco.mj_step(model, data)
    v1, t1 = float(data.qvel[hd.shell_dof]), float(data.time)
    a = (v1 - v0) / (t1 - t0)
    return {"force": float(force), "acceleration": a, "resistance": float(force) - m_s * a,
            "expected": expected, "displacement": float(data.qpos[hd.shell_qpos])}


def parse_elevations(text: str) -> list[float]:
    """``"0:70:1"`` (end included), ``"0,30,60"`` or ``"45"`` -> elevations in degrees."""
    fix = "write --elevation start:end:step (end included) or a list, e.g. 0:70:1 or 0,30,60"
    text = text.strip()

    def numbers(parts: list[str]) -> list[float]:
        try:
            return [float(s) for s in parts]
        except ValueError:
            raise ConfigError(f"--elevation {text}: not numbers; {fix}") from None

    if ":" in text:
        parts = numbers(text.split(":"))
        if len(parts) != 3:
            raise ConfigError(f"--elevation {text}: not start:end:step; {fix}")
        a, b, step = parts
        if not all(math.isfinite(v) for v in parts) or step <= 0 or b < a:
            raise ConfigError(f"--elevation {text}: use finite numbers, end ≥ start and a "
                              f"step > 0, e.g. {min(a, b):g}:{max(a, b):g}:{abs(step) or 1:g}")
        n = int(math.floor((b - a) / step + 1e-9)) + 1
        if n > 100_000:
            raise ConfigError(f"--elevation {text}: {n} angles; use a larger step")
        values = [float(f"{a + i * step:.12g}") for i in range(n)]
    else:
        values = numbers(text.split(","))
    bad = [v for v in values if not (math.isfinite(v) and -90.0 <= v <= 90.0)]
    if bad:
        raise ConfigError(f"--elevation {text}: {bad[0]:g}° is outside -90…90°; "
                          "use elevations between -90 and 90 degrees")
    return values


def plot_static_force(rows: Sequence[dict[str, Any]], friction: float,
                      checks: Sequence[dict[str, Any]] = ()) -> bytes:
    """Fig. 4 as PNG bytes: resisting force over elevation, one line per projectile."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8.5, 5.2), layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.subplots()
    x = [r["elevation_deg"] for r in rows]
    colors = {"F_152mm": "tab:blue", "F_122mm": "tab:orange"}
    for col, label, _mass, source in PROJECTILES:
        src = "paper" if source == "paper" else "assumed"
        ax.plot(x, [r[col] for r in rows], "-", lw=1.8, color=colors.get(col),
                label=f"{label} ({src})")
    for col, _label, _mass, _src in PROJECTILES:
        pts = [c for c in checks if c["column"] == col]
        if pts:
            ax.plot([c["elevation_deg"] for c in pts], [c["resistance"] for c in pts], "o",
                    mfc="none", ms=7, color=colors.get(col), clip_on=False,
                    label=f"MuJoCo, pushed shell ({_label.split(',')[0]})")
    ax.set_xlabel("elevation angle j [°]")
    ax.set_ylabel("static resisting force F = G(sin j + f cos j) [N]")
    ax.set_title(f"Fig. 4: resisting force on the projectile over elevation, tray friction "
                 f"f = {friction:g}", fontsize=10)
    ax.grid(True, lw=0.4, alpha=0.6)
    if len(x) > 1:
        ax.set_xlim(min(x), max(x))
    if min(r[c[0]] for c in PROJECTILES for r in rows) >= 0:
        ax.set_ylim(bottom=0)
    ax.legend(loc="upper left", fontsize=9, framealpha=0.9)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=120)
    return buf.getvalue()


def _check_points(cfg: Config, elevations: Sequence[float], friction: float) -> list[dict]:
    """MuJoCo's measured resistance at a few of the elevations, for both projectiles."""
    picks = sorted(set([elevations[0], elevations[len(elevations) // 2], elevations[-1]]))
    out = []
    for e in picks:
        for col, _, mass, _ in PROJECTILES:
            c = cfg.replace({"mechanics.elevation_deg": e, "ammunition.projectile_mass": mass,
                             "mechanics.tray_friction": friction})
            r = simulated_resistance(c)
            out.append({"elevation_deg": e, "column": col, **r})
    return out


def cmd_static_force(args) -> int:
    from .cli import config_from_args, default_out

    cfg = config_from_args(args)
    if args.friction is not None:
        cfg = cfg.replace({"mechanics.tray_friction": args.friction})
    friction = cfg["mechanics.tray_friction"]
    elevations = parse_elevations(args.elevation)
    out = check_out_dir(args.out if args.out is not None else default_out("static-force"),
                        kind="static-force")
    checks = _check_points(cfg, elevations, friction) if args.check else []
    rows = static_force_table(elevations, friction)
    cols = ["elevation_deg", *(p[0] for p in PROJECTILES)]
    csv = ",".join(cols) + "\n" + "".join(
        ",".join(repr(r[c]) for c in cols) + "\n" for r in rows)
    png = plot_static_force(rows, friction, checks)
    write_files(out, {"static_force.csv": csv, "static_force.png": png}, kind="static-force")
    if not args.quiet:
        print(f"Fig. 4: static resisting force G(sin j + f cos j), f = {friction:g}, "
              f"g = {GRAVITY:g} m/s²")
        heads = ["elevation [°]", *(f"{p[1]} [N]" for p in PROJECTILES)]
        print("  " + "  ".join(heads))
        for r in rows:
            cells = [f"{r['elevation_deg']:>{len(heads[0])}g}"]
            cells += [f"{r[p[0]]:>{len(h)}.1f}" for p, h in zip(PROJECTILES, heads[1:],
                                                                   strict=True)]
            print("  " + "  ".join(cells))
        for c in checks:
            rel = (c["resistance"] - c["expected"]) / c["expected"]
            print(f"  MuJoCo check {c['column'][2:]:>5} at {c['elevation_deg']:g}°: pushed with "
                  f"{c['force']:.1f} N, resistance {c['resistance']:.2f} N vs "
                  f"{c['expected']:.2f} N ({100 * rel:+.4f} %)")
        print(f"  written            {out}/static_force.csv, static_force.png")
    if checks and any(abs(c["resistance"] - c["expected"]) > 0.01 * c["expected"]
                      for c in checks):
        return 1
    return 0


def register(subparsers) -> None:
    """Add ``rammer-mj static-force`` to the command line."""
    from .cli import add_config_options

    p = subparsers.add_parser(
        "static-force", help="Fig. 4: the static resisting force over elevation (table + PNG)",
        description="The paper's Fig. 4: the force G(sin j + f cos j) that resists pushing the "
                    "152 mm (43.5 kg) and 122 mm (21.76 kg, assumed) projectiles up the tray.")
    add_config_options(p)
    p.add_argument("--elevation", default="0:70:1", metavar="A:B:STEP",
                   help="elevations in degrees: start:end:step (end included) or a list "
                        "(default 0:70:1)")
    p.add_argument("--friction", type=float, metavar="F",
                   help="tray friction coefficient f (default mechanics.tray_friction, 0.15)")
    p.add_argument("--check", action="store_true",
                   help="also push the shell in the MuJoCo model at three elevations and "
                        "compare (exit 1 if off by more than 1 %%)")
    p.add_argument("--out", metavar="DIR", type=out_arg,
                   help="output folder (default rammer-runs/static-force-<time>)")
    p.add_argument("--quiet", "-q", action="store_true", help="no table on the screen")
    p.set_defaults(func=cmd_static_force)
