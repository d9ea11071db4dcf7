"""What happens at the toe and at a set-back wall, read from a run's bodies and forces.

Two questions of the model criticism (issue 15), answered with numbers:

* **the wedge**: with the wall at the toe of a steep slope, stones locked in the corner between
  the bed and the wall keep pressing on the wall after the flow.  ``locked_load`` is the
  wall pad's normal force over the last ``tail_s`` of the free flow, beside the cluster's
  weight; a load many times the weight is held by elastic overlap, so its size is set by the
  contact stiffness (a numerical choice), while the lock itself is friction geometry: a
  corner of angle A self-locks when A < atan(mu_1) + atan(mu_2).
* **the far wall**: how many stones reach a set-back wall, how fast, and how much of the
  cluster's energy crosses the toe -- what a pad model cannot change.

Coordinates (the flume's): x along the run-out from the toe (x = 0), z up; the wall's face at
x = offset.
"""

from __future__ import annotations

import math

import numpy as np

from liggghts_flume.constants import GRAVITY_M_S2

from .summary import impulse_Ns

G = GRAVITY_M_S2


def locked_load(result, tail_s: float = 0.2) -> dict:
    """The wall pad's mean normal force over the free flow's last ``tail_s`` (N) and the
    cluster's weight (N)."""
    t = result.forces["t_s"].to_numpy()
    f = result.normal_force("wall_pad")
    tail = t >= t[-1] - tail_s
    weight = float(result.bodies.drop_duplicates("id")["mass"].sum()) * G \
        if result.params["shape"] == "spheres" else _clump_weight(result)
    c = result.manifest["contact_derived"]
    # the corner's two faces: the sheet on the slope and the wall pad (runs made before every
    # surface had its own material had the flume surface's friction on both)
    mu_bed = float(c.get("sheet_friction_input", c["wall_friction_input"]))
    mu_wall = float(c.get("wall_pad_friction_input", c["wall_friction_input"]))
    angle = float(result.flume.slope_angle_deg)
    corner = 90.0 - angle
    phi = math.degrees(math.atan(mu_bed)) + math.degrees(math.atan(mu_wall))
    return {"locked_wall_load_N": float(f[tail].mean()), "cluster_weight_N": weight,
            "locked_over_weight": float(f[tail].mean()) / weight,
            "corner_angle_deg": corner, "sheet_friction": mu_bed, "wall_pad_friction": mu_wall,
            "friction_angles_sum_deg": phi, "self_locking": corner < phi}


def _clump_weight(result) -> float:
    b = result.bodies
    return float(b[b["step"] == b["step"].iloc[0]]["mass"].sum()) * G


def arrivals(result) -> dict:
    """Stones that reach the wall, their approach speed, and the energy crossing the toe."""
    b = result.bodies.sort_values(["id", "t_s"])
    offset = float(result.flume.wall_offset_m)
    radius = b["radius"] if "radius" in b else 0.024
    b = b.assign(speed=np.sqrt(b["vx"] ** 2 + b["vy"] ** 2 + b["vz"] ** 2),
                 front=b["x"] + radius)
    reach, speeds, ke_toe = 0, [], 0.0
    for _, s in b.groupby("id"):
        x = s["front"].to_numpy()
        hit = np.flatnonzero(x >= offset - 0.005)
        if hit.size:
            reach += 1
            k = hit[0]
            # speed over the last 50 ms before touching the wall: its approach
            before = s.iloc[max(0, k - 10):k + 1]
            speeds.append(float(before["speed"].max()))
        cross = np.flatnonzero(s["x"].to_numpy() >= 0.0)
        if cross.size:
            r = s.iloc[cross[0]]
            ke_toe += 0.5 * float(r["mass"]) * float(r["speed"]) ** 2
    n = int(b["id"].nunique())
    t = result.forces["t_s"].to_numpy()
    return {"stones": n, "stones_reaching_wall": reach,
            "approach_speed_median_m_s": float(np.median(speeds)) if speeds else 0.0,
            "approach_speed_max_m_s": float(np.max(speeds)) if speeds else 0.0,
            "kinetic_energy_at_toe_J": ke_toe,
            "wall_impulse_Ns": impulse_Ns(t, result.normal_force("wall_pad")),
            "wall_raw_peak_N": float(result.normal_force("wall_pad").max())}


def mechanisms_table(run_dirs) -> "pd.DataFrame":
    """One row per run: its model (shape, contact law, rolling model, clump resolution, wall
    pad modulus ratio), configuration, the locked wall load and the arrivals at the wall."""
    import pandas as pd

    from .run import FlumeRunResult

    rows = []
    for d in run_dirs:
        r = FlumeRunResult(d)
        p, c = r.params, r.params["contact"]
        rows.append({"run_key": r.manifest["key"], "cluster": p["cluster"], "shape": p["shape"],
                     "angle_deg": float(r.flume.slope_angle_deg),
                     "offset_m": float(r.flume.wall_offset_m), "seed": int(p["seed"]),
                     "normal_law": c.get("normal_law", "hooke"),
                     "rolling_model": c.get("rolling_model", "epsd2"),
                     "spheres_per_clump": int(p.get("spheres_per_clump", 12)),
                     "wall_pad_modulus_ratio": float(c.get("wall_pad_modulus_ratio", 1.0)),
                     "runout_friction": r.manifest["contact_derived"].get(
                         "runout_friction_input"),
                     **locked_load(r), **arrivals(r)})
    return pd.DataFrame(rows)
