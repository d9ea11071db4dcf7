"""``diagnose``: what the simulation gets wrong, the cause, and the gain of fixing it.

1. the measured CSV (schema of inputs/measured: cluster, angle_deg, offset_m, location, test,
   force_N) is read and checked against the scenario's configurations;
2. the baseline (the scenario's Scenario: spheres with the calibrated contact) runs at every
   configuration and seed; each cause that needs runs runs at its grid values (one seed);
   causes of the sensor model re-sense the baseline runs -- runs that exist are reused;
3. the discrepancy test, the fits, the held-out ranking and the gain (see ``stats``).
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np
import pandas as pd

from ..errors import ReadError
from . import stats
from .causes import get_cause
from .power import MIN_VISIBLE_SE, cause_power, unseen
from .predict import run_and_observe
from .scenarios import DiagnosisScenario, get_scenario

SIGNIFICANCE = 0.05
# the single-cause diagnosis (round 1) tries these by default; the run-out floor's causes and
# the fuller pad model are fitted jointly by round 2 (``flume criticize``, diagnosis.round2)
ROUND1_CAUSES = ("shape", "rolling_friction", "friction", "restitution", "bed", "sensor_window",
                 "sensor_capacity")


def read_measured(path, scenario: DiagnosisScenario) -> pd.DataFrame:
    """The measured tests, every cell one of the scenario's (ReadError naming the cell)."""
    from postproc.measured import read_impact_forces

    df = read_impact_forces(path)          # None: Tables 2-3
    allowed = set(scenario.cells())
    for (c, a, o, loc), _ in df.groupby(["cluster", "angle_deg", "offset_m", "location"]):
        key = (c, float(a), round(float(o), 4), loc)
        if not any(key[0] == k[0] and math.isclose(key[1], k[1]) and math.isclose(key[2], k[2])
                   and key[3] == k[3] for k in allowed):
            raise ReadError(
                f"{path}: cell (cluster={c}, angle_deg={a:g}, offset_m={o:g}, location={loc}) "
                f"is not a configuration of scenario {scenario.name!r}; allowed cells: "
                + "; ".join(f"{k[0]} {k[1]:g} deg x={k[2]:g} m {k[3]}" for k in sorted(allowed)))
    return df


def _cells_table(measured: pd.DataFrame, scenario: DiagnosisScenario) -> pd.DataFrame:
    m = measured.assign(logF=stats.log_force(measured["force_N"]))
    g = m.groupby(["cluster", "angle_deg", "offset_m", "location"], sort=True)
    t = pd.DataFrame({"y": g["logF"].mean(), "n_tests": g["logF"].size(),
                      "measured_mean_N": g["force_N"].mean(),
                      "measured_sd_N": g["force_N"].std(ddof=1)}).reset_index()
    t["fold"] = t[scenario.fold_by]
    return t


def _config_of(row) -> tuple:
    return (row["cluster"], float(row["angle_deg"]), float(row["offset_m"]))


def plan_runs(sc: DiagnosisScenario, cause_objs, configs, sensor_models) -> tuple[list, list]:
    """The runs a diagnosis needs, as (jobs, keys): every baseline seed of every configuration
    (observed under every sensor model), then each run cause's other values at the variant
    seeds.  keys[i] = (kind, value, configuration, seed), kind "baseline" or a cause name."""
    jobs, keys = [], []
    for cfg in configs:
        for seed in sc.seeds:
            jobs.append((sc.scenario(*cfg, seed), tuple(sensor_models)))
            keys.append(("baseline", None, cfg, seed))
    for c in cause_objs:
        if not c.needs_runs:
            continue
        base_v = c.baseline(sc.base, sc.sensors)
        for v in sc.grid(c):
            if v == base_v:
                continue
            for cfg in configs:
                for seed in sc.variant_seeds:
                    jobs.append((c.apply_run(sc.scenario(*cfg, seed), v), (sc.sensors,)))
                    keys.append((c.name, v, cfg, seed))
    return jobs, keys


