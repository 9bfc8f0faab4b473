"""Every batch of trials an inspection runs goes through :func:`evaluate`.

The fit's residuals (one trial per run), its Jacobian (one per run and
parameter) and the verdict's draws (one per elevation and draw) are batches
of independent trials.  ``evaluate(fn, items)`` runs ``fn(item)`` for each
item in a process pool (or any ``concurrent.futures`` executor, e.g. a Dask
client's) and returns the results in order; ``fn`` computes in the worker
whatever it can (a residual vector, a few summary figures), so that only
small arrays travel back.

This is the one place to re-point when the project's shared executor layer
(``rammer_mj.studies``, issue 10) lands.
"""

from __future__ import annotations

import contextlib
import os
import signal
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import Executor
from typing import Any

__all__ = ["evaluate", "pool", "default_workers"]


def default_workers() -> int:
    try:
        return len(os.sched_getaffinity(0)) or 1
    except (AttributeError, OSError):  # pragma: no cover - not Linux
        return os.cpu_count() or 1


def _worker_init() -> None:
    # the parent handles Ctrl-C and ends the pool; a worker must not die mid-trial on it
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    try:  # a parent killed outright: Linux sends the worker SIGTERM (no orphans)
        import ctypes

        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):  # pragma: no cover - not Linux
        pass


@contextlib.contextmanager
def pool(workers: int | None = None, executor: Executor | Any | None = None
         ) -> Iterator[Executor | None]:
    """The executor for a whole inspection: the given one, a process pool, or None (in-process).

    ``executor`` may be a ``concurrent.futures.Executor`` or a ``distributed.Client``.
    """
    if executor is not None:
        if not isinstance(executor, Executor) and hasattr(executor, "get_executor"):
            executor = executor.get_executor()
        yield executor
        return
    workers = default_workers() if workers is None else workers
    if workers <= 1:
        yield None
        return
    from concurrent.futures import ProcessPoolExecutor

    ex = ProcessPoolExecutor(max_workers=workers, initializer=_worker_init)
    try:
        yield ex
    except BaseException:
        procs = list((getattr(ex, "_processes", None) or {}).values())
        ex.shutdown(wait=False, cancel_futures=True)
        for p in procs:
            with contextlib.suppress(Exception):
                p.terminate()
        raise
    else:
        ex.shutdown(wait=True)


def evaluate(fn: Callable[[Any], Any], items: Sequence[Any], executor: Executor | None = None,
             workers: int | None = None) -> list[Any]:
    """``[fn(item) for item in items]``, in parallel on ``executor`` (None: in this process).

    Without an executor but with ``workers > 1`` a pool is made for this call only
    (use :func:`pool` to keep one over many calls).
    """
    items = list(items)
    if executor is None:
        if workers is not None and workers > 1 and len(items) > 1:
            with pool(min(workers, len(items))) as ex:
                return evaluate(fn, items, ex)
        return [fn(item) for item in items]
    futures = [executor.submit(fn, item) for item in items]
    try:
        return [f.result() for f in futures]
    except BaseException:
        for f in futures:
            f.cancel()
        raise
