"""The two workers of the calibration sweeps (one drop run, one heap run -> a row of the
sweep table), run by the project's one pool (``liggghts_flume.pool.run_parallel``)."""

from __future__ import annotations

import math
from datetime import datetime, timezone

from ..errors import NotMeasurable, SolverFailed, StonesLost
from ..experiments.drop import run_drop
from ..experiments.heap import measure_heap, run_heap
from ..experiments.retry import retry_contact
from ..pool import default_workers, run_parallel  # noqa: F401  (re-exported)
from ..runstore import RunStore


def _utc_now() -> str:
    """Now, in the manifests' format (a run created before it was asked for was cached)."""
    return datetime.now(timezone.utc).isoformat(timespec="seconds")


def drop_point(job) -> dict:
    """Worker: one drop run (from the store or run now) -> its row of the sweep table."""
    test, store_root = job
    t0 = _utc_now()
    store = RunStore(store_root)
    try:
        rec = run_drop(test, store=store)
    except StonesLost:
        # the flume's one lost-stone retry (experiments/retry.py), for a drop: measured
        # 2026-12-21, 24-sphere clumps at damping ratio 0.685 blew up at 10 steps per damped
        # contact (vmax 36 m/s after impact: the damped contact lasts 1.37x longer, so the
        # step grows, while a heavily damped contact needs a shorter one to stay stable)
        finer = retry_contact(test.base_contact)
        if finer is None:
            raise
        test = test.replace(base_contact=finer)
        rec = run_drop(test, store=store)
    r = rec.manifest["rebound"]
    return {"shape": test.shape, "no_tension": test.no_tension, "mode": test.mode,
            "damping_ratio": test.damping_ratio, "restitution_input": test.cor_input,
            "eq19_cor": test.cor_input, "cor": r["cor_mean"], "cor_sd": r["cor_sd"],
            "n_drops": r["n_drops"], "cor_velocity": r["cor_velocity_mean"],
            "cor_velocity_sd": r["cor_velocity_sd"],
            "rebounded_fraction": r["rebounded_fraction"],
            "h_impact_m": r["h_impact_mean_m"], "timestep_s": rec.manifest["timestep_s"],
            "timestep_safety": test.base_contact.timestep_safety,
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