def diagnose(measured_path, scenario: str | DiagnosisScenario = "small", *,
             out_dir: Path | str | None = None, causes: list[str] | None = None,
             store_root: str = "runs", workers: int | None = None, figures: bool = True
             ) -> dict:
    """Run the diagnosis; write ``out_dir/report.json`` and ``report.md`` (with figures)."""
    t0 = time.monotonic()
    sc = get_scenario(scenario) if isinstance(scenario, str) else scenario
    names = list(ROUND1_CAUSES) if causes is None else list(causes)
    cause_objs = [get_cause(n) for n in names]
    measured = read_measured(measured_path, sc)
    cells = _cells_table(measured, sc)
    configs = sorted({_config_of(r) for _, r in cells.iterrows()})

    # --- the runs: baseline (every seed, every sensor model) and variants -------------
    sensor_models = [sc.sensors]
    sensor_index = {}
    for c in cause_objs:
        if not c.needs_runs:
            for v in sc.grid(c):
                s = c.apply_sensor(sc.sensors, v)
                if s not in sensor_models:
                    sensor_models.append(s)
                sensor_index[(c.name, v)] = sensor_models.index(s)
    jobs, keys = plan_runs(sc, cause_objs, configs, sensor_models)
    # a variant run that LIGGGHTS cannot finish (a stone thrown out of the domain) removes
    # that value from its cause's grid, and is reported; a failed baseline run is an error
    failures: list = []
    results = run_and_observe(jobs, store_root=store_root, workers=workers, failures=failures)
    t_runs = time.monotonic() - t0
    failed_values, failed_runs = set(), []
    for i, err in failures:
        kind, v, cfg, seed = keys[i]
        if kind == "baseline":
            raise err
        failed_values.add((kind, v))
        failed_runs.append({"cause": kind, "value": v, "configuration": list(cfg), "seed": seed,
                            "error": str(getattr(err, "error_line", None) or err)[:300],
                            "run_dir": str(getattr(err, "run_dir", "") or "")})

    obs = {}          # (kind, value, cfg) -> list of observation dicts over seeds
    run_dirs = {}
    for key, res in zip(keys, results):
        if res is None:
            continue
        kind, v, cfg, seed = key
        obs.setdefault((kind, v, cfg), []).append(res["observations"])
        run_dirs.setdefault((kind, v, cfg), []).append(res["run_dir"])

    def log_obs(kind, v, cfg, loc, sensor_i=0):
        return stats.log_force([o[sensor_i][loc] for o in obs[(kind, v, cfg)]])

    cell_cfg = [(_config_of(r), r["location"]) for _, r in cells.iterrows()]
    base_logs = [log_obs("baseline", None, cfg, loc) for cfg, loc in cell_cfg]
    s2_seed, seed_dof = stats.pooled_variance(base_logs)
    s2_lab, lab_dof = stats.pooled_variance(
        [stats.log_force(g["force_N"]) for _, g in
         measured.groupby(["cluster", "angle_deg", "offset_m", "location"], sort=True)])
    data = stats.Data(cells["y"].to_numpy(float), cells["n_tests"].to_numpy(float), s2_lab,
                      s2_seed, cells["fold"].to_numpy())
    mu0 = np.array([x.mean() for x in base_logs])
    n0 = np.array([x.size for x in base_logs], float)
    baseline = stats.Predictions("baseline", "categorical", ["baseline"], mu0[None, :],
                                 n0[None, :])

    preds = {}
    for c in cause_objs:
        base_v = c.baseline(sc.base, sc.sensors)
        values = [v for v in sc.grid(c) if (c.name, v) not in failed_values]
        mu, n = [], []
        for v in values:
            if c.needs_runs and v != base_v:
                logs = [log_obs(c.name, v, cfg, loc) for cfg, loc in cell_cfg]
            elif c.needs_runs:
                logs = base_logs
            else:
                logs = [log_obs("baseline", None, cfg, loc, sensor_index[(c.name, v)])
                        for cfg, loc in cell_cfg]
            mu.append([x.mean() for x in logs])
            n.append([x.size for x in logs])
        preds[c.name] = stats.Predictions(c.name, c.kind, list(values), mu, n,
                                          getattr(c, "log_scale", False),
                                          values.index(base_v))

    # --- what the scenario can see, before any fit ---------------------------------------
    power = {c.name: cause_power(preds[c.name], data, needs_runs=c.needs_runs)
             for c in cause_objs}

    # --- what is wrong -------------------------------------------------------------------
    disc = stats.discrepancy(data, baseline)
    detected = bool(disc["p_value"] < SIGNIFICANCE)
    res0 = data.y - mu0
    z0 = res0 / np.sqrt(data.var(1.0 / n0))
    cells = cells.assign(sim_baseline_N=np.exp(mu0), log_residual=res0, z=z0,
                         sd_log=np.sqrt(data.var(1.0 / n0)))
    base_heldout_rms = stats.rms(res0)

    # --- name the cause ----------------------------------------------------------------
    chi2_0 = disc["statistic"]
    ranking = []
    for c in cause_objs:
        p = preds[c.name]
        f = stats.fit(data, p, profile=True)
        ho_res, ho_fits = stats.held_out(data, p)
        lrt = max(chi2_0 - f.chi2_min, 0.0)
        ranking.append({
            "cause": c.name, "parameter": c.parameter,
            "estimate": f.estimate if c.kind == "categorical" else float(f.estimate),
            "baseline_value": p.values[p.baseline_index],
            "ci": f.ci, "score": stats.rms(ho_res), "score_name": "held-out log-RMSE",
            "aic": f.chi2_min + 2.0, "chi2": f.chi2_min,
            "lrt_p_value": float(stats.stats.chi2.sf(lrt, 1)),
            "held_out_fits": ho_fits, "needs_runs": c.needs_runs,
            "profile": [[v if isinstance(v, str) else float(v), float(x)] for v, x in f.profile],
        })
    ranking.sort(key=lambda r: (r["score"], r["aic"]))
    top = ranking[0] if ranking else None
    best = None
    if (detected and top is not None and top["score"] < base_heldout_rms
            and top["lrt_p_value"] < SIGNIFICANCE):
        best = top["cause"]

    gain = None
    if top is not None:
        p = preds[top["cause"]]
        ci = stats.bootstrap_gain(data, baseline, p)
        gain = {"metric": "held-out log-RMSE (natural log of force)", "cause": top["cause"],
                "before": base_heldout_rms, "after": top["score"], "ci": ci,
                "held_out": f"folds by {sc.fold_by}"}

    report = {
        "scenario": sc.name,
        "measured": "Tables 2-3 (inputs/measured)" if measured_path is None else str(measured_path), "n_cells": int(data.y.size),
        "discrepancy_detected": detected, "statistic": disc["statistic"],
        "statistic_name": "chi2 of the baseline's standardized log residuals",
        "dof": disc["dof"], "p_value": disc["p_value"], "significance": SIGNIFICANCE,
        "noise_model": {"s_lab_log": math.sqrt(s2_lab), "s_lab_dof": lab_dof,
                        "s_seed_log": math.sqrt(s2_seed), "s_seed_dof": seed_dof,
                        "baseline_seeds": list(sc.seeds), "variant_seeds": list(sc.variant_seeds)},
        "baseline_aic": chi2_0, "baseline_heldout_rmse": base_heldout_rms,
        "pattern": pattern(cells),
        "power": power, "power_bar_se": MIN_VISIBLE_SE, "cannot_see": unseen(power),
        "ranking": [{k: v for k, v in r.items() if k != "profile"} for r in ranking],
        "best_cause": best, "gain": gain,
        "causes": [c.describe() for c in cause_objs],
        "runs": len(jobs), "failed_runs": failed_runs,
        "wallclock_s": round(time.monotonic() - t0, 1),
        "runs_wallclock_s": round(t_runs, 1),
    }
    if best is not None:
        report["evidence"] = evidence(best, top["estimate"], sc, run_dirs)
    if out_dir is not None:
        from postproc.diagnosis_report import write_report

        write_report(report, cells, preds, ranking, Path(out_dir), figures=figures)
    return report


