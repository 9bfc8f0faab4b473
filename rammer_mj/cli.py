"""The ``rammer-mj`` command: trial, compare, view, sweep, static-force, keys.

Conventions every subcommand keeps: SI inside, people's units on screen
(MPa, mm, m/s, °); a bad input is one line on stderr naming the key and the
fix, exit status 2, nothing written; results are written atomically.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from .config import PARAMS, ConfigError, _echo, load_config
from .guards import EXIT_GUARD, GuardError
from .output import out_arg
from .results import check_out_dir

__all__ = ["main", "build_parser", "config_from_args", "add_config_options", "Progress",
           "default_out"]


class _Parser(argparse.ArgumentParser):
    """argparse, but a usage error is one line and exit status 2."""

    def error(self, message: str):  # noqa: D401 - argparse API
        self.exit(2, f"{self.prog}: {message}; see `{self.prog} --help`\n")


class _SetAction(argparse.Action):
    """--set KEY=VALUE; ``--set KEY VALUE`` (a space for the '=') is named as the slip it is."""

    def __call__(self, parser, namespace, value, option_string=None):
        if "=" not in value:
            raise argparse.ArgumentError(
                self, f"{_echo(repr(value))} has no '='; write KEY=VALUE as one word, "
                      f"e.g. --set {_echo(value.strip()) or 'mechanics.elevation_deg'}=<value>")
        setattr(namespace, self.dest, [*(getattr(namespace, self.dest) or []), value])


def add_config_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--config", metavar="FILE.toml",
                   help="configuration file (TOML, MODEL.md §5 keys)")
    p.add_argument("--set", metavar="KEY=VALUE", action=_SetAction, default=[], dest="overrides",
                   help="override one key, e.g. --set mechanics.elevation_deg=45 (repeatable)")


def config_from_args(args: argparse.Namespace):
    return load_config(getattr(args, "config", None), getattr(args, "overrides", None) or None)


def default_out(kind: str) -> Path:
    return Path("rammer-runs") / f"{kind}-{time.strftime('%Y%m%d-%H%M%S')}"


class Progress:
    """A tqdm bar on a terminal (stderr), silent otherwise: against the real end of the ram.

    A ram ends at the end position, not at ``solver.duration`` (a cycle's 6 s, where a ram
    ends near 0.9 s): attached to the running :class:`~rammer_mj.Simulation`, the bar follows
    the shell's travel toward the end position, then, in a cycle, the rammer's way back,
    with the simulated time beside it (:func:`progress_words`).
    """

    def __init__(self, total: float, desc: str, enabled: bool | None = None):
        if enabled is None:
            enabled = sys.stderr.isatty()
        self.bar = None
        self.sim = None
        self.total = total
        if enabled:
            from tqdm import tqdm

            self.prefix = desc
            self.bar = tqdm(total=100, desc=desc, leave=False, file=sys.stderr,
                            bar_format="{desc} {percentage:3.0f}%|{bar}| [{elapsed}]")

    def attach(self, sim) -> None:
        """Read positions from ``sim`` (called by Simulation.run; again on a retry)."""
        self.sim = sim
        self.phase = "ramming"
        self.x_back = 0.0
        hd = sim.handles
        self._i = (hd.shell_qpos, hd.rammer_qpos)

    def __call__(self, t: float, t_max: float) -> None:
        if self.bar is None:
            return
        if self.sim is None:
            share, words = t / t_max, f"simulated {t:.3f} of {t_max:g} s"
        else:
            cfg, q = self.sim.config, self.sim.data.qpos
            x_s, x_r = float(q[self._i[0]]), float(q[self._i[1]])
            if self.phase == "ramming" and x_s >= cfg["mechanics.ram_length"]:
                self.phase, self.x_back = "returning", x_r
            self.x_back = max(self.x_back, x_r)
            share, words = progress_words(t, x_s, x_r, cfg["mechanics.ram_length"],
                                          self.phase, self.x_back)
        self.bar.n = round(100 * min(max(share, 0.0), 1.0), 1)
        self.bar.set_description_str(f"{self.prefix}: {words}", refresh=True)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def progress_words(t: float, x_s: float, x_r: float, L: float, phase: str,
                   x_back: float) -> tuple[float, str]:
    """(share 0…1, words) of a running trial: the shell's way to the end position L, then
    the rammer's way back from the furthest it got (``x_back``) to its stop."""
    if phase == "ramming":
        return x_s / L, f"simulated {t:.3f} s; shell {x_s * 1e3:.0f} of {L * 1e3:.0f} mm"
    back = 1.0 - x_r / x_back if x_back > 0 else 1.0
    return back, f"simulated {t:.3f} s; rammed, rammer returning, {x_r * 1e3:.0f} mm from its stop"


def _mpa(p: float) -> str:
    return f"{p / 1e6:.2f} MPa"


def _kn(f: float) -> str:
    return f"{f / 1e3:.2f} kN"


# A suspect trial (it carries warnings) under --strict: this exit status (2 is bad input)
EXIT_SUSPECT = 3


