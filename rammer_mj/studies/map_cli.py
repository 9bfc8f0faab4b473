"""``rammer-mj seating-map``: the seating map of :mod:`.seating_map` from the command line.

Conventions as ``sweep``: a bad input is one line and exit 2 with nothing
written; 1 if a trial failed (its row has the error); 130 when interrupted,
after saying how many trials are saved and the command that completes it.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from ..config import ConfigError
from ..output import out_arg
from .executor import Pool
from .store import RESULTS_CSV, read_study
from .trial import default_workers

__all__ = ["cmd_seating_map", "register"]


def _resume_command(args, out: Path) -> str:
    from .command import resume_command

    return resume_command(["seating-map"], out, workers=args.workers, no_plot=args.no_plot)


def _study(args, out: Path):
    from ..config import load_config
    from .seating_map import AXES, DEFAULT_ELEVATION, axis_values, map_study

    given = [args.elevation, args.pressure, args.friction, args.motors]
    if args.resume and not any(given) and not args.config and not args.overrides:
        study = read_study(out)
        if "map" not in study.meta:
            raise ConfigError(f"--resume: {out} holds a sweep, not a seating map; resume it with "
                              f"rammer-mj sweep --resume --out {out}")
        return study
    if args.pressure and args.friction:
        raise ConfigError("--pressure and --friction: give one second axis (pressure is the "
                          "default)")
    axis = "friction" if args.friction else "pressure"
    elevations = axis_values(args.elevation or DEFAULT_ELEVATION, "elevation")
    ys = axis_values(args.friction or args.pressure or AXES[axis][3], axis)
    motors = [m.strip() for m in (args.motors or "linear,rotary").split(",")]
    base = load_config(args.config, args.overrides or None)
    return map_study(base, elevations, ys, axis, motors)


def cmd_seating_map(args) -> int:
    from ..cli import default_out
    from ..output import out_path
    from .command import study_run
    from .seating_map import map_lines, run_map

    if args.workers is not None and args.workers < 1:
        raise ConfigError(f"--workers {args.workers}: use a whole number ≥ 1")
    if args.resume and args.out is None:
        raise ConfigError("--resume needs the folder of the map; give --out DIR")
    out = out_path(args.out) if args.out is not None else default_out("seating-map")
    study = _study(args, out)
    workers = args.workers or default_workers()
    pool = Pool(None, workers)
    t0 = time.perf_counter()
    ran = [0]

    def on_start(n_done: int, n_todo: int) -> None:
        ran[0] = n_todo
        if args.quiet:
            return
        head = f"seating map: {len(study.trials)} cycles ({', '.join(study.keys)})"
        if n_done:
            head += f"; resuming: {n_done} done, running {n_todo}"
        print(f"{head} on {pool.describe(n_todo)} -> {out}", file=sys.stderr)

    def note(line: str) -> None:
        print(f"rammer-mj seating-map: {line}", file=sys.stderr)

    with study_run("seating-map", _resume_command(args, out), out / RESULTS_CSV,
                   "complete the map with") as run:
        m = run_map(study, out, resume=args.resume, pool=pool,
                    progress=False if args.quiet else None, plot=not args.no_plot,
                    on_start=on_start, on_note=note)
    if run.status is not None:
        return run.status
    rows = m.rows
    if not args.quiet:
        from .plot_seating_map import title_lines

        dt = time.perf_counter() - t0
        print("\n".join(title_lines(m)))
        print("\n".join(map_lines(m)))
        files = [RESULTS_CSV] + ([] if args.no_plot else ["seating_map.png"])
        print(f"  ran                {ran[0]} trials in {dt:.1f} s")
        print(f"  written            {out}/" + ", ".join(files))
    n_err = sum(1 for r in rows if r.get("error"))
    if n_err:
        first = next(r for r in rows if r.get("error"))
        print(f"rammer-mj seating-map: {n_err} of {len(rows)} trials failed (see the error "
              f"column), e.g. #{first['index']}: {first['error']}", file=sys.stderr)
        return 1
    return 0


def register(sub) -> None:
    from ..cli import add_config_options
    from .seating_map import AXES, DEFAULT_ELEVATION

    p = sub.add_parser(
        "seating-map", help="where the shell seats, falls back or is not rammed: elevation × "
                            "supply pressure (or tray friction), both motors",
        description="Run the whole cycle (MODEL.md §7) over a grid of elevation × supply\n"
                    "pressure (or × tray friction) for each motor, and draw seating_map.png:\n"
                    "seated, fell back, not rammed, with the boundary.  Trials take\n"
                    "solver.timestep = \"auto\" and solver.duration = 12 s unless --set gives "
                    "them.",
        epilog="examples:\n"
               "  rammer-mj seating-map --out runs/map\n"
               "  rammer-mj seating-map --elevation 0:75:5 --pressure 1:4:0.1 --motors rotary\n"
               "  rammer-mj seating-map --friction 0.05:0.35:0.05 --set source.pressure_mean=3e6\n"
               "  rammer-mj seating-map --resume --out runs/map   (run what is missing)\n"
               "exit status: 0 all trials ran, 1 some trial failed, 2 bad input, 130 interrupted",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    add_config_options(p)
    p.add_argument("--elevation", metavar="DEG",
                   help=f"elevations in degrees, a:b:step or v1,v2,... (default "
                        f"{DEFAULT_ELEVATION})")
    p.add_argument("--pressure", metavar="MPA",
                   help=f"supply pressures p_mean in MPa (default {AXES['pressure'][3]})")
    p.add_argument("--friction", metavar="F",
                   help="tray frictions f instead of pressures, e.g. "
                        f"{AXES['friction'][3]}")
    p.add_argument("--motors", metavar="M", help="linear,rotary (default), linear or rotary")
    p.add_argument("--workers", type=int, metavar="N",
                   help=f"parallel processes (default the CPU count, {default_workers()} here)")
    p.add_argument("--out", metavar="DIR", type=out_arg,
                   help="output folder (default rammer-runs/seating-map-<time>)")
    p.add_argument("--resume", action="store_true",
                   help="complete the map in --out: run only the trials missing there")
    p.add_argument("--no-plot", action="store_true", help="skip seating_map.png")
    p.add_argument("--quiet", "-q", action="store_true", help="no progress bar, no report")
    p.set_defaults(func=cmd_seating_map)
