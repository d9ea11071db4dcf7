"""Screening the surfaces before running them in full: a two-level fractional design.

Every surface's friction, restitution and stiffness (``diagnosis/causes/surfaces.py``: 24
factors) at the two ends of its *plausible* range (the cause's ``plausible``), on a
resolution-III two-level design: the first half of SALib's fractional factorial (a Sylvester
Hadamard matrix of 32 runs without its constant column; its 7 columns beyond the 24 factors are dummies, whose "effects"
measure the noise of an effect: seed-to-seed chaos of the runs).  Each design point runs the
configurations asked for (by default C1's 12: 3 angles x 4 offsets, spheres, seed 1), read by
the baseline pad.  A factor's main effect on a cell is the mean log sensed peak at its high
level minus that at its low level; its standard error is the RMS of the dummies' effects on
that cell (pooled over the cells for the summary).  Runs reuse the store, so a stopped
screening resumes.

``screen(...)`` -> runs.csv (one row a run: design point, levels, cell, log peaks),
effects.csv (factor x cell, in log and in SE), summary.csv (per factor: RMS effect over the
cells in SE, the largest cell) and a figure.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd

from ..campaign.grid import ANGLES_DEG, OFFSETS_M, cell_scenario
from ..contact import SURFACES
from ..errors import FlumeInputError
from ..scenario import Scenario
from .causes import get_cause
from .plausible import plausible

PROPERTIES = ("friction", "restitution", "stiffness")
DESIGN_RUNS = 32


def factors() -> list[dict]:
    """The 24 factors: name, the ContactModel field, the low and high level."""
    out = []
    for srf in SURFACES:
        for prop in PROPERTIES:
            name = f"{srf}_{prop}"
            p = plausible(name)
            c = get_cause(name)
            lo, hi = max(p.lo, c.lo), min(p.hi, c.hi)
            out.append({"factor": name, "lo": lo, "hi": hi})
    return out


def design(n_factors: int) -> np.ndarray:
    """(DESIGN_RUNS, columns) in {0, 1}: SALib's two-level fractional factorial without its
    fold-over (resolution III: main effects clear of each other, aliased with two-factor
    interactions); columns beyond ``n_factors`` are dummies."""
    from SALib.sample import ff

    problem = {"num_vars": n_factors, "names": [f"x{i}" for i in range(n_factors)],
               "bounds": [[0.0, 1.0]] * n_factors}
    if n_factors > DESIGN_RUNS - 1:
        raise FlumeInputError("factors", n_factors, f"at most {DESIGN_RUNS - 1} factors")
    x = ff.sample(problem)
    # the non-folded half; its first column is the Hadamard matrix's constant one (no
    # contrast), so the factors and dummies take the other 31, which are balanced and
    # orthogonal
    half = x[: x.shape[0] // 2, 1:]
    return half


def scenarios(cluster: str = "C1", shape: str = "spheres", seed: int = 1
              ) -> tuple[list[Scenario], list[dict]]:
    """Every run of the design, with its point's row (point, levels)."""
    fs = factors()
    x = design(len(fs))
    runs, rows = [], []
    for k, row in enumerate(x):
        changes = {}
        for j, f in enumerate(fs):
            v = f["hi"] if row[j] > 0.5 else f["lo"]
            changes[f["factor"]] = v
        for a in ANGLES_DEG:
            for o in OFFSETS_M:
                sc = cell_scenario(Scenario(), cluster, a, o, shape, seed)
                for name, v in changes.items():
                    sc = get_cause(name).apply_run(sc, v)
                runs.append(sc)
                rows.append({"point": k, "angle_deg": a, "offset_m": o,
                             **{f["factor"]: int(row[j] > 0.5) for j, f in enumerate(fs)},
                             **{f"dummy{j - len(fs)}": int(row[j] > 0.5)
                                for j in range(len(fs), x.shape[1])}})
    return runs, rows


