"""Running a campaign: one task function, two executors, resumable by construction.

``run_task(scenario, store_root)`` runs (or reuses) one flume run and returns its runs.csv
row.  Both executors call exactly this function:

* :class:`LocalPool`: a process pool on this machine, one LIGGGHTS per worker (default: one
  worker per core; ``mpirun`` gives multisphere runs no speed-up, side-by-side runs do);
* :class:`DaskExecutor`: a ``distributed`` scheduler at an address (``dask-scheduler``,
  ``distributed.LocalCluster``, or dask-jobqueue's SLURMCluster/PBSCluster).  Each worker
  thread runs one LIGGGHTS, so start workers with ``--nthreads`` = cores.  The run store must
  be a path that the workers and this process share (the same absolute path on every
  machine: tasks carry this process's resolved path; docs/many-machines.md).

Resumability is the run store's: a run directory is named by the hash of its parameters,
written as ``.tmp-*`` and renamed only when LIGGGHTS finished and its checks passed.  A killed
campaign loses at most the runs in flight; re-running it reuses every finished run.  The rows
so far are rewritten (atomically) to runs.in-progress.csv after every finished run; runs.csv,
summary.csv and metrics.json at the end, when the in-progress file goes (a runs.csv that is
there is a finished table).
"""

from __future__ import annotations

import math
import os
import time
from concurrent.futures import as_completed
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Callable, Iterator, Sequence

import pandas as pd

from ..experiments.flume import run_key
from ..experiments.retry import (RETRY_TIMESTEP_SAFETY, finished_run, retry_scenario,  # noqa: F401
                                 run_or_retry, run_path)
from ..errors import CampaignFailed, FlumeInputError, Interrupted, StonesLost, check_int  # noqa: F401
from ..pool import LocalPool, Outcome  # noqa: F401  (the one local pool: pool.py)
from ..runstore import RunStore, start_stamp_utc
from ..scenario import Scenario
from .grid import scenario_keys, spread_settle_groups
from .results import finish_in_progress, runs_table, write_in_progress, write_results


def failure_record(key: dict, err: BaseException) -> dict:
    """A failed run for metrics.json: its keys, the error, LIGGGHTS' error line, its directory
    (kept under runs/.tmp-* for inspection; never taken for a finished run)."""
    first_line = (str(err).splitlines() or [""])[0]
    run_dir = getattr(err, "run_dir", None)
    return {**key, "error": f"{type(err).__name__}: {first_line}",
            "liggghts_error_line": getattr(err, "error_line", None),
            "run_dir": str(run_dir) if run_dir else None}




def flume_run_key(scenario: Scenario) -> dict:
    """The run store key of ``run_flume(scenario)``."""
    return run_key(scenario)


POSTPROCESS_KEY = "_postprocess_s"      # a timed task's seconds for its row (not in runs.csv)


def run_task(scenario: Scenario, store_root: str | RunStore, profile=None, pad=None,
             timed: bool = False) -> dict:
    """Run (or reuse, or retry finer: :func:`run_or_retry`) one flume run; return its
    runs.csv row.  The one task of every executor.  ``store_root``: a path, or a RunStore
    (which carries ``verify``).  ``timed``: the row also carries ``POSTPROCESS_KEY``, the
    seconds spent reading and sensing the run."""
    from .results import run_row

    store = store_root if isinstance(store_root, RunStore) else RunStore(store_root)
    path = run_or_retry(scenario, store, profile)
    start = time.monotonic()
    row = run_row(path, pad)
    return dict(row, **{POSTPROCESS_KEY: time.monotonic() - start}) if timed else row


