"""``rammer-mj optimize OPT.toml``: the command.

Exit status: 0 an optimum (best.toml written); 1 infeasible (least_violating.toml
written, the report says what fails where) or a study error; 2 bad input,
nothing written; 130 interrupted (the finished trials are on disk: the same
command with ``--resume`` carries on without computing them again).
"""

from __future__ import annotations

import sys
from pathlib import Path

from ..config import ConfigError
from ..output import out_arg
from ..studies.trial import default_workers

__all__ = ["cmd_optimize", "register"]


def _resume_command(args, out: Path) -> str:
    from ..studies.command import resume_command

    return resume_command(["optimize", args.problem], out, dask=args.dask,
                          workers=args.workers)


def cmd_optimize(args) -> int:
    from ..cli import default_out
    from ..output import out_path
    from ..studies.cli import _dask_executor
    from ..studies.command import study_run
    from .outputs import report_lines
    from .problem import load_problem
    from .run import check_problem, optimize

    if args.workers is not None and args.workers < 1:
        raise ConfigError(f"--workers {args.workers}: use a whole number ≥ 1")
    if args.resume and args.out is None:
        raise ConfigError("--resume needs the folder of the optimisation; give --out DIR")
    problem = load_problem(args.problem)
    check_problem(problem)               # before any folder or cluster exists
    out = out_path(args.out) if args.out is not None else default_out("optimize")
    workers = args.workers or default_workers()
    quiet = args.quiet

    def note(line: str) -> None:
        if not quiet:
            print(f"optimize: {line}", file=sys.stderr)

    with study_run("optimize", _resume_command(args, out), out, "carry on with",
                   of_total=False) as run:
        executor = None
        if args.dask:
            client, cluster = _dask_executor(args.dask, workers)
            run.closers += [client, cluster]
            executor = client.get_executor()
        if not quiet:
            where = f"Dask {args.dask}" if args.dask else f"{workers} worker" + \
                ("s" if workers > 1 else "")
            o = " and ".join(x.text() for x in problem.objectives)
            print(f"optimize: {len(problem.variables)} variables, {len(problem.cases)} cases, "
                  f"{len(problem.constraints)} constraints; minimising {o}; on {where} -> "
                  f"{out}", file=sys.stderr)
        res = optimize(problem, out, executor=executor, workers=workers, resume=args.resume,
                       progress=False, on_note=note, plot=not args.no_plot)
    if run.status is not None:
        return run.status
    if not quiet:
        print("\n".join(report_lines(problem, res)))
        c = res.counts
        print(f"  ran                {c['trials_computed']} trials ({c['trials_on_disk']} were "
              f"on disk), {c['designs']} designs, in {res.wall_time:.1f} s")
        print(f"  written            {out}/" + ", ".join(res.files))
    if not res.feasible:
        print("rammer-mj optimize: infeasible: no design meets every constraint in every case; "
              f"the least-violating design is in {out}/least_violating.toml (not a result)",
              file=sys.stderr)
        return 1
    return 0


def register(subparsers) -> None:
    """Add ``rammer-mj optimize`` to the command line."""
    import argparse

    p = subparsers.add_parser(
        "optimize", help="search design keys so every case meets the constraints "
                         "(differential evolution; a Pareto front for two objectives)",
        description="Optimise configuration keys within bounds so that every operating case\n"
                    "meets the constraints, minimising one objective (or two: a Pareto front\n"
                    "by the ε-constraint method).  See the README's \"Design optimisation\".",
        epilog="example:\n  rammer-mj optimize examples/optimize/seat_both_motors.toml "
               "--out runs/opt\nexit status: 0 an optimum, 1 infeasible (least_violating.toml) "
               "or a lost trial, 2 bad input (nothing written), 130 interrupted (--resume)",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("problem", metavar="OPT.toml", help="the problem file")
    p.add_argument("--out", metavar="DIR", type=out_arg,
                   help="output folder (default rammer-runs/optimize-<time>)")
    p.add_argument("--workers", type=int, metavar="N",
                   help=f"parallel processes (default the CPU count, {default_workers()} here)")
    p.add_argument("--dask", metavar="ADDRESS",
                   help="run the trials on a Dask cluster (a scheduler address, or 'local')")
    p.add_argument("--resume", action="store_true",
                   help="carry on in --out: trials already there are not computed again")
    p.add_argument("--no-plot", action="store_true", help="skip convergence.png, pareto.png")
    p.add_argument("--quiet", "-q", action="store_true", help="no progress, no report")
    p.set_defaults(func=cmd_optimize)
