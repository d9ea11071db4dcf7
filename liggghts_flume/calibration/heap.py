"""The heap-test calibration (Table 5): the friction (else the rolling friction) that gives
the measured angle of repose."""

from __future__ import annotations

import dataclasses
import math
import time
from datetime import date
from pathlib import Path

import numpy as np
import pandas as pd

from postproc.calibration_figures import plot_heap_profile, plot_heap_sweep

from ..calibrated import (calibrated_contact, model_changes,
                          read_calibrated, rel, write_calibrated)
from ..contact import ContactModel
from ..errors import NotBracketed
from ..experiments.drop import DropTest
from ..experiments.heap import TABLE_5, HeapTest
from ..runner import liggghts_version
from .drop import begin, meta, targets
from .fits import crossing, secant
from .plans import PAPER_FRICTION, TARGET_REPOSE_SD_DEG, HeapPlan
from .pool import drop_point, heap_point, run_parallel

# --- the heap-test calibration ---------------------------------------------------------

def calibrate_heap(plan: HeapPlan | None = None, *, store_root: Path | str = "runs",
                   workers: int | None = None, out_dir: Path | str | None = None,
                   path: Path | str | None = None) -> dict:
    """Sweep, find and check the friction (else the rolling friction at 0.38) giving 26.2 deg
    for each shape, with the damping of the drop calibration in the file; write the
    ``[shape.heap]`` sections, the CSV table and the Fig. 12 analog; check the drop COR again
    with the final friction.  Returns a summary per shape.
    """
    plan, out_dir, t0 = begin(plan or HeapPlan, path, out_dir)
    store_root = str(store_root)
    base = {}
    for s in plan.shapes:
        c = calibrated_contact(s, path, parts=("drop",))
        if plan.timestep_safety is not None:
            c = dataclasses.replace(c, timestep_safety=plan.timestep_safety)
        base[s] = HeapTest(shape=s, base_contact=c, n_stones=plan.n_stones,
                           spheres_per_clump=plan.spheres_per_clump)
    frames = []

    def run(tests, desc, stages):
        rows = run_parallel(heap_point, [(t, store_root) for t in tests], workers=workers,
                            desc=desc)
        for r, st in zip(rows, stages):
            r["stage"] = st
        frames.append(pd.DataFrame(rows))
        return pd.concat(frames, ignore_index=True)

    table = run(*_sweep_tests(plan, base))
    choice = {s: _choose(table, s, plan) for s in plan.shapes}
    table, checks = _check(plan, base, choice, run, table)
    drop_rows = _drop_at_final_friction(plan, path, table, checks, store_root, workers)
    table.drop(columns=["cached"]).to_csv(out_dir / "heap_sweep.csv", index=False)

    today = date.today().isoformat()
    version = liggghts_version()
    data = dict(read_calibrated(path))
    results = {}
    for s, ch in checks.items():
        rows = table[(table["shape"] == s) & (table["stage"] == ch["stage"])]
        sec = _heap_section(plan, rows, table[table["shape"] == s], choice[s], version, today)
        if s in drop_rows:
            sec["simulated_cor_at_this_friction"] = drop_rows[s]["cor"]
            sec["simulated_cor_at_this_friction_sd"] = drop_rows[s]["cor_sd"]
        data.setdefault(s, {})["heap"] = sec
        results[s] = sec
    toml_path, wall = write_heap_file(data, path, table, version, today, t0)
    figures = _heap_figures(plan, table, results, out_dir)
    return {"shapes": results, "wallclock_s": wall, "runs": int(len(table)),
            "computed": int((~table["cached"]).sum()), "toml": str(toml_path),
            "figures": figures, "table": str(out_dir / "heap_sweep.csv"),
            "drop_at_final_friction": {s: r["cor"] for s, r in drop_rows.items()}}


def write_heap_file(data: dict, path, table: pd.DataFrame, version: str, today: str,
                    t0: float) -> tuple[Path, float]:
    """Write ``data`` (the file's sections with the new heap ones) with Table 5's targets and
    the heap calibration's meta; (the file, the calibration's wall-clock seconds)."""
    wall = time.monotonic() - t0
    data["targets"] = {**data.get("targets", {}), **targets(None, TABLE_5)}
    data["meta"] = {**data.get("meta", {}), **meta(version), "heap_date": today,
                    "heap_wallclock_s": round(wall, 1), "heap_runs": int(len(table)),
                    "heap_runs_computed": int((~table["cached"]).sum())}
    return write_calibrated(data, path), wall