def format_summary(s: dict[str, Any]) -> str:
    """The short human summary of a trial (people's units).

    The run's identity first, then the Table 1 verdict on the end position and
    the cycle's outcome side by side; a run with warnings says SUSPECT on its
    verdict line (the warnings follow the summary), never a clean "within".
    """
    from .plots import identity
    from .table1 import band

    c = s["config"]
    lines = [identity(s) + f"; engine {s['engine']}"]
    b = band(c["ammunition"]["kind"])
    suspect = " — SUSPECT: the run carries warnings (below)" if s.get("suspect") else ""
    if s["rammed"]:
        lines.append(f"  rammed in          {s['t_ram']:.3f} s  (clearance taken up at "
                     f"{(s['t_engage'] or 0):.3f} s)")
        lines.append(f"  shell velocity     {s['v_shell_end']:.3f} m/s at the end position "
                     f"(rammer {s['v_rammer_end']:.3f} m/s)")
        if s.get("engaged_at_end") is not None:
            regime = "the rammer still pushing (linkage engaged)" if s["engaged_at_end"] else \
                f"the shell coasting {s['gap_at_end'] * 1e3:.1f} mm ahead of the rammer head"
            lines.append(f"  at the end         {regime}")
        lines.append(f"  peak shell speed   {s['v_shell_max']:.3f} m/s before the end position")
        words = {"within": f"in Table 1's range ({b.text()}, {b.label})",
                 "marginal": f"inside some of Table 1's sources but not all ({b.text()}, "
                             f"{b.label})",
                 "below": f"BELOW Table 1 ({b.text()}, {b.label}): the shell may fall back",
                 "above": f"ABOVE Table 1 ({b.text()}, {b.label}): too hard a ram"}
        lines.append(f"  verdict            {s['verdict']}: {words[s['verdict']]}{suspect}")
    else:
        lines.append(f"  NOT RAMMED: {s['reason']} at {s['t_end']:.3f} s")
        lines.append(f"  verdict            not rammed{suspect}")
    if s.get("outcome") is not None:
        shout = s["outcome"] if s["outcome"] == "seated" else s["outcome"].upper()
        lines.append(f"  outcome            {shout}: {s['outcome_detail']}"
                     f"{suspect if s['outcome'] == 'seated' else ''}")
        if s.get("s_max") is not None:
            margin = ("margin none (at this elevation nothing pulls the shell out)"
                      if s["retention_margin"] is None else
                      f"margin {s['retention_margin']:.2f} (retention + friction over the weight "
                      "along the tray)")
            lines.append(f"  seating            depth {s['s_max'] * 1e3:.1f} mm, band force peak "
                         f"{_kn(s['f_band_max'])}, retention {_kn(s['f_retention'])}, {margin}")
        if s.get("t_reverse") is not None:
            lines.append(f"  reversal           {s['t_reverse']:.3f} s by the "
                         f"{s['reverse_cause']}, held thrust {_kn(s['f_held'])}")
        else:
            lines.append("  reversal           none")
        if s.get("cycle_time") is not None:
            lines.append(f"  cycle              rammer back and at rest at "
                         f"{s['cycle_time']:.3f} s; oil {s['oil_cycle'] * 1e3:.2f} L")
        else:
            lines.append(f"  cycle              NOT COMPLETE: {s['reason']} at {s['t_end']:.3f} s; "
                         f"oil so far {s['oil_cycle'] * 1e3:.2f} L")
    lines.append(f"  p1 peak / steady   {_mpa(s['p1_max'])} / {_mpa(s['p1_mean_steady'])}"
                 + ("" if s.get("outcome") is None else
                    f"  (whole cycle peak {_mpa(s['p1_max_cycle'])})"))
    lines.append(f"  p2 peak / steady   {_mpa(s['p2_max'])} / {_mpa(s['p2_mean_steady'])}"
                 + ("" if s.get("outcome") is None else
                    f"  (whole cycle peak {_mpa(s['p2_max_cycle'])})"))
    if s.get("p_s_mean_steady") is not None:   # MODEL.md §8: the pump supply
        lines.append(f"  supply p_s         steady {_mpa(s['p_s_mean_steady'])}, lowest "
                     f"{_mpa(s['p_s_min'])} during the ram; pump delivers "
                     f"{s['q_pump_mean'] * 1e3:.3f} L/s (steady)")
    lines.append(f"  mean supply flow   {s['q_supply_mean'] * 1e3:.3f} L/s "
                 f"({s['q_supply_mean']:.3e} m³/s) during the ram")
    cav = "YES: a pressure reached the vapour floor" if s["cavitation"] else "no"
    lines.append(f"  cavitation         {cav}")
    return "\n".join(lines)


