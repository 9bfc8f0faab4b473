"""The study commands: ``rammer-mj sweep``, ``compare`` (``seating-map``: :mod:`.map_cli`).

Conventions of every command: a bad input is one line naming the key and the
fix, exit status 2, nothing written; people's units on screen.  A sweep exits
1 if some trial failed (its row has the error), 130 when interrupted — after
saying how many trials are saved and the exact command that completes it.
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
from .trial import default_workers, one_line

__all__ = ["cmd_compare", "cmd_sweep", "register"]


def _dask_executor(address: str, workers: int):
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise ConfigError("--dask needs dask.distributed; install it with pip install "
                          "'dask[distributed]' (from a clone: pip install '.[dask]')") from None
    import logging

    if address == "local":
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                               dashboard_address=None, silence_logs=logging.ERROR)
        return Client(cluster), cluster
    try:
        client = Client(address, timeout="10s")
    except (OSError, TimeoutError, ValueError) as err:
        raise ConfigError(f"--dask {address}: cannot reach the scheduler "
                          f"({one_line(err)}); check the address (e.g. tcp://host:8786) "
                          "or use --dask local") from None
    return client, None


def _resume_command(args, out: Path) -> str:
    """The exact command that completes this sweep."""
    from .command import resume_command

    return resume_command(["sweep"], out, dask=args.dask, workers=args.workers,
                          no_plot=args.no_plot)


def _study(args, out: Path):
    from .study import study_from_vary, with_auto_step

    if args.resume and not args.vary:
        if args.config or args.overrides or args.samples is not None or args.seed is not None \
                or args.sampling is not None:
            raise ConfigError("--resume without --vary takes the study from "
                              f"{out / 'study.json'}; drop --config/--set/--samples/--seed/"
                              "--sampling, or repeat the whole command")
        return read_study(out)
    from ..config import load_config

    base = load_config(args.config, args.overrides or None)
    keys = [v.split("=", 1)[0].strip() for v in args.vary]
    return study_from_vary(with_auto_step(base, keys), args.vary, args.samples, args.seed,
                           args.sampling)


def cmd_sweep(args) -> int:
    from ..cli import default_out
    from ..output import out_path
    from .command import study_run
    from .report import print_report
    from .runner import run_study

    if args.workers is not None and args.workers < 1:
        raise ConfigError(f"--workers {args.workers}: use a whole number ≥ 1")
    if args.samples is not None and args.samples < 1:
        raise ConfigError(f"--samples {args.samples}: use a whole number ≥ 1")
    if args.resume and args.out is None:
        raise ConfigError("--resume needs the folder of the sweep; give --out DIR")
    out = out_path(args.out) if args.out is not None else default_out("sweep")
    study = _study(args, out)
    workers = args.workers or default_workers()
    quiet = args.quiet
    n = len(study.trials)
    if study.meta.get("sampling") == "sobol" and n & (n - 1) and not quiet:
        p2 = 1 << (n.bit_length() - 1)
        print(f"rammer-mj sweep: note: Sobol points are balanced for a power of two samples; "
              f"{n} is not one (use {p2} or {2 * p2})", file=sys.stderr)

    t0 = time.perf_counter()
    ran = [0]

    def note(line: str) -> None:
        print(f"rammer-mj sweep: {line}", file=sys.stderr)

    with study_run("sweep", _resume_command(args, out), out / RESULTS_CSV,
                   "complete the sweep with") as run:
        executor = None
        if args.dask:
            client, cluster = _dask_executor(args.dask, workers)
            run.closers += [client, cluster]
            executor = client.get_executor()
        pool = Pool(executor, workers)

        def on_start(n_done: int, n_todo: int) -> None:
            ran[0] = n_todo
            if quiet:
                return
            where = (f"Dask {args.dask}" + (f" ({workers} workers)" if args.dask == "local"
                                             else "")) if args.dask else pool.describe(n_todo)
            what = ("Monte Carlo (" + study.meta.get("sampling", "random") + ", seed "
                    + str(study.meta.get("seed")) + ")" if study.mode == "monte-carlo"
                    else study.mode)
            step = study.base["solver.timestep"]
            step = "auto" if step == "auto" else f"{step:g} s"
            head = (f"sweep: {len(study.trials)} trials ({what} over {', '.join(study.keys)}; "
                    f"time step {step})")
            if n_done:
                head += f"; resuming: {n_done} done, running {n_todo}"
            print(f"{head} on {where} -> {out}", file=sys.stderr)

        rows = run_study(study, None, out, pool=pool, resume=args.resume,
                         progress=False if quiet else None, plot=not args.no_plot,
                         on_start=on_start, on_note=note)
    if run.status is not None:
        return run.status
    n_err = sum(1 for r in rows if r.get("error"))
    if not quiet:
        dt = time.perf_counter() - t0
        print_report(study, rows)
        files = [RESULTS_CSV]
        if (out / "results.parquet").is_file():
            files.append("results.parquet")
        if not args.no_plot:
            files.append("sweep.png")
        steps = sorted({r["timestep"] for r in rows if r.get("timestep")})
        used = "" if not steps else (f"; time step {steps[0] * 1e3:g} ms" if len(steps) == 1
                                     else f"; time steps {steps[0] * 1e3:g}–"
                                          f"{steps[-1] * 1e3:g} ms")
        print(f"  ran                {ran[0]} trials in {dt:.1f} s"
              + (f" ({ran[0] / dt:.1f} trials/s)" if dt > 0 and ran[0] else "") + used)
        print(f"  written            {out}/" + ", ".join(files))
    if n_err:
        first = next(r for r in rows if r.get("error"))
        print(f"rammer-mj sweep: {n_err} of {len(rows)} trials failed (see the error column), "
              f"e.g. #{first['index']}: {first['error']}", file=sys.stderr)
        return 1
    return 0


def cmd_compare(args: argparse.Namespace) -> int:
    from ..cli import config_from_args, default_out
    from ..output import check_out_dir
    from .compare import claims_lines, compare, cycle_lines, table_lines, write
    from .held import held_lines

    cfg = config_from_args(args)
    elevations = list(dict.fromkeys(args.elevation)) if args.elevation else None
    for j in elevations or ():
        cfg.replace({"mechanics.elevation_deg": j})  # validates each
    if args.workers is not None and args.workers < 1:
        raise ConfigError(f"--workers {args.workers}: use a whole number ≥ 1")
    out = check_out_dir(args.out if args.out is not None else default_out("compare"),
                        kind="compare")
    if args.designs:   # MODEL.md §8: the original cylinder, the regenerative, the rotary
        from .designs import cmd_designs

        return cmd_designs(args, cfg, elevations, out)
    report = compare(cfg, elevations, workers=args.workers,
                     progress=False if args.quiet else None)
    write(report, out)
    if not args.quiet:
        from .labels import identity

        print("Linear (regenerative cylinder) against rotary (motor, pinion and rack), "
              "same shell, tray and source:")
        print(identity(cfg, ["motor", "mechanics.elevation_deg"]) + "\n")
        print("The ram (the paper's scope, to the end position):")
        print("\n".join(table_lines(report["rows"], report["elevations"])))
        cyc = cycle_lines(report["rows"], report["elevations"])
        if cyc:
            print("\nThe cycle (MODEL.md §7: seating, reversal, return):")
            print("\n".join(cyc))
        held = held_lines(report.get("held") or {})
        if held:
            print()
            print("\n".join(held))
        print()
        print("\n".join(claims_lines(report)))
        print(f"\nwritten {out}/compare.csv, compare.json, compare.png")
    return 0


def _elevation(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"{text!r} is not a number of degrees; give them apart, e.g. --elevation 0 30 60"
        ) from None


def _register_compare(sub) -> None:
    from ..cli import add_config_options

    p = sub.add_parser("compare", help="linear against rotary motor (the paper's comparison)")
    add_config_options(p)
    p.add_argument("--elevation", nargs="+", type=_elevation, metavar="DEG",
                   help="elevations to compare at (default: the configuration's)")
    p.add_argument("--workers", type=int, metavar="N",
                   help=f"parallel processes (default the CPU count, {default_workers()} here)")
    p.add_argument("--out", metavar="DIR", type=out_arg,
                   help="output folder (default rammer-runs/compare-<time>)")
    p.add_argument("--quiet", "-q", action="store_true", help="write the files only")
    from .designs import add_design_options

    add_design_options(p)   # --designs, --flows (MODEL.md §8)
    p.set_defaults(func=cmd_compare)


def _register_sweep(subparsers) -> None:
    from ..cli import add_config_options

    p = subparsers.add_parser(
        "sweep", help="run a grid or Monte Carlo study over configuration keys",
        description="Run many trials over configuration keys, in parallel: one row per trial\n"
                    "in results.csv (streamed as trials finish), results.parquet (with pyarrow),\n"
                    "study.json and sweep.png in --out.  Unless --set gives solver.timestep,\n"
                    "trials take solver.timestep = \"auto\" (the largest accurate step).",
        epilog="examples:\n"
               "  rammer-mj sweep --vary mechanics.elevation_deg=0:70:5 "
               "--vary motor=linear,rotary\n"
               "  rammer-mj sweep --samples 256 --seed 1 --sampling sobol \\\n"
               "      --vary 'mechanics.tray_friction=truncnorm(-2,2,loc=0.15,scale=0.025)' \\\n"
               "      --vary 'linear.R1=normal(2.2e11,1e10)'          (quote the brackets)\n"
               "  rammer-mj sweep --resume --out DIR     (run what an interrupted sweep missed)\n"
               "exit status: 0 all trials ran, 1 some trial failed (its row has the error), "
               "2 bad input, 130 interrupted",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    add_config_options(p)
    p.add_argument("--vary", action="append", default=[], metavar="KEY=SPEC",
                   help="a key and its values: a:b:step (end included), v1,v2,... ; with "
                        "--samples: normal(mu,sd), uniform(a,b), choice(v1,v2,...) or any "
                        "scipy.stats distribution with its parameters (repeatable)")
    p.add_argument("--samples", type=int, metavar="N", help="Monte Carlo: draw N trials")
    p.add_argument("--seed", type=int, metavar="S", help="Monte Carlo seed (default 0)")
    p.add_argument("--sampling", choices=("random", "sobol", "lhs"),
                   help="Monte Carlo: pseudo-random draws (default), scrambled Sobol points "
                        "(use a power of 2 samples) or a Latin hypercube")
    p.add_argument("--workers", type=int, metavar="N",
                   help=f"parallel processes (default the CPU count, {default_workers()} here; "
                        "1 runs the trials in this process)")
    p.add_argument("--dask", metavar="ADDRESS",
                   help="run the trials on a Dask cluster: a scheduler address (its workers "
                        "need rammer-mj installed), or 'local' for a local cluster of "
                        "--workers processes")
    p.add_argument("--out", metavar="DIR", type=out_arg,
                   help="output folder (default rammer-runs/sweep-<time>)")
    p.add_argument("--resume", action="store_true",
                   help="complete the sweep in --out: run only the trials missing there")
    p.add_argument("--no-plot", action="store_true", help="skip sweep.png")
    p.add_argument("--quiet", "-q", action="store_true", help="no progress bar, no report")
    p.set_defaults(func=cmd_sweep)


def register(subparsers) -> None:
    """Add ``rammer-mj compare``, ``sweep`` and ``seating-map`` to the command line."""
    from .map_cli import register as register_map

    _register_compare(subparsers)
    _register_sweep(subparsers)
    register_map(subparsers)