class DaskExecutor:
    """Tasks on a ``distributed`` cluster; ``address`` of its scheduler, or a Client."""

    def __init__(self, address, probe_timeout_s: float = 5.0):
        from distributed import Client

        if not isinstance(address, Client):
            check_scheduler(address, probe_timeout_s)
        self.address = address

    def __repr__(self):
        return f"DaskExecutor({self.address!r})"

    def _client(self):
        from distributed import Client

        if isinstance(self.address, Client):
            return self.address, False
        return Client(self.address, timeout=60), True

    @property
    def workers(self) -> int:
        client, own = self._client()
        try:
            return max(1, sum(client.nthreads().values()))
        finally:
            if own:
                client.close()

    def map_unordered(self, fn: Callable, calls: Sequence[tuple]) -> Iterator[Outcome]:
        from distributed import as_completed as dask_completed

        if not calls:
            return
        client, own = self._client()
        try:
            futures = {}
            for i, args in enumerate(calls):
                f = client.submit(fn, *args, pure=False, key=f"flume-campaign-{i}-{time.time_ns()}")
                futures[f] = i
            for f in dask_completed(list(futures)):
                i = futures.pop(f)
                outcome = (i, None, f.exception()) if f.status == "error" else (i, f.result(), None)
                # forget the result on the cluster once we hold it: a worker that dies later
                # would otherwise make the scheduler run the finished task again elsewhere
                # ("lose already computed task(s), which will be recomputed"; measured with
                # `dask worker` processes: a reuse from the store, but a wasted task)
                f.release()
                yield outcome
        except BaseException:
            # an interrupt: the queued runs do not start (a run already in a worker thread
            # finishes there: distributed cannot stop a thread)
            client.cancel(list(futures), force=True)
            raise
        finally:
            if own:
                client.close()


def check_scheduler(address, timeout_s: float = 5.0, name: str = "scheduler") -> str:
    """``address`` if it is a well-formed scheduler address that accepts a connection within
    ``timeout_s`` (Client's own wait is 60 s, then a long chained OSError)."""
    import socket
    from urllib.parse import urlsplit

    allowed = "a scheduler address such as tcp://host:8786"
    if not isinstance(address, str) or not address:
        raise FlumeInputError(name, address, allowed)
    parts = urlsplit(address if "://" in address else f"tcp://{address}")
    try:
        host, port = parts.hostname, parts.port
    except ValueError:
        host = port = None
    if parts.scheme not in ("tcp", "tls") or not host or port is None or parts.path not in ("", "/"):
        raise FlumeInputError(name, address, allowed)
    try:
        socket.create_connection((host, port), timeout=timeout_s).close()
    except OSError as err:
        raise FlumeInputError(name, address, f"a scheduler that accepts connections; "
                              f"{host}:{port} did not within {timeout_s:g} s "
                              f"({err.strerror or type(err).__name__}): is dask-scheduler "
                              "running there?") from None
    return address


def write_timing(out: Path, runs: pd.DataFrame, *, started_utc: str, workers: int,
                 setup_s: float, runs_s: float, results_s: float, n_computed: int,
                 postprocess_s: float) -> Path:
    """timing.json: where this campaign's wall-clock went.  The serial parts (finding the
    finished runs before the first task; tables and figures after the last) in seconds; the
    workers' seconds split into settling, release (LIGGGHTS of the runs computed now),
    post-processing (each task's runs.csv row) and idle (workers x the runs phase, minus the
    rest).  Reused runs cost only their post-processing."""
    from ..atomic import write_json

    new = runs[runs["created_utc"] >= started_utc]
    settle = float(new["settle_wallclock_s"].fillna(0.0).sum())
    liggghts = float(new["wallclock_s"].sum())
    post = float(postprocess_s)
    busy = liggghts + post
    timing = {
        "started_utc": started_utc, "workers": workers, "runs": int(len(runs)),
        "computed": int(n_computed), "settled_states_made": int((new["settle_wallclock_s"] > 0).sum()),
        "wallclock_s": round(setup_s + runs_s + results_s, 3),
        "serial_s": {"setup": round(setup_s, 3), "results": round(results_s, 3)},
        "runs_phase_s": round(runs_s, 3),
        "worker_s": {"settling": round(settle, 3), "release": round(liggghts - settle, 3),
                     "postprocess": round(post, 3),
                     "idle": round(max(0.0, workers * runs_s - busy), 3)},
    }
    return write_json(timing, Path(out) / "timing.json", indent=1)


@dataclass
class CampaignResult:
    runs: pd.DataFrame
    paths: dict[str, Path]
    n_reused: int                       # finished before this campaign started
    n_computed: int
    wallclock_s: float
    failures: list = field(default_factory=list)


def _fmt_time(seconds: float) -> str:
    if not math.isfinite(seconds):
        return "?"
    m, s = divmod(int(round(seconds)), 60)
    h, m = divmod(m, 60)
    return f"{h}:{m:02d}:{s:02d}"