def _sweep_tests(plan: HeapPlan, base: dict) -> tuple[list, str, list]:
    """Step 1: both sweeps for every shape, in one batch: (tests, description, stages)."""
    tests, stages = [], []
    for s in plan.shapes:
        seeds = plan.seeds if s == "clumps" else plan.sphere_seeds
        for mu in plan.frictions:
            for sd in seeds:
                tests.append(base[s].replace(friction=mu, seed=sd))
                stages.append("friction sweep")
        for r in plan.rolling_frictions:
            for sd in plan.seeds:
                tests.append(base[s].replace(friction=plan.rolling_at_friction,
                                             rolling_friction=r, seed=sd))
                stages.append("rolling sweep")
    return tests, "heap sweeps", stages


def _means(table: pd.DataFrame, shape: str, stage: str, var: str) -> list[tuple]:
    """(value, mean angle, heaps) of each point of one sweep; a point whose heaps all failed:
    none."""
    c = table[(table["shape"] == shape) & (table["stage"] == stage)]
    g = c.groupby(var)["repose_deg"].agg(["mean", "count"])
    return [(float(x), float(r["mean"]), float(r["count"])) for x, r in g.iterrows()
            if r["count"] > 0]


def _choose(table: pd.DataFrame, s: str, plan: HeapPlan) -> dict:
    """Step 2: what to calibrate: the friction if its sweep brackets the target, else the
    rolling friction at the paper's friction; else the closest sweep point (flagged)."""
    target = plan.target_deg
    pts_f = _means(table, s, "friction sweep", "friction")
    pts_r = _means(table, s, "rolling sweep", "rolling_friction")

    def cross(pts):
        if not pts:
            return math.nan
        xs, ys, ws = zip(*pts)
        return crossing(xs, ys, target, increasing=True, weights=ws)

    for var, pts in (("friction", pts_f), ("rolling_friction", pts_r)):
        x = cross(pts)
        if math.isfinite(x):
            return {"var": var, "x": x, "points": pts, "bracketed": True}
    best = min(pts_r + pts_f, key=lambda p: abs(p[1] - target))
    var = "rolling_friction" if best in pts_r else "friction"
    return {"var": var, "x": best[0], "points": pts_r if var != "friction" else pts_f,
            "bracketed": False}


def _test_for(plan: HeapPlan, base: dict, s: str, var: str, x: float) -> HeapTest:
    t = base[s]
    if var == "friction":
        return t.replace(friction=x)
    return t.replace(friction=plan.rolling_at_friction, rolling_friction=x)


def _check(plan: HeapPlan, base: dict, choice: dict, run, table: pd.DataFrame):
    """Step 3: heaps at the chosen values; a secant step where their mean misses the target.
    Returns the table with the checks and {shape: the last check's stage, mean, n}."""
    target = plan.target_deg
    checks, pending = {}, list(plan.shapes)
    for it in range(plan.max_refinements + 1):
        if it > 0:
            again = []
            for s in pending:
                ch = choice[s]
                if abs(checks[s]["mean"] - target) <= plan.tolerance_deg or not ch["bracketed"]:
                    continue
                ch["points"] = ch["points"] + [(ch["x"], checks[s]["mean"], checks[s]["n"])]
                lo, hi = ((0.0, 1.0) if ch["var"] == "rolling_friction"
                          else (0.5 * min(plan.frictions), 1.5 * max(plan.frictions)))
                try:
                    ch["x"] = secant(ch["points"], target, increasing=True, lo=lo, hi=hi)
                except NotBracketed:    # the check fell outside the monotone fit: keep it
                    continue
                again.append(s)
            pending = again
        if not pending:
            break
        stage = f"check {it + 1}"
        tests, stages = [], []
        for s in pending:
            for sd in plan.verify_seeds:
                tests.append(_test_for(plan, base, s, choice[s]["var"], choice[s]["x"])
                             .replace(seed=sd))
                stages.append(stage)
        table = run(tests, f"heap check {it + 1}", stages)
        for s in pending:
            rows = table[(table["shape"] == s) & (table["stage"] == stage)]
            checks[s] = {"stage": stage, "mean": float(rows["repose_deg"].mean()),
                         "n": float(rows["repose_deg"].notna().sum())}
    return table, checks


