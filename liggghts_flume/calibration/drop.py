"""The drop-test calibration (Table 4): the damping input that gives the measured COR."""

from __future__ import annotations

import dataclasses
import math
import os
import time
from datetime import date
from pathlib import Path

import pandas as pd

from postproc.calibration_figures import plot_drop_sweep

from .. import __version__
from ..calibrated import (CALIBRATED_PATH, calibrated_contact, calibration_model, read_calibrated, rel,
                          resolve_stone_shape, stone_shape_preset, write_calibrated)
from ..rocks.shapes import StoneShape, shape_dict
from ..constants import MAX_DAMPING_RATIO
from ..contact import damping_ratio_from_cor
from ..errors import FlumeInputError
from ..experiments.drop import DROP_HEIGHT_M, TABLE_4
from ..runner import liggghts_version
from .fits import crossing, interp, secant
from .plans import (PAPER_DAMPING_RATIO, TARGET_COR, TARGET_COR_SD, TARGET_REPOSE_DEG,
                    TARGET_REPOSE_SD_DEG, DropPlan)
from .pool import drop_point, run_parallel

RESULTS_DIR = Path("results") / "calibration"      # below the working directory


def check_plan_model(plan, path) -> None:
    m = calibration_model(path)
    if plan.spheres_per_clump != m["spheres_per_clump"]:
        raise FlumeInputError("spheres_per_clump", plan.spheres_per_clump,
                              f"{m['spheres_per_clump']}, the resolution of "
                              f"{path or CALIBRATED_PATH} ([model])")


def begin(plan, path, out_dir) -> tuple:
    """The start of a calibration: the plan (a plan class: its default at the file's clump
    resolution), checked against the file's model; the output folder made; the start time."""
    if isinstance(plan, type):
        plan = plan(spheres_per_clump=calibration_model(path)["spheres_per_clump"])
    check_plan_model(plan, path)
    out_dir = Path(out_dir) if out_dir is not None else RESULTS_DIR
    out_dir.mkdir(parents=True, exist_ok=True)
    return plan, out_dir, time.monotonic()


