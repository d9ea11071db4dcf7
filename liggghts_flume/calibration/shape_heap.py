"""The heap-test calibration on shape (issue 26): the clumps' angularity that makes the heap
stand at Table 5's 26.2 deg at the paper's friction 0.38 without a rolling stand-in.

The paper's PFC3D clumps stood at 26 deg on friction 0.38 alone: their shape did the work.  Here
one shape parameter of the faceted stones (rocks/shapes.StoneShape: ``irregularity``, the
amplitude of their bumps and hollows, by default; or ``vertices``, fewer hull points for more
angular stones, swept in log) is swept at friction 0.38 and rolling friction 0; the crossing of
the sweep's monotone fit with 26.2 deg is rounded (whole vertices, irregularity to 0.001) and
checked with 16 heaps, refined by secant steps.  If no swept angularity stands at 26.2 deg, the rolling friction
is calibrated on top at the most angular shape, at most ``max_rolling_friction`` (0.1), and
the shortfall of shape alone is written down.  The result goes to ``[clumps.heap]`` of the
calibration file, with the shape itself (``stone_shape``: the preset "faceted-v1" reads it).
"""

from __future__ import annotations

import dataclasses
import math
from datetime import date
from pathlib import Path

import numpy as np
import pandas as pd

from ..calibrated import calibrated_contact, read_calibrated, rel
from ..errors import NotBracketed
from ..experiments.heap import HeapTest
from ..rocks.shapes import shape_dict
from ..runner import liggghts_version
from .drop import begin
from .fits import crossing, monotone, secant
from .heap import write_heap_file
from .plans import PAPER_FRICTION, SHAPE_PARAMETERS, ShapeHeapPlan
from .pool import heap_point, run_parallel

METHOD = ("postproc/repose.py: line from the heap's top to its toe on the ring envelope of the "
          "ray-cast surface about the hopper's inner corner, 0-90 deg")


def _sem(a) -> float:
    a = np.asarray(a, float)
    a = a[np.isfinite(a)]
    return float(a.std(ddof=1) / math.sqrt(len(a))) if len(a) > 1 else math.nan