def _display_path(path: str) -> str:
    try:
        return os.path.relpath(path)
    except ValueError:
        return path


def run_campaign(scenarios: Sequence[Scenario], *, out: Path | str = "results/campaign",
                 store: RunStore | Path | str = "runs", executor=None, profile=None,
                 progress: bool = True, grid_name: str = "", pad=None,
                 extra_metrics: dict | None = None) -> CampaignResult:
    """Run every Scenario (reusing finished runs); write runs.csv, summary.csv, metrics.json.

    Raises :class:`CampaignFailed` after writing the results of the runs that succeeded if
    any run failed.
    """
    if not scenarios:
        raise FlumeInputError("scenarios", [], "at least one Scenario")
    out = Path(out)
    store = store if isinstance(store, RunStore) else RunStore(store)
    store_root = str(Path(store.root).resolve())
    executor = executor or LocalPool()
    scenarios = [scenarios[i] for i in spread_settle_groups(scenarios)]
    keys = [scenario_keys(s) for s in scenarios]
    if len({tuple(k.values()) for k in keys}) != len(keys):
        raise FlumeInputError("scenarios", "...", "distinct (cluster, angle, offset, shape, seed)")
    start = time.monotonic()
    already = sum(finished_run(s, store) is not None for s in scenarios)
    started_utc = start_stamp_utc()    # a run made before it is reused, after it computed
    workers = executor.workers

    bar = None
    if progress:
        from ..progress import progress_bar

        bar = progress_bar(len(scenarios), f"campaign ({already} finished before)", "runs",
                           "{desc}: {n}/{total} runs |{bar}| [{elapsed}{postfix}]",
                           fmt_n=lambda v: f"{v:.0f}")
    rows, failures, n_computed, postprocess_s = [], [], 0, 0.0
    calls = [(s, RunStore(store_root, verify=store.verify), profile, pad, True)
             for s in scenarios]
    setup_s = time.monotonic() - start
    outcomes = executor.map_unordered(run_task, calls)
    try:
        for i, row, err in outcomes:
            if err is not None:
                if not isinstance(err, Exception):
                    raise err
                failures.append((keys[i], err))
            else:
                postprocess_s += row.pop(POSTPROCESS_KEY, 0.0)
                row = dict(row, run_dir=_display_path(row["run_dir"]))
                rows.append(row)
                n_computed += row["created_utc"] >= started_utc
                write_in_progress(runs_table(rows), out)
            if bar is not None:
                done = len(rows) + len(failures)
                timed = [r["wallclock_s"] for r in rows if r["created_utc"] >= started_utc]
                if timed:            # runs computed now, not reused ones (their time is old)
                    mean_s = sum(timed) / len(timed)
                    left = (len(scenarios) - done) * mean_s / min(workers, len(scenarios))
                    bar.set_postfix_str(f", ~{_fmt_time(left)} left at {mean_s:.0f} s/run "
                                        f"on {workers} worker(s)", refresh=False)
                bar.update(1)
    except Interrupted as err:
        # what finished is in runs.in-progress.csv and the store; the caller says how to resume
        err.finished, err.total = len(rows), len(scenarios)
        raise
    finally:
        close = getattr(outcomes, "close", None)
        if close is not None:
            close()                   # stops the pool now, not when the traceback is freed
        if bar is not None:
            bar.close()
    runs_end = time.monotonic()
    runs = runs_table(rows)
    failed = [failure_record(k, e) for k, e in failures]
    paths = (write_results(runs, out, grid_name=grid_name, failed=failed, extra=extra_metrics)
             if rows else {})
    finish_in_progress(out)
    end = time.monotonic()
    if rows:
        paths["timing"] = write_timing(out, runs, started_utc=started_utc, workers=workers,
                                       setup_s=setup_s, runs_s=runs_end - start - setup_s,
                                       results_s=end - runs_end, n_computed=n_computed,
                                       postprocess_s=postprocess_s)
    result = CampaignResult(runs, paths, n_reused=len(rows) - n_computed, n_computed=n_computed,
                            wallclock_s=end - start, failures=failures)
    if failures:
        raise CampaignFailed(failures, out)
    return result