def calibrate_drop(plan: DropPlan | None = None, *, store_root: Path | str = "runs",
                   workers: int | None = None, out_dir: Path | str | None = None,
                   path: Path | str | None = None) -> dict:
    """Sweep, find and check the damping input giving COR 0.30 in no-tension mode (both shapes);
    write the ``[shape.drop]`` sections of the file, the CSV tables and the Fig. 10 analog.

    Returns a summary: per shape the calibrated input, the achieved COR and the comparisons.
    """
    plan, out_dir, t0 = begin(plan or DropPlan, path, out_dir)
    store_root = str(store_root)
    if "clumps" in plan.shapes:
        plan = dataclasses.replace(plan, stone_shape=clumps_stone_shape(plan.stone_shape, path))
    # the stones drop with the heap test's friction and rolling friction where they exist (the
    # rolling friction changes a clump's rebound: 0.298 -> 0.322 at 0.64), so that the two
    # calibrations agree once drop -> heap -> drop has run (make calibrate)
    base = {s: calibrated_contact(s, path, parts=("heap",)) for s in plan.shapes}
    tests = plan.tests(base)
    first = {s: next(t for t in tests if t.shape == s) for s in plan.shapes}
    sweep = pd.DataFrame(run_parallel(drop_point, [(t, store_root) for t in tests],
                                      workers=workers, desc="drop sweep"))
    sweep["stage"] = "sweep"

    def curve(shape, no_tension):
        c = sweep[(sweep["shape"] == shape) & (sweep["no_tension"] == no_tension)]
        return list(zip(c["damping_ratio"], c["cor"]))

    # the no-tension input reproducing the target: interpolate, run, refine (secant steps)
    points = {s: curve(s, True) for s in plan.shapes}
    beta = {s: secant(points[s], plan.target_cor, increasing=False, lo=0.0, hi=MAX_DAMPING_RATIO)
            for s in plan.shapes}
    verify_rows, done = [], {}
    for it in range(plan.max_refinements + 1):
        todo = [s for s in plan.shapes if s not in done]
        if not todo:
            break
        jobs = [(first[s].replace(damping_ratio=beta[s], no_tension=True), store_root)
                for s in todo]
        for s, row in zip(todo, run_parallel(drop_point, jobs, workers=workers,
                                             desc=f"drop check {it + 1}")):
            row["stage"] = f"check {it + 1}"
            verify_rows.append(row)
            points[s].append((row["damping_ratio"], row["cor"]))
            if abs(row["cor"] - plan.target_cor) <= plan.tolerance or it == plan.max_refinements:
                done[s] = row
            else:
                beta[s] = secant(points[s], plan.target_cor, increasing=False, lo=0.0,
                                  hi=MAX_DAMPING_RATIO)
    verify = pd.DataFrame(verify_rows)
    table = pd.concat([sweep, verify], ignore_index=True)
    table.drop(columns=["cached"]).to_csv(out_dir / "drop_sweep.csv", index=False)

    data = dict(read_calibrated(path))
    today = date.today().isoformat()
    version = liggghts_version()
    summary = {}
    for s in plan.shapes:
        row = done[s]
        tension_beta = crossing(*zip(*curve(s, False)), plan.target_cor, increasing=False) \
            if plan.modes.count(False) else math.nan
        no_t = sorted(curve(s, True))
        cor_at_paper = interp(no_t, PAPER_DAMPING_RATIO)
        sec = {
            "restitution": row["restitution_input"],
            "damping_ratio": row["damping_ratio"],
            "no_tension": True,
            "simulated_cor": row["cor"], "simulated_cor_sd": row["cor_sd"],
            "simulated_cor_n": int(row["n_drops"]),
            "simulated_cor_velocity": row["cor_velocity"],
            "simulated_cor_velocity_sd": row["cor_velocity_sd"],
            "within_tolerance": bool(abs(row["cor"] - plan.target_cor) <= plan.tolerance),
            "tolerance": plan.tolerance,
            "damping_ratio_tension_mode": tension_beta,
            "eq19_damping_ratio": damping_ratio_from_cor(plan.target_cor),
            "paper_damping_ratio": PAPER_DAMPING_RATIO,
            "simulated_cor_at_paper_damping_ratio": cor_at_paper,
            "friction": base[s].friction, "rolling_friction": base[s].rolling_friction,
            "contact_from": base[s].source,
            "drop_height_m": DROP_HEIGHT_M, "n_orientations": plan.n_orientations,
            "ensemble": f"{int(row['n_drops'])} drops: {plan.n_orientations} random "
                        f"orientations x 12 templates of C1 (seed 1, as the flume)",
            "cor_definition": "sqrt((z_apex - z_contact) / H_i) of the centre of mass (Eq. 20)",
            "sweep_damping_ratios": list(plan.damping_ratios),
            "check_runs": int((verify["shape"] == s).sum()),
            "run_dir": rel(row["run_dir"]),
            "timestep_s": row["timestep_s"],
            "liggghts_version": version, "date": today,
        }
        if s == "clumps" and plan.stone_shape != StoneShape.rounded_v1():
            sec["stone_shape"] = shape_dict(plan.stone_shape)
        data.setdefault(s, {})["drop"] = sec
        summary[s] = sec
    wall = time.monotonic() - t0
    data["targets"] = {**data.get("targets", {}), **targets(TABLE_4)}
    data["meta"] = {**data.get("meta", {}), **meta(version), "drop_date": today,
                    "drop_wallclock_s": round(wall, 1),
                    "drop_runs": int(len(table)),
                    "drop_runs_computed": int((~table["cached"]).sum())}
    toml_path = write_calibrated(data, path)

    fig = plot_drop_sweep(table, summary, out_dir / "drop_cor_vs_damping.png",
                          target=(plan.target_cor, TARGET_COR_SD))
    return {"shapes": summary, "wallclock_s": wall, "runs": int(len(table)),
            "computed": int((~table["cached"]).sum()), "toml": str(toml_path),
            "figure": str(fig), "table": str(out_dir / "drop_sweep.csv")}


def clumps_stone_shape(given, path) -> StoneShape:
    """The stone shape a calibration of the file ``path`` runs its clumps with: ``given``, else
    the file's [model] stone_shape preset (rounded-v1 where it names none); a calibrated preset
    whose heap calibration has not run yet (a new file) starts from the faceted StoneShape()
    default, which the heap calibration then replaces."""
    if given is not None:
        return resolve_stone_shape(given)
    name = calibration_model(path).get("stone_shape", "rounded-v1")
    try:
        return stone_shape_preset(name)
    except FlumeInputError:
        return StoneShape()


def targets(table4: dict | None = None, table5: dict | None = None) -> dict:
    out = {}
    if table4 is not None:
        out.update(cor=TARGET_COR, cor_sd=TARGET_COR_SD, cor_source=table4["source"],
                   drop_height_m=1.0,
                   drop_height_note="inferred from Table 4: printed CORs = sqrt(h/H) for H in "
                                    "[0.971, 1.028] m, least squares 0.9986 m")
    if table5 is not None:
        out.update(repose_deg=TARGET_REPOSE_DEG, repose_sd_deg=TARGET_REPOSE_SD_DEG,
                   repose_source=table5["source"])
    return out


def meta(version: str) -> dict:
    return {"liggghts_version": version, "liggghts_flume_version": __version__,
            "cpu_count": os.cpu_count() or 0}


