"""The one process pool on this machine: spawned workers, one LIGGGHTS each.

:class:`LocalPool` yields ``(index, result, error)`` as tasks finish (the campaign's and the
diagnosis's executor; ``campaign.execute.DaskExecutor`` is the same interface on a cluster);
:func:`run_parallel` is the ordered, progress-barred form the calibration sweeps use.  On
SIGINT/SIGTERM the workers stop their LIGGGHTS and die with this process (``interrupts``).
"""

from __future__ import annotations

import os
from concurrent.futures import as_completed
from typing import Callable, Iterator, Sequence

from .errors import check_int
from .interrupts import call_in_worker, spawn_pool, stop_pool
from .progress import progress_bar

Outcome = tuple[int, dict | None, BaseException | None]


class LocalPool:
    """A process pool on this machine (spawned workers, one LIGGGHTS each).

    Workers are started with ``spawn`` (no fork of a process holding threads), so a script
    that calls :func:`run_campaign` with it needs the usual ``if __name__ == "__main__":``
    guard; ``flume campaign`` has it.
    """

    def __init__(self, workers: int | None = None):
        self.workers = check_int("workers", workers if workers is not None
                                 else (os.cpu_count() or 1), 1, 1024)

    def __repr__(self):
        return f"LocalPool(workers={self.workers})"

    def map_unordered(self, fn: Callable, calls: Sequence[tuple]) -> Iterator[Outcome]:
        if not calls:
            return
        # interrupts.spawn_pool: workers stop their LIGGGHTS on SIGTERM and die with us
        pool = spawn_pool(min(self.workers, len(calls)))
        try:
            futures = {pool.submit(call_in_worker, fn, *args): i for i, args in enumerate(calls)}
            for f in as_completed(futures):
                err = f.exception()
                yield futures[f], (None if err else f.result()), err
        except BaseException:          # an interrupt, or the caller stopped iterating
            stop_pool(pool)
            raise
        pool.shutdown(wait=True)


def default_workers() -> int:
    return max(1, os.cpu_count() or 1)


def run_parallel(fn, items: list, *, workers: int | None = None, desc: str = "runs") -> list:
    """``[fn(item) for item in items]`` on a :class:`LocalPool` (in this process for one
    worker or one item), with a progress bar; results in the order of ``items``.  A failing
    item raises here, after the others finish."""
    workers = check_int("workers", workers if workers is not None else default_workers(), 1, 256)
    results = [None] * len(items)
    bar = progress_bar(len(items), desc, "runs", "{l_bar}{bar}{r_bar}", fmt_n=lambda v: f"{v:.0f}")
    try:
        if workers == 1 or len(items) <= 1:
            for i, item in enumerate(items):
                results[i] = fn(item)
                bar.update()
            return results
        errors = []
        for i, result, err in LocalPool(workers).map_unordered(fn, [(item,) for item in items]):
            if err is None:
                results[i] = result
            else:
                errors.append(err)                  # re-raised below, after the others
            bar.update()
        if errors:
            raise errors[0]
        return results
    finally:
        bar.close()