def read_peaks(run_dir) -> dict:
    """log sensed peaks of the wall pad and the landing pad before the wall (baseline pad)."""
    from postproc.run import FlumeRunResult
    from liggghts_flume.scoring import log_force

    from ..models import PadSettings

    r = FlumeRunResult(run_dir)
    pad = PadSettings()
    out = {"wall": float(log_force(np.array([r.expected_peak("wall_pad", pad.sensor("wall"))]))[0])}
    if "base_pad_wall" in r.pads:
        out["base"] = float(log_force(np.array([r.expected_peak("base_pad_wall",
                                                                pad.sensor("base"))]))[0])
    return out


def effects(table: pd.DataFrame) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Main effects (factor x cell, log) with their SE from the dummies; the per-factor
    summary in SE units."""
    cols = [c for c in table.columns if c.endswith(tuple(PROPERTIES)) or c.startswith("dummy")]
    rows = []
    for (a, o, loc), g in table.groupby(["angle_deg", "offset_m", "location"]):
        y = g["logF"].to_numpy()
        for c in cols:
            hi = g[c].to_numpy() == 1
            rows.append({"angle_deg": a, "offset_m": o, "location": loc, "factor": c,
                         "effect_log": float(y[hi].mean() - y[~hi].mean())})
    eff = pd.DataFrame(rows)
    dummies = eff[eff["factor"].str.startswith("dummy")]
    se_cell = dummies.groupby(["angle_deg", "offset_m", "location"])["effect_log"].apply(
        lambda e: float(np.sqrt(np.mean(e ** 2)))).rename("se_log")
    eff = eff.join(se_cell, on=["angle_deg", "offset_m", "location"])
    pooled = float(np.sqrt(np.mean(dummies["effect_log"] ** 2)))
    eff["effect_se"] = eff["effect_log"] / pooled
    summ = (eff.groupby("factor")
            .agg(rms_effect_se=("effect_se", lambda e: float(np.sqrt(np.mean(e ** 2)))),
                 max_abs_effect_se=("effect_se", lambda e: float(np.max(np.abs(e)))),
                 mean_effect_log=("effect_log", "mean"))
            .reset_index().sort_values("rms_effect_se", ascending=False))
    summ["pooled_se_log"] = pooled
    return eff, summ


def screen(out_dir: Path | str, *, cluster: str = "C1", shape: str = "spheres", seed: int = 1,
           store_root: str = "runs", workers: int | None = None) -> pd.DataFrame:
    from .variants import ensure_runs

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    scs, rows = scenarios(cluster, shape, seed)
    results = ensure_runs(scs, store_root=store_root, workers=workers)
    table = []
    failed = []
    for row, (sc, res) in zip(rows, results):
        if isinstance(res, Exception):
            failed.append({"point": row["point"], "run": sc.label, "error": str(res)})
            continue
        for loc, lf in read_peaks(res).items():
            table.append({**row, "location": loc, "logF": lf, "run_dir": str(res)})
    t = pd.DataFrame(table)
    t.to_csv(out / "runs.csv", index=False)
    eff, summ = effects(t)
    eff.to_csv(out / "effects.csv", index=False)
    summ.to_csv(out / "summary.csv", index=False)
    meta = {"cluster": cluster, "shape": shape, "seed": seed, "design_runs": DESIGN_RUNS,
            "factors": factors(), "n_runs": len(scs), "failed": failed,
            "pad": "baseline (integrating 10 ms at 100 Hz)"}
    (out / "screening.json").write_text(json.dumps(meta, indent=1) + "\n")
    _figure(summ, out / "screening.png")
    return summ


def load_sensitivity(out_dir: Path | str, *, cluster: str = "C1", shape: str = "spheres",
                     seed: int = 1, store_root: str = "runs", workers: int | None = None,
                     factor: str = "wall_pad_stiffness",
                     response_times_s=None) -> pd.DataFrame:
    """How the design loads of the wall (``postproc.design_loads``: raw peak, impulse, peaks
    averaged over structural response times) move with one factor of the screening --
    by default the wall pad's stiffness, the contact stiffness at the wall, between 0.001 and
    1 times the stone's modulus -- from the design's own runs (reused from the store: runs
    missing from it are run).  Per configuration: the factor's main effect on the log load
    (high level minus low), its SE from the dummies; ``configuration == "all"``: the mean
    effect over the configurations, as a ratio.  -> out_dir/load_sensitivity.csv and a
    figure."""
    from postproc.design_loads import RESPONSE_TIMES_S, sensitivity_figure, wall_loads
    from postproc.run import FlumeRunResult

    from ..atomic import writing
    from .variants import ensure_runs

    names = [f["factor"] for f in factors()]
    if factor not in names:
        raise FlumeInputError("factor", factor, f"a screening factor ({', '.join(names)})")
    times = RESPONSE_TIMES_S if response_times_s is None else response_times_s
    scs, rows = scenarios(cluster, shape, seed)
    results = ensure_runs(scs, store_root=store_root, workers=workers)
    table = []
    for row, (_, res) in zip(rows, results):
        if isinstance(res, Exception):
            continue
        r = FlumeRunResult(res)
        table.append({**row, **wall_loads(r.forces["t_s"].to_numpy(),
                                          r.normal_force("wall_pad"), times)})
    t = pd.DataFrame(table)
    loads = [c for c in t.columns if c.endswith(("_N", "_Ns"))]
    dummies = [c for c in t.columns if c.startswith("dummy")]

    def effect(y, col):
        hi = col == 1
        return float(y[hi].mean() - y[~hi].mean())

    out = []
    for (a, o), g in t.groupby(["angle_deg", "offset_m"]):
        for k in loads:
            y = np.log(np.maximum(g[k].to_numpy(float), 1e-3))
            se = float(np.sqrt(np.mean([effect(y, g[d].to_numpy()) ** 2 for d in dummies])))
            e = effect(y, g[factor].to_numpy())
            out.append({"configuration": f"{a:g} deg, x = {o:g} m", "angle_deg": a,
                        "offset_m": o, "load": k, "effect_log": e,
                        "ratio_high_over_low": math.exp(e), "se_log": se})
    eff = pd.DataFrame(out)
    allc = (eff.groupby("load", sort=False)
            .agg(effect_log=("effect_log", "mean"),
                 se_log=("se_log", lambda x: float(np.sqrt(np.mean(x ** 2)) / math.sqrt(x.size))))
            .reset_index())
    allc["ratio_high_over_low"] = np.exp(allc["effect_log"])
    allc["configuration"] = "all"
    eff = pd.concat([eff, allc], ignore_index=True)
    eff.insert(0, "factor", factor)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    with writing(out_dir / "load_sensitivity.csv") as tmp:
        eff.to_csv(tmp, index=False)
    lo, hi = next((f["lo"], f["hi"]) for f in factors() if f["factor"] == factor)
    sensitivity_figure(eff, out_dir / "load_sensitivity.png",
                       f"Wall loads against {factor} ({lo:g} -> {hi:g})\n{cluster} {shape}, "
                       f"{len(t)} runs of the surface screening, main effect per "
                       "configuration", lo=lo, hi=hi)
    return eff


def _figure(summ: pd.DataFrame, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    s = summ.sort_values("rms_effect_se")
    fig, ax = plt.subplots(figsize=(7, 0.25 * len(s) + 1.5))
    colors = ["0.6" if f.startswith("dummy") else "C0" for f in s["factor"]]
    ax.barh(s["factor"], s["rms_effect_se"], color=colors)
    ax.axvline(math.sqrt(2.0), color="k", lw=0.8, ls="--")
    ax.set_xlabel("RMS main effect over the cells (standard errors of an effect)")
    ax.set_title("Surface screening: two-level design, dummies in grey")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
