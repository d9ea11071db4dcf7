"""The campaign's tables: one row per run, one per measured cell, and the validation metrics.

``run_row(run_dir)`` reads a finished flume run (post-processing only, no LIGGGHTS);
``summarize(runs)`` groups the seeds of each (cluster, angle_deg, offset_m, location, shape)
and puts the laboratory's Tables 2 (wall) and 3 (base, the landing pad just before the
wall) beside them; ``campaign_metrics(summary)`` scores them.  Files are written atomically
(temporary file + ``os.replace``), so a reader never sees half a table.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from postproc.measured import read_impact_forces, summarize_impact_forces
from postproc.run import FlumeRunResult
from postproc.summary import flume_summary
from postproc.travel_modes import MODES, run_travel_modes

from ..atomic import plain, write_csv, write_json, write_text
from .grid import KEYS

ARRIVAL_THRESHOLD_N = 1.0    # first arrival: raw wall-pad force (20 kHz box-car) above this
from ..scoring import FORCE_FLOOR_N, log_force, rms  # one home for the floor, the log, the RMS
MEASURED_TESTS = 3           # the lab's repetitions per cell (Tables 2 and 3)
CELL = ["cluster", "angle_deg", "offset_m", "location", "shape"]

RUN_COLUMNS = list(KEYS) + [
    "wall_force_N", "wall_raw_peak_N", "base_toe_force_N", "base_toe_raw_peak_N",
    "base_wall_force_N", "base_wall_raw_peak_N", "wall_impulse_Ns", "first_arrival_s",
    "wall_peak_time_s", *[f"{m}_fraction" for m in MODES], "travel_samples",
    "n_stones_inserted", "n_stones_lost", "simulated_time_s", "wallclock_s",
    # the part of wallclock_s this run spent settling its stones (0: it released from a
    # settled state another run had stored), and that state's store entry
    "settle_wallclock_s", "settled_from", "contact_source",
    "timestep_safety", "created_utc", "run_dir"]
SUMMARY_COLUMNS = CELL + ["sim_mean_N", "sim_sd_N", "n_seeds", "measured_mean_N",
                          "measured_sd_N", "z", "log_ratio"]

# The paper's PFC3D clump results for C1 on the wall, from its text ("Impact Forces Acting on
# the Vertical Wall"): 84, 25, 14, 4 N at 30 deg for x = 0, 25, 40, 60 cm; 260 N (45 deg) and
# 870 N (60 deg) at x = 0.  "As the wall offset distance increased, the impact forces rapidly
# decreased to 28 N (89% reduction) and 9 N (99% reduction) for 45 and 60 deg" names no offset;
# we read it, like the 30 deg sentence before it ("decreased to 25 N ... increased to 25 cm"),
# as x = 25 cm (where Table 2 has 33.5 and 9.0 N).  An assumption, recorded in metrics.json.
PAPER_PFC3D_C1_CLUMPS_WALL = {
    (30.0, 0.0): 84.0, (30.0, 0.25): 25.0, (30.0, 0.40): 14.0, (30.0, 0.60): 4.0,
    (45.0, 0.0): 260.0, (45.0, 0.25): 28.0,
    (60.0, 0.0): 870.0, (60.0, 0.25): 9.0}
PAPER_CELLS_NOTE = ("C1 wall cells with PFC3D clump values in the paper's text; the 28 N (45 deg) "
                    "and 9 N (60 deg) values are read as x = 0.25 m (the text names no offset)")


# --- atomic files ------------------------------------------------------------------------

# liggghts_flume.atomic is their home; the names campaign and sweep code use:
write_csv_atomic = write_csv
write_json_atomic = write_json

IN_PROGRESS_CSV = "runs.in-progress.csv"   # the rows so far of a campaign or sweep still running


def write_in_progress(table, out: Path) -> Path:
    """The rows of the runs finished so far, in OUT/runs.in-progress.csv: ``runs.csv`` is only
    written when every run has been tried, so a table that is there is a finished one (a
    killed campaign leaves the previous runs.csv, if any, and this file)."""
    return write_csv_atomic(table, Path(out) / IN_PROGRESS_CSV)


def finish_in_progress(out: Path) -> None:
    """Remove OUT/runs.in-progress.csv once runs.csv has been written."""
    (Path(out) / IN_PROGRESS_CSV).unlink(missing_ok=True)


# --- one run ----------------------------------------------------------------------------

def first_arrival_s(t_s: np.ndarray, force_N: np.ndarray,
                    threshold_N: float = ARRIVAL_THRESHOLD_N) -> float:
    """First time the force exceeds ``threshold_N`` (NaN if it never does)."""
    above = np.asarray(force_N) > threshold_N
    return float(np.asarray(t_s)[np.argmax(above)]) if above.any() else float("nan")


def run_row(run_dir: Path | str, pad=None) -> dict:
    """The runs.csv row of one finished flume run, read by ``pad`` (models.PadSettings;
    default the baseline pads)."""
    result = FlumeRunResult(run_dir)
    s = (flume_summary(result) if pad is None else
         flume_summary(result, wall_sensor=pad.sensor("wall"), base_sensor=pad.sensor("base")))
    m = result.manifest
    t = result.forces["t_s"].to_numpy()
    row = {"cluster": s["cluster"], "angle_deg": float(s["angle_deg"]),
           "offset_m": round(float(s["offset_m"]), 4), "shape": s["shape"], "seed": int(s["seed"]),
           "wall_force_N": s["impact_force_N"], "wall_raw_peak_N": s["raw_peak_force_N"],
           "wall_impulse_Ns": s["wall_impulse_Ns"],
           "first_arrival_s": round(first_arrival_s(t, result.normal_force("wall_pad")), 5),
           "wall_peak_time_s": s["impact_time_s"]}
    for loc in ("toe", "wall"):
        row[f"base_{loc}_force_N"] = s.get(f"base_{loc}_force_N", float("nan"))
        row[f"base_{loc}_raw_peak_N"] = s.get(f"base_{loc}_raw_peak_N", float("nan"))
    row.update(run_travel_modes(result))
    row.update(n_stones_inserted=m["n_stones_inserted"], n_stones_lost=m["n_stones_lost"],
               simulated_time_s=m["end_time_s"], wallclock_s=m["wallclock_s"],
               settle_wallclock_s=m.get("settle_wallclock_s_in_this_run", float("nan")),
               settled_from=m.get("settled_from", ""),
               contact_source=m["parameters"]["contact"]["source"],
               timestep_safety=float(m["parameters"]["contact"]["timestep_safety"]),
               created_utc=m["created_utc"], run_dir=str(Path(run_dir)))
    return {k: row[k] for k in RUN_COLUMNS}


def runs_table(rows: list[dict]) -> pd.DataFrame:
    df = pd.DataFrame(rows, columns=RUN_COLUMNS)
    return df.sort_values(list(KEYS)).reset_index(drop=True)


# --- cells ------------------------------------------------------------------------------

def measured_table() -> pd.DataFrame:
    """Tables 2 and 3 per cell: cluster, angle_deg, offset_m, location, measured_mean_N,
    measured_sd_N (sample SD of the three tests)."""
    raw = read_impact_forces()
    m = summarize_impact_forces(raw)
    key = ["cluster", "angle_deg", "offset_m", "location"]
    logs = raw.assign(measured_mean_log=log_force(raw["force_N"])).groupby(key)[
        "measured_mean_log"].mean().reset_index()
    m = m.merge(logs, on=key, how="left")
    return m.rename(columns={"mean_N": "measured_mean_N", "sd_N": "measured_sd_N"})[
        key + ["measured_mean_N", "measured_sd_N", "measured_mean_log"]]


def summarize(runs: pd.DataFrame) -> pd.DataFrame:
    """One row per (cluster, angle_deg, offset_m, location, shape) that was simulated.

    wall: the sensed wall-pad peak; base: the sensed peak of the landing pad just before the
    wall (Table 3 measured "near the wall"; no such pad when the wall is at the toe).
    ``z = (sim_mean - measured_mean) / sqrt(measured_sd^2/3 + sim_sd^2/n)`` (NaN for n < 2);
    ``log_ratio`` = mean over seeds of ln(max(F_sim, 1 N)) - mean over tests of
    ln(max(F_lab, 1 N)): the diagnosis's residual with the opposite sign (scoring.py).
    """
    parts = []
    for location, column in (("wall", "wall_force_N"), ("base", "base_wall_force_N")):
        d = runs.dropna(subset=[column])
        if d.empty:
            continue
        g = d.groupby(["cluster", "angle_deg", "offset_m", "shape"])[column]
        logs = d.assign(_log=log_force(d[column])).groupby(
            ["cluster", "angle_deg", "offset_m", "shape"])["_log"].mean()
        part = pd.DataFrame({"sim_mean_N": g.mean(), "sim_sd_N": g.std(ddof=1),
                             "n_seeds": g.size(), "_sim_log": logs}).reset_index()
        part["location"] = location
        parts.append(part)
    if not parts:
        return pd.DataFrame(columns=SUMMARY_COLUMNS)
    df = pd.concat(parts, ignore_index=True)
    df = df.merge(measured_table(), on=["cluster", "angle_deg", "offset_m", "location"],
                  how="left")
    var = df["measured_sd_N"] ** 2 / MEASURED_TESTS + df["sim_sd_N"] ** 2 / df["n_seeds"]
    df["z"] = (df["sim_mean_N"] - df["measured_mean_N"]) / np.sqrt(var)
    df["log_ratio"] = df["_sim_log"] - df["measured_mean_log"]
    order = {"wall": 0, "base": 1}
    df = df.sort_values(["cluster", "angle_deg", "offset_m", "location", "shape"],
                        key=lambda c: c.map(order) if c.name == "location" else c)
    return df[SUMMARY_COLUMNS].reset_index(drop=True)




def _within(z) -> float:
    z = np.asarray(z, float)
    z = z[np.isfinite(z)]
    return float(np.mean(np.abs(z) <= 2.0)) if z.size else float("nan")


def _clean(obj):
    """NaN -> None, numpy -> Python, rounded to 4 decimals: a JSON without NaN tokens."""
    return plain(obj, decimals=4)


def campaign_metrics(summary: pd.DataFrame, runs: pd.DataFrame | None = None) -> dict:
    """Per shape: log-RMSE over the measured cells simulated (and per angle, per location),
    the fraction of cells with |z| <= 2; and the same on the paper's 8 C1 PFC3D clump cells,
    beside the paper's own error there (its single run against the lab's mean and SD/sqrt 3)."""
    meas = summary.dropna(subset=["measured_mean_N"])
    out = {"n_measured_cells_in_paper": int(len(measured_table())),
           "force_floor_N": FORCE_FLOOR_N,
           "z_definition": "(sim_mean - measured_mean) / sqrt(measured_sd^2/3 + sim_sd^2/n)",
           "per_shape": {}}
    if runs is not None and len(runs):
        out["n_runs"] = int(len(runs))
        out["contact_sources"] = sorted(set(runs["contact_source"]))
        out["stones_lost_total"] = int(runs["n_stones_lost"].sum())
    for shape, d in meas.groupby("shape"):
        out["per_shape"][shape] = {
            "n_cells": int(len(d)), "n_cells_with_z": int(np.isfinite(d["z"]).sum()),
            "log_rmse": rms(d["log_ratio"]),
            "log_rmse_by_angle": {f"{a:g}": rms(g["log_ratio"]) for a, g in d.groupby("angle_deg")},
            "log_rmse_by_location": {loc: rms(g["log_ratio"]) for loc, g in d.groupby("location")},
            "mean_log_ratio": float(d["log_ratio"].mean()),
            "fraction_within_2sd": _within(d["z"])}

    cells, measured = [], measured_table()
    for (angle, offset), paper in PAPER_PFC3D_C1_CLUMPS_WALL.items():
        m = measured[(measured["cluster"] == "C1") & np.isclose(measured["angle_deg"], angle)
                     & np.isclose(measured["offset_m"], offset) & (measured["location"] == "wall")]
        mm, msd = float(m["measured_mean_N"].iloc[0]), float(m["measured_sd_N"].iloc[0])
        cell = {"angle_deg": angle, "offset_m": offset, "measured_mean_N": mm,
                "measured_sd_N": msd, "paper_pfc3d_clumps_N": paper,
                "paper_log_ratio": float(log_force(paper) - m["measured_mean_log"].iloc[0]),
                "paper_z": (paper - mm) / (msd / math.sqrt(MEASURED_TESTS))}
        for shape in ("clumps", "spheres"):
            s = summary[(summary["cluster"] == "C1") & np.isclose(summary["angle_deg"], angle)
                        & np.isclose(summary["offset_m"], offset) & (summary["location"] == "wall")
                        & (summary["shape"] == shape)]
            if len(s):
                cell[f"sim_{shape}_mean_N"] = float(s["sim_mean_N"].iloc[0])
                cell[f"sim_{shape}_log_ratio"] = float(s["log_ratio"].iloc[0])
                cell[f"sim_{shape}_z"] = float(s["z"].iloc[0])
        cells.append(cell)
    paper_block = {"note": PAPER_CELLS_NOTE, "cells": cells,
                   "paper_log_rmse": rms([c["paper_log_ratio"] for c in cells]),
                   "paper_fraction_within_2sd": _within([c["paper_z"] for c in cells]),
                   "per_shape": {}}
    for shape in ("clumps", "spheres"):
        have = [c for c in cells if f"sim_{shape}_log_ratio" in c]
        if have:
            paper_block["per_shape"][shape] = {
                "n_cells": len(have),
                "log_rmse": rms([c[f"sim_{shape}_log_ratio"] for c in have]),
                "fraction_within_2sd": _within([c[f"sim_{shape}_z"] for c in have]),
                "paper_log_rmse_same_cells": rms([c["paper_log_ratio"] for c in have])}
    out["paper_c1_clump_cells"] = paper_block
    return _clean(out)


def headline_table(summary: pd.DataFrame) -> str:
    """Markdown: one row per measured cell, the lab's mean +- SD beside each shape's seed mean
    +- SD (N), and the shape whose log error is smaller in bold; a cell with fewer seeds than
    most (a failed run) says how many it has."""
    usual = int(summary["n_seeds"].mode().iloc[0]) if len(summary) else 0

    def cell(r):
        if r is None or not np.isfinite(r["sim_mean_N"]):
            return "–"
        sd = f" ± {r['sim_sd_N']:.0f}" if np.isfinite(r["sim_sd_N"]) else ""
        n = f" ({int(r['n_seeds'])} seeds)" if int(r["n_seeds"]) < usual else ""
        return f"{r['sim_mean_N']:.0f}{sd}{n}"

    lines = ["| cluster | angle | wall offset (m) | location | measured (N) | clumps (N) "
             "| spheres (N) |", "|---|---|---|---|---|---|---|"]
    meas = summary.dropna(subset=["measured_mean_N"])
    for (c, a, o, loc), g in meas.groupby(["cluster", "angle_deg", "offset_m", "location"],
                                          sort=False):
        rows = {r["shape"]: r for _, r in g.iterrows()}
        text = {sh: cell(rows.get(sh)) for sh in ("clumps", "spheres")}
        errs = {sh: abs(r["log_ratio"]) for sh, r in rows.items() if np.isfinite(r["log_ratio"])}
        if len(errs) == 2:
            best = min(errs, key=errs.get)
            text[best] = f"**{text[best]}**"
        m = g.iloc[0]
        lines.append(f"| {c} | {a:g}° | {o:.2f} | {loc} | {m['measured_mean_N']:.1f} ± "
                     f"{m['measured_sd_N']:.1f} | {text['clumps']} | {text['spheres']} |")
    return "\n".join(lines) + "\n"


def write_results(runs: pd.DataFrame, out: Path, *, grid_name: str = "",
                  failed: list[dict] | None = None, extra: dict | None = None
                  ) -> dict[str, Path]:
    """runs.csv, summary.csv, metrics.json and headline.md in ``out`` (each written
    atomically).  ``failed``: the runs of the grid that did not finish, listed in metrics.json
    (their cells' statistics use the seeds that did)."""
    out = Path(out)
    summary = summarize(runs)
    metrics = campaign_metrics(summary, runs)
    if grid_name:
        metrics = {"grid": grid_name, **metrics}
    if extra:
        metrics.update(_clean(extra))
    if failed is not None:
        metrics["n_runs_failed"] = len(failed)
        metrics["failed_runs"] = _clean(failed)
    return {"runs": write_csv_atomic(runs, out / "runs.csv"),
            "summary": write_csv_atomic(summary, out / "summary.csv"),
            "metrics": write_json_atomic(metrics, out / "metrics.json"),
            "headline": write_text(out / "headline.md", headline_table(summary))}