def cmd_trial(args: argparse.Namespace) -> int:
    from .simulation import run_trial

    cfg = config_from_args(args)
    from .stability import check_timestep

    check_timestep(cfg)  # refuse before anything is created
    from .inspection.cli import measure_writer

    measured = measure_writer(args.measure)  # a bad sensors file, too
    if args.every < 1:
        raise ConfigError(f"--every {args.every}: use a whole number ≥ 1")
    out = check_out_dir(args.out if args.out else default_out("trial"))
    what = "cycle" if cfg["control.mode"] == "cycle" else "ram"
    bar = Progress(cfg["solver.duration"], f"{what} ({args.engine})",
                   None if not args.quiet else False)
    try:
        result = run_trial(cfg, engine=args.engine, progress=bar)
    finally:
        bar.close()
    s = result.summary
    if not args.quiet:
        print(format_summary(s))
        for w in s["warnings"]:
            print(f"  warning            {w}")
    extra = measured(result, out, quiet=args.quiet) if measured is not None else None
    result.write(out, every=args.every, plot=not args.no_plot, extra=extra)
    if not args.quiet:
        print(f"  written            {out}/timeseries.csv, summary.json"
              + ("" if args.no_plot else ", ram.png") + (", measured.csv" if extra else ""))
    if args.strict and s.get("suspect"):
        print(f"rammer-mj trial: suspect result ({len(s['warnings'])} warning"
              f"{'s' if len(s['warnings']) != 1 else ''}; see summary.json); exit status "
              f"{EXIT_SUSPECT} (--strict)", file=sys.stderr)
        return EXIT_SUSPECT
    return 0


def cmd_keys(args: argparse.Namespace) -> int:
    for p in PARAMS:
        unit = f" [{p.unit}]" if p.unit else ""
        default = p.default if isinstance(p.default, (bool, str)) else \
            "none" if p.default is None else f"{p.default:g}"
        print(f"{p.key:34s} = {default!s:>10}{unit:14s} {p.source:10s} {p.doc}; "
              f"{p.range_text()}")
    return 0


# Subcommands that live elsewhere register themselves through these hooks
# (module, function): imported lazily so `rammer-mj trial` needs no viser or dask.
_PLUGINS: list[tuple[str, str]] = [
    ("rammer_mj.studies.cli", "register"),    # compare, sweep
    ("rammer_mj.staticforce", "register"),
    ("rammer_mj.inspection.cli", "register"),
    ("rammer_mj.optimize.cli", "register"),    # optimize
    ("viewer.cli", "register"),
]


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="rammer-mj", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version="rammer-mj 0.1.0")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    p = sub.add_parser("trial", help="run one trial (a ram, or the whole cycle) headless and "
                                     "write its results",
                       epilog=f"exit status: 0 done; 2 bad input (nothing written); "
                              f"{EXIT_SUSPECT} with --strict, a suspect trial (results written); "
                              f"{EXIT_GUARD} the trial was stopped by a runtime check (a result "
                              "no device can give: nothing written)")
    add_config_options(p)
    p.add_argument("--engine", choices=("mujoco", "reference"), default="mujoco",
                   help="mujoco (the simulation, default) or reference "
                        "(independent Radau solution)")
    p.add_argument("--out", metavar="DIR", type=out_arg,
                   help="output folder (default rammer-runs/trial-<time>)")
    p.add_argument("--every", type=int, default=1, metavar="N",
                   help="write every N-th step to timeseries.csv (default 1)")
    p.add_argument("--no-plot", action="store_true", help="skip ram.png")
    p.add_argument("--measure", metavar="SENSORS.toml",
                   help="also write measured.csv: the trial as these sensors would read it "
                        "(rate, noise, quantisation, lag, range; see rammer-mj inspect)")
    p.add_argument("--quiet", "-q", action="store_true", help="no summary, no progress bar")
    p.add_argument("--strict", action="store_true",
                   help=f"exit with status {EXIT_SUSPECT} when the trial is suspect (it carries "
                        "warnings); the results are written all the same")
    p.set_defaults(func=cmd_trial)

    p = sub.add_parser("keys", help="list the configuration keys, defaults and sources")
    p.set_defaults(func=cmd_keys)

    import importlib

    for module, func in _PLUGINS:
        try:
            mod = importlib.import_module(module)
        except ModuleNotFoundError as err:
            if err.name and module.startswith(err.name):
                continue  # that part is not built yet
            raise
        getattr(mod, func)(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    func: Callable[[argparse.Namespace], int] = args.func
    try:
        return int(func(args) or 0)
    except ConfigError as err:
        print(f"rammer-mj {args.command}: {err}", file=sys.stderr)
        return 2
    except GuardError as err:  # an accepted input whose run is not the device's (issue 9)
        print(f"rammer-mj {args.command}: {err}", file=sys.stderr)
        return EXIT_GUARD
    except KeyboardInterrupt:
        print(f"rammer-mj {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # `rammer-mj trial | head`: the reader left, not an error
        sys.stderr.close()
        return 0
    except OSError as err:  # e.g. the disk filled up while writing the results
        where = f" {err.filename}" if getattr(err, "filename", None) else ""
        print(f"rammer-mj {args.command}: cannot write{where}: {err.strerror or err}; "
              "check the output folder", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
