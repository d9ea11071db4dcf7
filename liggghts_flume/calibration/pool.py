"""The process pool of the calibration sweeps and its two workers (one drop run, one heap
run -> a row of the sweep table)."""

from __future__ import annotations

import math
import os
from concurrent.futures import as_completed
from datetime import datetime, timezone

from ..errors import NotMeasurable, SolverFailed, check_int
from ..experiments.drop import run_drop
from ..experiments.heap import measure_heap, run_heap
from ..interrupts import call_in_worker, spawn_pool, stop_pool
from ..progress import progress_bar
from ..runstore import RunStore


def default_workers() -> int:
    return max(1, os.cpu_count() or 1)


def run_parallel(fn, items: list, *, workers: int | None = None, desc: str = "runs") -> list:
    """``[fn(item) for item in items]`` in a process pool (spawned workers), with a progress
    bar; results in the order of ``items``.  A failing item raises here (the others finish)."""
    workers = check_int("workers", workers if workers is not None else default_workers(), 1, 256)
    results = [None] * len(items)
    bar = progress_bar(len(items), desc, "runs", "{l_bar}{bar}{r_bar}", fmt_n=lambda v: f"{v:.0f}")
    try:
        if workers == 1 or len(items) <= 1:
            for i, item in enumerate(items):
                results[i] = fn(item)
                bar.update()
            return results
        # interrupts.spawn_pool/stop_pool: on SIGINT/SIGTERM the workers stop their LIGGGHTS
        pool = spawn_pool(min(workers, len(items)))
        try:
            futures = {pool.submit(call_in_worker, fn, item): i for i, item in enumerate(items)}
            errors = []
            for fut in as_completed(futures):
                err = fut.exception()               # re-raised below, after the others
                if err is None:
                    results[futures[fut]] = fut.result()
                else:
                    errors.append(err)
                bar.update()
        except BaseException:
            stop_pool(pool)
            raise
        pool.shutdown(wait=True)
        if errors:
            raise errors[0]
        return results
    finally:
        bar.close()


def _utc_now() -> str:
    """Now, in the manifests' format (a run created before it was asked for was cached)."""
    return datetime.now(timezone.utc).isoformat(timespec="seconds")


def drop_point(job) -> dict:
    """Worker: one drop run (from the store or run now) -> its row of the sweep table."""
    test, store_root = job
    t0 = _utc_now()
    rec = run_drop(test, store=RunStore(store_root))
    r = rec.manifest["rebound"]
    return {"shape": test.shape, "no_tension": test.no_tension, "mode": test.mode,
            "damping_ratio": test.damping_ratio, "restitution_input": test.cor_input,
            "eq19_cor": test.cor_input, "cor": r["cor_mean"], "cor_sd": r["cor_sd"],
            "n_drops": r["n_drops"], "cor_velocity": r["cor_velocity_mean"],
            "cor_velocity_sd": r["cor_velocity_sd"],
            "rebounded_fraction": r["rebounded_fraction"],
            "h_impact_m": r["h_impact_mean_m"], "timestep_s": rec.manifest["timestep_s"],
            "run_wallclock_s": rec.manifest["wallclock_s"],
            "cached": rec.manifest["created_utc"] <= t0, "run_dir": str(rec.path)}


def heap_point(job) -> dict:
    """Worker: one heap run -> its row of the sweep table."""
    test, store_root = job
    t0 = _utc_now()
    try:
        rec = run_heap(test, store=RunStore(store_root))
    except SolverFailed as err:
        # one heap that LIGGGHTS cannot finish (a sphere ejected from the domain) is a failed
        # point of the table, not the end of the calibration; it is counted in the file
        return {"shape": test.shape, "friction": test.friction,
                "rolling_friction": test.rolling_friction, "seed": test.seed,
                "repose_deg": math.nan, "at_rest": False, "cached": False, "run_dir": "",
                "failed": (err.error_line or str(err))[:300]}
    m = rec.manifest
    try:        # measured again from the final spheres: the method may be newer than the run
        r = measure_heap(rec.path, toe_height_m=m["median_d_eq_m"]).to_dict()
    except NotMeasurable as err:    # a heap that has no angle (no heap, no flank): NaN, said;
        r = {"angle_deg": math.nan, "error": str(err)}     # an unreadable dump raises
    return {"shape": test.shape, "friction": test.friction,
            "rolling_friction": test.rolling_friction, "seed": test.seed,
            "n_stones": m["n_stones_expected"], "repose_deg": r["angle_deg"],
            "flank_deg": r.get("flank_angle_deg", math.nan),
            "sector_sd_deg": r.get("sector_sd_deg", math.nan),
            "crest_height_m": r.get("crest_height_m", math.nan),
            "toe_distance_m": r.get("toe_distance_m", math.nan),
            "collapsed": bool(r.get("collapsed", False)), "at_rest": m["at_rest"],
            "creep_m": m.get("creep_m", math.nan), "end_time_s": m["end_time_s"],
            "restitution_input": m["contact_derived"]["restitution_input"],
            "timestep_s": m["timestep_s"], "run_wallclock_s": m["wallclock_s"],
            "cached": m["created_utc"] <= t0, "run_dir": str(rec.path)}


