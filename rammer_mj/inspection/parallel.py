"""Every batch of trials an inspection runs goes through :func:`evaluate`, on the studies'
executor layer (:class:`rammer_mj.studies.Pool`), like a sweep's, a comparison's and an
optimisation's trials.

The fit's residuals (one trial per run), its Jacobian (one per run and
parameter) and the verdict's draws (one per elevation and draw) are batches
of independent trials.  ``evaluate(fn, items, pool)`` runs ``fn(item)`` for
each item on the pool (this process, a process pool, or any
``concurrent.futures`` executor such as a Dask client's) and returns the
results in order; ``fn`` computes in the worker whatever it can (a residual
vector, a few summary figures), so that only small arrays travel back.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator, Sequence
from typing import Any

from ..studies.executor import Pool, default_workers

__all__ = ["evaluate", "pool", "default_workers"]


@contextlib.contextmanager
def pool(workers: int | None = None, executor: Any | None = None) -> Iterator[Pool]:
    """One pool for a whole inspection: ``executor`` (an Executor or a ``distributed.Client``),
    else a process pool of ``workers`` (1: this process), kept open over every batch."""
    with Pool(executor, workers) as p:
        yield p


def evaluate(fn: Callable[[Any], Any], items: Sequence[Any], executor: Pool | None = None,
             workers: int | None = None) -> list[Any]:
    """``[fn(item) for item in items]``, in parallel on ``executor`` (a :class:`Pool`), in order.

    Without one, a pool of ``workers`` (default 1: this process) is made for this call.
    """
    items = list(items)
    if executor is None:
        with pool(workers or 1) as p:
            return p.map(fn, items)
    return executor.map(fn, items)
