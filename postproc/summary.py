"""What a flume run measured, next to what the laboratory measured (Tables 2 and 3)."""

from __future__ import annotations

import json
from functools import lru_cache
from pathlib import Path

import numpy as np
import pandas as pd

from .measured import read_impact_forces, summarize_impact_forces
from .run import FlumeRunResult
from .sensor import TactileSensor


def measured_cell(cluster: str, angle_deg: float, offset_m: float, location: str
                  ) -> tuple[float, float] | None:
    """(mean, sample SD) of the paper's three tests for one cell, or None if not measured."""
    table = _paper_cells()
    hit = table[(table["cluster"] == cluster) & np.isclose(table["angle_deg"], angle_deg)
                & np.isclose(table["offset_m"], offset_m) & (table["location"] == location)]
    if hit.empty:
        return None
    row = hit.iloc[0]
    return float(row["mean_N"]), float(row["sd_N"])


@lru_cache(maxsize=1)
def _paper_cells() -> pd.DataFrame:
    # read once a process: a report asks for two cells, a campaign for hundreds
    return summarize_impact_forces(read_impact_forces())


def impulse_Ns(t_s: np.ndarray, force_N: np.ndarray) -> float:
    """Impulse of a box-car series (sample i covers (t_{i-1}, t_i])."""
    dt = np.diff(t_s, prepend=t_s[0] - (t_s[1] - t_s[0]))
    return float(np.sum(force_N * dt))


def flume_summary(result: FlumeRunResult, wall_sensor: TactileSensor | None = None,
                  base_sensor: TactileSensor | None = None) -> dict:
    p = result.params
    m = result.manifest
    angle, offset = result.flume.slope_angle_deg, result.flume.wall_offset_m
    t = result.forces["t_s"].to_numpy()
    raw = result.normal_force("wall_pad")
    wall = result.sense("wall_pad", wall_sensor)
    cluster = result.cluster_name
    measured = measured_cell(cluster, angle, offset, "wall")
    out = {
        "cluster": cluster, "angle_deg": angle, "offset_m": offset, "shape": p["shape"],
        "seed": p["seed"], "bed": result.flume.bed,
        # the expected peak over the frame phase (postproc.pad_response), as the diagnosis
        "impact_force_N": round(result.expected_peak("wall_pad", wall_sensor), 3),
        "impact_force_phase0_N": round(wall.peak_N, 3),
        "raw_peak_force_N": round(float(raw.max()), 3),
        "impact_time_s": round(wall.peak_time_s, 4),
        "wall_impulse_Ns": round(impulse_Ns(t, raw), 4),
        "measured_mean_N": None if measured is None else measured[0],
        "measured_sd_N": None if measured is None else measured[1],
        "n_stones_inserted": m["n_stones_inserted"], "n_stones_lost": m["n_stones_lost"],
        "wallclock_s": m["wallclock_s"], "simulated_time_s": m["end_time_s"],
        "timestep_s": m["timestep_s"], "liggghts_version": m["liggghts_version"],
        "sensor": {"frame": wall.sensor.frame, "sampling_rate_hz": wall.sensor.sampling_rate_hz,
                   "window_s": wall.sensor.window, "response_time_s": wall.sensor.response_time_s,
                   "wall_capacity_pa": wall.sensor.capacity_pa,
                   "saturation_applied": wall.saturation_applied,
                   "max_saturated_cells": int(wall.saturated_cells.max(initial=0))},
        "contact": m["contact_derived"],
        "run_dir": str(result.path),
    }
    for pad in result.pads:
        if pad.startswith("base_pad"):
            loc = "toe" if pad.endswith("toe") else "wall"
            out[f"base_{loc}_force_N"] = round(result.expected_peak(pad, base_sensor), 3)
            out[f"base_{loc}_raw_peak_N"] = round(float(result.normal_force(pad).max()), 3)
    base = measured_cell(cluster, angle, offset, "base")
    if base is not None:
        out["base_measured_mean_N"], out["base_measured_sd_N"] = base
    return out


def write_summary(summary: dict, out_dir: Path) -> Path:
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / "summary.json"
    path.write_text(json.dumps(summary, indent=2))
    return path