def _drop_at_final_friction(plan: HeapPlan, path, table: pd.DataFrame, checks: dict,
                            store_root: str, workers) -> dict:
    """Step 4: the drop COR again with the final friction (the drop calibration used Table
    6's 0.38): {shape: the drop's row}."""
    cal = read_calibrated(path)
    drop_jobs = []
    for s in checks:
        d = cal.get(s, {}).get("drop")
        if d is None:
            continue
        rows = table[(table["shape"] == s) & (table["stage"] == checks[s]["stage"])]
        drop_jobs.append((s, DropTest(
            shape=s, damping_ratio=float(d["damping_ratio"]), no_tension=True,
            n_orientations=int(d.get("n_orientations", 10)),
            spheres_per_clump=plan.spheres_per_clump,
            base_contact=ContactModel(friction=float(rows["friction"].iloc[0]),
                                      rolling_friction=float(rows["rolling_friction"].iloc[0]),
                                      **model_changes(path)))))
    if not drop_jobs:
        return {}
    got = run_parallel(drop_point, [(dt, store_root) for _, dt in drop_jobs],
                       workers=workers, desc="drop at the final friction")
    return {s: r for (s, _), r in zip(drop_jobs, got)}


def _heap_section(plan: HeapPlan, rows: pd.DataFrame, shape_rows: pd.DataFrame, c: dict,
                  version: str, today: str) -> dict:
    """The ``[shape.heap]`` section of one shape from its final check's heaps (``rows``),
    all its heaps (``shape_rows``) and what was calibrated (``c``)."""
    target = plan.target_deg
    ang = rows["repose_deg"].to_numpy(dtype=float)
    flank = rows["flank_deg"].to_numpy(dtype=float)
    sec = {
        "friction": float(rows["friction"].iloc[0]),
        "rolling_friction": float(rows["rolling_friction"].iloc[0]),
        "calibrated": c["var"],
        "bracketed": c["bracketed"],
        "simulated_repose_deg": float(ang.mean()),
        "simulated_repose_sd_deg": float(ang.std(ddof=1)) if len(ang) > 1 else math.nan,
        "simulated_repose_sem_deg": float(ang.std(ddof=1) / math.sqrt(len(ang)))
        if len(ang) > 1 else math.nan,
        "simulated_repose_n": int(len(ang)),
        "within_tolerance": bool(abs(ang.mean() - target) <= plan.tolerance_deg),
        "tolerance_deg": plan.tolerance_deg,
        "heaps_deg": [round(float(a), 3) for a in ang],
        "simulated_flank_deg": float(np.nanmean(flank)),
        "seeds": [int(v) for v in rows["seed"]],
        "n_stones": int(rows["n_stones"].iloc[0]),
        "paper_friction": PAPER_FRICTION,
        "restitution": float(rows["restitution_input"].iloc[0]),
        "timestep_safety": plan.timestep_safety,
        "sweep": [[float(v) for v in p] for p in sorted(c["points"])],
        "sweep_columns": [c["var"], "mean_repose_deg", "heaps"],
        "all_at_rest": bool(rows["at_rest"].all()),
        "failed_heaps": int(rows["failed"].notna().sum()) if "failed" in rows else 0,
        "failed_sweep_heaps": int(shape_rows["failed"].notna().sum())
        if "failed" in shape_rows else 0,
        "max_creep_m": float(rows["creep_m"].max()),
        "method": "postproc/repose.py: line from the heap's top to its toe on the ring "
                  "envelope of the ray-cast surface about the hopper's inner corner, 0-90 deg",
        "run_dirs": [rel(p) for p in rows["run_dir"] if p],
        "liggghts_version": version, "date": today,
    }
    if c["var"] == "rolling_friction":
        sec["note"] = (f"friction alone (swept {min(plan.frictions):g}-"
                       f"{max(plan.frictions):g}, no rolling friction) does not raise the "
                       f"heap to {target:g} deg: the rolling friction (epsd2) is calibrated "
                       f"at the paper's friction {plan.rolling_at_friction:g}")
    if not c["bracketed"]:
        sec["note"] = (f"no swept value reaches {target:g} deg: the closest sweep point is "
                       "used and the calibration misses the target")
    return sec


def _heap_figures(plan: HeapPlan, table: pd.DataFrame, results: dict, out_dir: Path) -> list:
    """The sweep figure (the paper's Fig. 12 analog) and one heap's profile a shape."""
    fig = plot_heap_sweep(table, results, out_dir / "heap_repose_vs_friction.png",
                          target=(plan.target_deg, TARGET_REPOSE_SD_DEG),
                          paper_friction=PAPER_FRICTION,
                          rolling_at_friction=plan.rolling_at_friction)
    profiles = []
    for s, sec in results.items():
        run_dir = Path(sec["run_dirs"][0])       # relative to the working directory (rel)
        title = (f"{s}: friction {sec['friction']:.3g}"
                 + (f", rolling friction {sec['rolling_friction']:.3g}"
                    if sec["rolling_friction"] else "") + f" (seed {sec['seeds'][0]})")
        profiles.append(str(plot_heap_profile(run_dir, out_dir / f"heap_profile_{s}.png",
                                              title=title)))
    return [str(fig), *profiles]