def pattern(cells: pd.DataFrame) -> dict:
    """How the baseline's residuals (log measured - log simulated) depend on each key."""
    out = {}
    for key in ("angle_deg", "offset_m", "cluster", "location"):
        g = cells.groupby(key)["log_residual"].mean()
        out[key] = {str(k): float(v) for k, v in g.items()}
    from scipy.stats import spearmanr

    if len(cells) > 2:
        rho, p = spearmanr(cells["y"], cells["log_residual"])
        out["magnitude"] = {"spearman_rho": float(rho), "p_value": float(p)}
    worst = cells.loc[cells["z"].abs().idxmax()]
    out["largest"] = {"cell": f"{worst['cluster']} {worst['angle_deg']:g} deg "
                              f"x={worst['offset_m']:g} m {worst['location']}",
                      "z": float(worst["z"]), "log_residual": float(worst["log_residual"])}
    out["words"] = describe_pattern(cells)
    return out


def describe_pattern(cells: pd.DataFrame) -> str:
    """One sentence per key where the mean residual changes by more than 0.2 (x1.22)."""
    parts = []
    overall = cells["log_residual"].mean()
    parts.append(f"overall the simulation is {'below' if overall > 0 else 'above'} the "
                 f"measurement by a factor {math.exp(abs(overall)):.2f} (geometric mean)")
    for key, unit in (("angle_deg", " deg"), ("offset_m", " m"), ("location", ""),
                      ("cluster", "")):
        g = cells.groupby(key)["log_residual"].mean()
        if len(g) > 1 and g.max() - g.min() > 0.2:
            desc = ", ".join(f"{k:g}{unit}: x{math.exp(-v):.2f}" if not isinstance(k, str)
                             else f"{k}: x{math.exp(-v):.2f}" for k, v in g.items())
            parts.append(f"simulated/measured by {key.replace('_deg', '').replace('_m', '')} "
                         f"({desc})")
    return "; ".join(parts) + "."


