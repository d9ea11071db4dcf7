"""Clean interrupts: SIGINT and SIGTERM stop everything this process started.

* :func:`handle_signals` (the CLI's ``main`` uses it) turns SIGTERM, like SIGINT, into an
  exception (:class:`Interrupted`) in the main thread, so ``finally`` blocks run: a LIGGGHTS
  run is killed with its process group (runner.execute), a pool stops its workers.
* :func:`spawn_pool` makes a process pool whose workers (1) raise :class:`Interrupted` on
  SIGTERM/SIGINT while they run a task, which kills their LIGGGHTS, and then exit; (2) get
  SIGTERM when the process that made them dies (Linux PR_SET_PDEATHSIG), so they never outlive
  it, even if it was killed by SIGKILL.
* :func:`stop_pool` cancels what has not started and stops the workers that run.
"""

from __future__ import annotations

import ctypes
import os
import signal
import sys
import threading
from concurrent.futures import ProcessPoolExecutor
from contextlib import contextmanager
from multiprocessing import get_context

from .errors import Interrupted

EXIT_CODES = {signal.SIGINT: 130, signal.SIGTERM: 143}     # 128 + the signal, as shells do


def _raise(signum, frame):
    raise Interrupted(signum)


@contextmanager
def handle_signals():
    """SIGINT and SIGTERM raise :class:`Interrupted` in the main thread while inside."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = {s: signal.signal(s, _raise) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for s, h in old.items():
            signal.signal(s, h)


# --- pool workers ------------------------------------------------------------------------

_busy = False


def _worker_signal(signum, frame):
    if _busy:
        raise Interrupted(signum)      # inside a task: unwinds through execute's kill_group
    os._exit(128 + signum)             # idle: nothing to clean up


def _worker_init():
    if sys.platform.startswith("linux"):
        try:
            ctypes.CDLL(None, use_errno=True).prctl(1, int(signal.SIGTERM), 0, 0, 0)
        except (OSError, AttributeError):
            pass
        if os.getppid() == 1:          # the parent died before the line above
            os._exit(1)
    signal.signal(signal.SIGTERM, _worker_signal)
    signal.signal(signal.SIGINT, _worker_signal)


def _call(fn, *args):
    """A task in a worker; an interrupt ends the worker once its LIGGGHTS is stopped (the
    result would be of no use: the pool that asked is stopping)."""
    global _busy
    _busy = True
    try:
        return fn(*args)
    except Interrupted as err:
        os._exit(128 + err.signum)
    finally:
        _busy = False


def spawn_pool(workers: int) -> ProcessPoolExecutor:
    """A pool of spawned workers (no fork of a process holding threads) set up as above;
    submit with ``pool.submit(call_in_worker, fn, *args)``."""
    return ProcessPoolExecutor(max_workers=workers, mp_context=get_context("spawn"),
                               initializer=_worker_init)


call_in_worker = _call


def stop_pool(pool: ProcessPoolExecutor, grace_s: float = 20.0) -> None:
    """Cancel the queued tasks, SIGTERM every worker (each stops its LIGGGHTS), SIGKILL those
    still alive after ``grace_s``."""
    # The workers are only reachable through this private attribute (stable since 3.2); the
    # public shutdown() would wait for every running task to finish.
    procs = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for p in procs:
        if p.is_alive():
            p.terminate()
    for p in procs:
        p.join(grace_s)
        if p.is_alive():
            p.kill()
            p.join(5)
