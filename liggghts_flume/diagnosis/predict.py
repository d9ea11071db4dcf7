"""Runs and observations: what the model predicts for each measured cell.

An *observation* is the sensed peak force (N) of one finished run on the wall pad and on the
landing pad before the wall (``base_pad_wall``), for a given pad model: its expected peak over
the frame phase (``postproc.pad_response.PadSignal.expected_peak``), the reading the features
table holds for every pad model of its grid, so that data planted here and the criticism's
predictions are the same reading of a run.  Runs come from
the run store (a finished run is reused, never recomputed); missing ones run in a process
pool, one LIGGGHTS per worker, with a progress bar.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Sequence

from ..progress import counter

from ..campaign.execute import LocalPool
from ..experiments.retry import run_or_retry
from ..errors import SolverFailed
from ..runstore import RunStore
from ..scenario import Scenario
from postproc.run_files import RunFiles

from .causes import SensorSettings
from .features import LOCATION_PAD  # the pads of a measured location: one table


def observe(run_dir: Path | str, sensors: Sequence[SensorSettings]) -> list[dict]:
    """Sensed peaks of one run for each sensor model: [{"wall": N, "base": N or nan}, ...]."""
    from postproc.run import FlumeRunResult

    result = FlumeRunResult(run_dir)
    out = []
    for s in sensors:
        row = {}
        for loc, pad in LOCATION_PAD.items():
            if pad not in result.pads:
                row[loc] = math.nan
                continue
            row[loc] = float(result.expected_peak(pad, s.sensor(loc)))
        out.append(row)
    return out


def _task(scenario: Scenario, store_root: str, sensors: tuple[SensorSettings, ...]) -> dict:
    """Worker: run (or reuse) one flume run and observe it under each sensor model; a run
    that loses a stone is retried at a finer step, as in the campaign."""
    path = run_or_retry(scenario, RunStore(store_root))
    manifest = RunFiles(path).read_manifest()
    if manifest.get("n_stones_lost", 0):
        raise SolverFailed(f"{manifest['n_stones_lost']} stones lost", path)
    return {"run_dir": str(path), "observations": observe(path, sensors),
            "wallclock_s": manifest.get("wallclock_s")}


def run_and_observe(jobs: list[tuple[Scenario, tuple[SensorSettings, ...]]], *,
                    store_root: str = "runs", workers: int | None = None,
                    desc: str = "diagnosis runs", failures: list | None = None) -> list[dict]:
    """``_task`` for every (scenario, sensor models) job, in order.  A failed run raises after
    the other jobs have finished (their runs are kept in the store) -- unless ``failures`` is
    a list: then its entry is None and ``(index, exception)`` is appended there."""
    workers = workers or max(1, os.cpu_count() or 1)
    results: list[dict | None] = [None] * len(jobs)
    errors = []
    calls = [(sc, store_root, tuple(sens)) for sc, sens in jobs]
    with counter(len(calls), desc) as bar:
        for i, res, err in LocalPool(workers).map_unordered(_task, calls):
            if err is not None:
                errors.append((i, err))
            results[i] = res
            bar.update(1)
    if errors and failures is None:
        i, err = errors[0]
        raise err
    if failures is not None:
        failures.extend(errors)
    return results