def evidence(cause: str, estimate, sc: DiagnosisScenario, run_dirs: dict) -> dict:
    """Mechanism evidence for the winning cause from the runs that exist."""
    c = get_cause(cause)
    out = {"cause": cause}
    if c.needs_runs:
        from postproc.run import FlumeRunResult
        from postproc.travel_modes import run_travel_modes

        grid = [v for v in sc.grid(c)
                if v != c.baseline(sc.base, sc.sensors)]
        if c.kind == "continuous":
            near = min(grid, key=lambda v: abs(float(v) - float(estimate)))
        else:
            near = estimate
        rows = []
        for (kind, v, cfg), dirs in run_dirs.items():
            if kind == "baseline" or (kind == cause and v == near):
                for d in dirs[:1]:
                    tm = run_travel_modes(FlumeRunResult(d))
                    rows.append({"model": "baseline" if kind == "baseline" else
                                 f"{cause}={near}", "angle_deg": cfg[1],
                                 **{k: tm.get(k) for k in tm if k.endswith("_fraction")
                                    or k in ("sliding", "rolling", "bouncing", "carried")}})
        df = pd.DataFrame(rows)
        if not df.empty:
            out["travel_modes"] = (df.groupby(["model", "angle_deg"]).mean(numeric_only=True)
                                   .reset_index().to_dict(orient="records"))
    else:
        out["note"] = ("a sensor-model cause: the runs are unchanged, only the pads' reading "
                       "of them; compare raw and sensed peaks in the report's figure")
    return out
