"""Where trials run: this process, a pool of worker processes, or any executor (Dask).

:class:`Pool` is the one executor layer of every study (sweep, compare, and
the fits and optimisations that evaluate many trials).  It calls a
module-level function on many argument tuples and hands each result back, in
the parent process, as it finishes::

    with Pool(workers=2) as pool:                 # or Pool(executor=client.get_executor())
        pool.run(run_row, [(base, t) for t in trials], on_result)   # as they finish
        values = pool.map(objective, designs)     # in order: scipy's workers=pool.map

Without an executor and with ``workers > 1`` it owns a process pool (kept for
the ``with`` block, so an optimiser's generations share one); with one worker
the calls run in this process.  A ``distributed.Client`` is used through its
``get_executor()``.

What can go wrong between the parent and a worker is not a trial's failure
(that is the row's ``error``): a dead worker process stops the run
(:class:`SweepError`, the finished rows are kept); a call the executor loses
(a Dask worker gone, a cancelled future) is reported after the others have
finished (:class:`TrialsLost`), so ``--resume`` runs it again.  On an
interrupt the pool's processes are ended at once.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import CancelledError, Executor, as_completed
from typing import Any

from .trial import default_workers, one_line, worker_init

__all__ = ["Pool", "SweepError", "TrialsLost"]


class SweepError(RuntimeError):
    """The study could not go on (not a trial's failure, which is a row)."""


class TrialsLost(SweepError):
    """Some calls did not come back from the executor; the others did."""

    def __init__(self, lost: Sequence[int], reason: str):
        self.lost = list(lost)
        super().__init__(f"{len(self.lost)} trials did not run ({reason}); the finished rows "
                         "are kept: run again with --resume")


def _stop_pool(ex) -> None:
    """Cancel what has not started and end the pool's processes now."""
    procs = list((getattr(ex, "_processes", None) or {}).values())
    ex.shutdown(wait=False, cancel_futures=True)
    for p in procs:
        try:
            p.terminate()
        except Exception:  # noqa: BLE001 - already gone
            pass
    for p in procs:
        p.join(timeout=5)


class Pool:
    """Runs calls in this process, an own process pool, or a given executor (see module doc)."""

    def __init__(self, executor=None, workers: int | None = None):
        workers = default_workers() if workers is None else workers
        if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
            from ..config import ConfigError

            raise ConfigError(f"--workers {workers}: use a whole number ≥ 1")
        if executor is not None and not isinstance(executor, Executor) \
                and hasattr(executor, "get_executor"):
            executor = executor.get_executor()  # a distributed.Client
        self.executor = executor
        self.workers = workers
        self._own = None          # the process pool this object started
        self._entered = False

    # -- the pool's life ---------------------------------------------------------------
    def __enter__(self) -> Pool:
        self._entered = True
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        self._entered = False
        self.close(now=exc_type is not None)

    def close(self, now: bool = False) -> None:
        if self._own is not None:
            if now:
                _stop_pool(self._own)
            else:
                self._own.shutdown(wait=True)
            self._own = None

    def parallel(self, n: int) -> bool:
        """Whether ``n`` calls would leave this process."""
        return self.executor is not None or (self.workers > 1 and n > 1)

    def describe(self, n: int) -> str:
        """Where ``n`` calls run, in words."""
        if self.executor is not None:
            return type(self.executor).__name__
        k = min(self.workers, max(n, 1))
        return f"{k} worker" + ("s" if k > 1 else "")

    def _executor(self, n: int) -> Executor:
        if self.executor is not None:
            return self.executor
        if self._own is None:
            from concurrent.futures import ProcessPoolExecutor

            size = self.workers if self._entered else min(self.workers, n)
            self._own = ProcessPoolExecutor(max_workers=size, initializer=worker_init)
        return self._own

    # -- running -----------------------------------------------------------------------
    def run(self, fn: Callable[..., Any], calls: Sequence[tuple],
            on_result: Callable[[int, Any], None]) -> None:
        """``fn(*calls[k])`` for every k; ``on_result(k, result)`` here as each finishes."""
        if not self.parallel(len(calls)):
            for k, args in enumerate(calls):
                on_result(k, fn(*args))
            return
        ex = self._executor(len(calls))
        futures = {}
        lost: list[int] = []
        reason = ""
        try:
            for k, args in enumerate(calls):
                futures[ex.submit(fn, *args)] = k
            for fut in as_completed(futures):
                k = futures[fut]
                try:
                    res = fut.result()
                except CancelledError:
                    lost.append(k)
                    reason = reason or "cancelled by the executor"
                    continue
                except Exception as err:
                    if type(err).__name__ == "BrokenProcessPool":
                        raise SweepError(f"a worker process died ({one_line(err)}); the "
                                         "finished rows are kept: run again with --resume") \
                            from None
                    lost.append(k)
                    reason = reason or one_line(err)
                    continue
                on_result(k, res)
            if lost:
                raise TrialsLost(sorted(lost), reason)
        except BaseException:
            for fut in futures:
                fut.cancel()
            if self._own is not None:
                _stop_pool(self._own)
                self._own = None
            raise
        finally:
            if self._own is not None and not self._entered:
                self._own.shutdown(wait=True)
                self._own = None

    def map(self, fn: Callable[[Any], Any], iterable: Iterable[Any]) -> list[Any]:
        """``[fn(x) for x in iterable]``, in parallel, in order (scipy's ``workers=``)."""
        items = list(iterable)
        out: list[Any] = [None] * len(items)

        def keep(k: int, res: Any) -> None:
            out[k] = res

        self.run(fn, [(x,) for x in items], keep)
        return out

    __call__ = map  # scipy.optimize.differential_evolution(workers=pool) calls workers(fn, xs)
