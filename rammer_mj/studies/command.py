"""What every study command (sweep, seating-map, optimize) does around its run.

SIGTERM is read as Ctrl-C, so a killed study stops like an interrupted one; a stopped
run prints one line — how many trials are saved where, and the exact command that
carries on (``--resume``) — and leaves the command its exit status: 130 interrupted,
1 a lost trial (:class:`~rammer_mj.studies.executor.SweepError`).  A Dask client and
cluster given to :attr:`StudyRun.closers` are closed on the way out, whatever happened.
"""

from __future__ import annotations

import contextlib
import shlex
import signal
import sys
from collections.abc import Iterator
from pathlib import Path

from .executor import SweepError
from .runner import StudyInterrupted

__all__ = ["StudyRun", "resume_command", "study_run"]


def resume_command(words: list[str], out: Path, *, dask: str | None = None,
                   workers: int | None = None, no_plot: bool = False) -> str:
    """The exact command that carries a study on: ``rammer-mj WORDS --resume --out OUT``
    and the options it ran with."""
    cmd = ["rammer-mj", *words, "--resume", "--out", str(out)]
    if dask:
        cmd += ["--dask", dask]
    if workers:
        cmd += ["--workers", str(workers)]
    if no_plot:
        cmd.append("--no-plot")
    return shlex.join(cmd)


def _on_sigterm(signum, frame):
    raise KeyboardInterrupt


class StudyRun:
    """The run's exit status once it stopped (None: it finished), and what to close."""

    def __init__(self) -> None:
        self.status: int | None = None
        self.closers: list = []


@contextlib.contextmanager
def study_run(command: str, resume: str, saved_in: Path | str, carry_on: str, *,
              of_total: bool = True) -> Iterator[StudyRun]:
    """Run the block with SIGTERM as Ctrl-C; a stopped study says so in one line.

    ``carry_on`` is the words before the resume command ("complete the sweep with").
    """
    run = StudyRun()
    old = signal.signal(signal.SIGTERM, _on_sigterm)
    try:
        yield run
    except StudyInterrupted as err:
        saved = f"{err.saved} of {err.total}" if of_total else f"{err.saved}"
        print(f"rammer-mj {command}: interrupted; {saved} trials are saved in {saved_in}; "
              f"{carry_on}: {resume}", file=sys.stderr)
        run.status = 130
    except SweepError as err:
        print(f"rammer-mj {command}: {err} ({resume})", file=sys.stderr)
        run.status = 1
    finally:
        signal.signal(signal.SIGTERM, old)
        for c in run.closers:
            if c is not None:
                c.close()