def calibrate_shape_heap(plan: ShapeHeapPlan | None = None, *, store_root: Path | str = "runs",
                         workers: int | None = None, out_dir: Path | str | None = None,
                         path: Path | str | None = None) -> dict:
    """Sweep the angularity, find and check the shape that gives 26.2 deg (see the module
    docstring); write ``[clumps.heap]`` and the sweep table ``heap_shape_sweep.csv``."""
    plan, out_dir, t0 = begin(plan or ShapeHeapPlan, path, out_dir)
    store_root = str(store_root)
    target = plan.target_deg
    c = calibrated_contact("clumps", path, parts=("drop",))
    if plan.timestep_safety is not None:
        c = dataclasses.replace(c, timestep_safety=plan.timestep_safety)
    base = HeapTest(shape="clumps", base_contact=c, n_stones=plan.n_stones,
                    spheres_per_clump=plan.spheres_per_clump, friction=plan.friction,
                    rolling_friction=plan.rolling_friction, stone_shape=plan.base_shape)
    frames = []

    par = plan.parameter
    increasing, (lo, hi), digits = SHAPE_PARAMETERS[par]
    fwd = math.log if par == "vertices" else (lambda v: float(v))
    back = ((lambda x: int(round(math.exp(x)))) if par == "vertices"
            else (lambda x: round(float(x), digits)))

    def test_at(v, rolling: float, seed: int) -> HeapTest:
        return base.replace(stone_shape=plan.base_shape.replace(**{par: v}),
                            rolling_friction=float(rolling), seed=int(seed))

    def run(jobs, desc, stage):
        tests = [test_at(*j) for j in jobs]
        rows = run_parallel(heap_point, [(t, store_root) for t in tests], workers=workers,
                            desc=desc)
        for r, t in zip(rows, tests):
            r.update(stage=stage, **{par: getattr(t.stone_shape, par)})
        frames.append(pd.DataFrame(rows))
        return pd.concat(frames, ignore_index=True)

    # 1. the shape sweep at the plan's rolling friction (0)
    table = run([(v, plan.rolling_friction, s) for v in plan.values for s in plan.seeds],
                f"heap {par} sweep", "shape sweep")
    sw = table[table["stage"] == "shape sweep"].groupby(par)["repose_deg"].agg(
        ["mean", "count"])
    pts = [(fwd(v), float(r["mean"]), float(r["count"])) for v, r in sw.iterrows()
           if r["count"] > 0]
    xs, ys, ws = zip(*pts)
    x = crossing(xs, ys, target, increasing=increasing, weights=ws)
    var, rolling = par, plan.rolling_friction
    shortfall = math.nan
    rpts = []
    if math.isfinite(x):
        v_star = back(x)
    else:
        # shape alone does not reach the target: the value whose fit stands highest, with
        # rolling friction on top (at most the bound)
        fit = monotone(ys, increasing=increasing, weights=ws)
        best = int(np.argmax(fit))
        v_star = back(xs[best])
        shortfall = float(target - fit[best])
        if shortfall > 0:
            var = "rolling_friction"
            table = run([(v_star, r, s) for r in plan.rolling_frictions
                         for s in plan.rolling_seeds],
                        "heap rolling sweep", "rolling sweep")
            rs = table[table["stage"] == "rolling sweep"].groupby("rolling_friction")[
                "repose_deg"].agg(["mean", "count"])
            rpts = [(plan.rolling_friction, float(fit[best]), float(sum(ws)))] + [
                (float(r), float(m["mean"]), float(m["count"])) for r, m in rs.iterrows()]
            rxs, rys, rws = zip(*rpts)
            rx = crossing(rxs, rys, target, increasing=True, weights=rws)
            rolling = float(rx) if math.isfinite(rx) else plan.max_rolling_friction

    # 2. check with verify_seeds heaps; secant steps on the chosen variable
    points = list(zip(xs, ys, ws))
    checks = []
    for it in range(plan.max_refinements + 1):
        stage = f"check {it + 1}"
        table = run([(v_star, rolling, s) for s in plan.verify_seeds], f"heap check {it + 1}",
                    stage)
        rows = table[table["stage"] == stage]
        mean = float(rows["repose_deg"].mean())
        checks.append({"stage": stage, par: v_star, "rolling_friction": rolling,
                       "mean": mean, "n": int(rows["repose_deg"].notna().sum())})
        if abs(mean - target) <= plan.tolerance_deg or it == plan.max_refinements:
            break
        try:
            if var == par:
                points.append((fwd(v_star), mean, float(checks[-1]["n"])))
                nxt = back(secant(points, target, increasing=increasing, lo=fwd(lo),
                                  hi=fwd(hi)))
                if nxt == v_star:
                    break
                v_star = nxt
            else:
                rpts.append((rolling, mean, float(checks[-1]["n"])))
                nxt = secant(rpts, target, increasing=True, lo=0.0, hi=plan.max_rolling_friction)
                if abs(nxt - rolling) < 1e-4:
                    break
                rolling = nxt
        except NotBracketed:
            break
    final = checks[-1]
    rows = table[table["stage"] == final["stage"]]
    table.drop(columns=["cached"]).to_csv(out_dir / "heap_shape_sweep.csv", index=False)

    shape = plan.base_shape.replace(**{par: final[par]})
    ang = rows["repose_deg"].to_numpy(dtype=float)
    ok = ang[np.isfinite(ang)]
    today = date.today().isoformat()
    version = liggghts_version()
    sec = {
        "friction": plan.friction,
        "rolling_friction": float(final["rolling_friction"]),
        "calibrated": f"stone_shape.{par}" if var == par else "rolling_friction",
        "bracketed": bool(math.isfinite(x)) or var == "rolling_friction",
        "stone_shape": shape_dict(shape),
        "simulated_repose_deg": float(ok.mean()),
        "simulated_repose_sd_deg": float(ok.std(ddof=1)) if len(ok) > 1 else math.nan,
        "simulated_repose_sem_deg": _sem(ok),
        "simulated_repose_n": int(len(ok)),
        "within_tolerance": bool(abs(ok.mean() - target) <= plan.tolerance_deg),
        "tolerance_deg": plan.tolerance_deg,
        "heaps_deg": [round(float(a), 3) for a in ang],
        "simulated_flank_deg": float(np.nanmean(rows["flank_deg"].to_numpy(dtype=float))),
        "seeds": [int(v) for v in rows["seed"]],
        "n_stones": int(rows["n_stones"].dropna().iloc[0]),
        "paper_friction": PAPER_FRICTION,
        "restitution": float(rows["restitution_input"].dropna().iloc[0]),
        "timestep_safety": plan.timestep_safety,
        "sweep": [[back(p[0]), float(p[1]), float(p[2])] for p in sorted(pts)],
        "sweep_columns": [par, "mean_repose_deg", "heaps"],
        "checks": [[c[par], c["rolling_friction"], c["mean"], float(c["n"])] for c in checks],
        "checks_columns": [par, "rolling_friction", "mean_repose_deg", "heaps"],
        "all_at_rest": bool(rows["at_rest"].all()),
        "failed_heaps": int(rows["failed"].notna().sum()) if "failed" in rows else 0,
        "failed_sweep_heaps": int(table["failed"].notna().sum()) if "failed" in table else 0,
        "max_creep_m": float(rows["creep_m"].max()),
        "method": METHOD,
        "run_dirs": [rel(p) for p in rows["run_dir"] if p],
        "liggghts_version": version, "date": today,
    }
    if var == "rolling_friction":
        sec["shape_shortfall_deg"] = shortfall
        sec["note"] = (f"shape alone ({par} {min(plan.values)}-{max(plan.values)}, "
                       f"rolling friction {plan.rolling_friction:g}) stands {shortfall:.2f} deg "
                       f"below {target:g} deg at its most angular; the rolling friction is "
                       f"calibrated on top, at most {plan.max_rolling_friction:g}")
    else:
        sec["note"] = (f"shape alone: rolling friction {plan.rolling_friction:g} at the "
                       f"paper's friction {plan.friction:g}; the stones' {par} is calibrated")
    data = dict(read_calibrated(path))
    data.setdefault("clumps", {})["heap"] = sec
    toml_path, wall = write_heap_file(data, path, table, version, today, t0)
    return {"shapes": {"clumps": sec}, "wallclock_s": wall, "runs": int(len(table)),
            "computed": int((~table["cached"]).sum()), "toml": str(toml_path),
            "checks": checks, "table": str(out_dir / "heap_shape_sweep.csv")}
