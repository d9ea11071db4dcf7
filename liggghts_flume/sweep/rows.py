"""One finished run as one tidy row: what the wall felt and what arrived at it.

Read with the project's readers (postproc.run.FlumeRunResult, postproc.summary.impulse_Ns,
postproc.mechanisms.arrivals, campaign.results.first_arrival_s); nothing here runs LIGGGHTS.

The flow at the wall (for the design formula, :mod:`..design_formulas`) is measured in a
window ``FLOW_WINDOW_M`` long just upstream of the wall's face, from the body samples
(200 Hz): at each sample the mass of the stones whose centre is in the window and that move
towards the wall (v_x > 0), their mass-weighted mean square v_x, and the flow depth (the
highest stone top above the local bed).  The formula's rho h w v^2 is then
(mass in window / window length) * mean v_x^2, whose peak over time is reported, with the
depth, the speed and the bulk density (mass / (window length * width * depth)) of that
sample.  A stone's radius is its volume-equivalent radius (exact for spheres, the body's
d_eq / 2 for clumps).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from postproc.sweep_table import ROW_COLUMNS

from ..design_formulas import HUNGR_1984_ALPHA, KWAN_2012_ALPHA, hydrodynamic_force_from_flux_N

FLOW_WINDOW_M = 0.10          # about two stone diameters of the paper's clusters (d_eq 4-6 cm)
AVERAGE_WINDOW_S = 0.05       # the DEM wall force averaged over this, for the formula's side


def moving_average_peak(t_s: np.ndarray, force_N: np.ndarray, window_s: float) -> float:
    """Largest mean of the box-car series over any ``window_s`` (N)."""
    from postproc.design_loads import averaged_peak_N

    return averaged_peak_N(t_s, force_N, window_s)


def flow_at_wall(result, window_m: float = FLOW_WINDOW_M) -> dict:
    """The flow arriving at the wall (module docstring): the sample of the largest
    (mass / length) * mean v_x^2, with its parts."""
    b = result.bodies
    p = result.params
    offset = result.flume.wall_offset_m
    angle = math.radians(result.flume.slope_angle_deg)
    width = result.flume.width_m
    rho = float(p["contact"]["density_kg_m3"])
    x = b["x"].to_numpy()
    vx = b["vx"].to_numpy()
    m = b["mass"].to_numpy()
    r = (3.0 * m / (4.0 * math.pi * rho)) ** (1.0 / 3.0)
    bed_z = np.where(x < 0.0, -x * math.tan(angle), 0.0)
    top = b["z"].to_numpy() + r - bed_z
    inside = (x >= offset - window_m) & (x <= offset) & (vx > 0.0) & (b["t_s"].to_numpy() >= 0)
    none = {"flow_mass_per_length_kg_m": 0.0, "flow_speed_m_s": 0.0, "flow_depth_m": 0.0,
            "flow_bulk_density_kg_m3": float("nan"), "flux_N": 0.0}
    if not inside.any():
        return none
    inv = np.unique(b["step"].to_numpy()[inside], return_inverse=True)[1]
    mass = np.bincount(inv, weights=m[inside])
    mom = np.bincount(inv, weights=m[inside] * vx[inside] ** 2)
    depth = np.zeros(mass.size)
    np.maximum.at(depth, inv, top[inside])
    k = int(np.argmax(mom))
    per_length = mass[k] / window_m
    v2 = mom[k] / mass[k]
    return {"flow_mass_per_length_kg_m": float(per_length), "flow_speed_m_s": math.sqrt(v2),
            "flow_depth_m": float(depth[k]),
            "flow_bulk_density_kg_m3": float(mass[k] / (window_m * width * depth[k])),
            "flux_N": float(per_length * v2)}


def sweep_row(run_dir: Path | str, pad=None) -> dict:
    """The row of one finished run read by ``pad`` (models.PadSettings; default baseline)."""
    from postproc.mechanisms import arrivals
    from postproc.run import FlumeRunResult
    from postproc.summary import impulse_Ns

    from ..campaign.results import first_arrival_s
    from ..models import PadSettings

    pad = pad or PadSettings()
    result = FlumeRunResult(run_dir)
    t = result.forces["t_s"].to_numpy()
    raw = result.normal_force("wall_pad")
    arr = arrivals(result)
    flow = flow_at_wall(result)
    m = result.manifest
    row = {
        "sensed_peak_N": result.expected_peak("wall_pad", pad.sensor("wall")),
        "raw_peak_N": float(raw.max()),
        "wall_force_50ms_peak_N": moving_average_peak(t, raw, AVERAGE_WINDOW_S),
        # design loads: the peaks averaged over structural response times (postproc.design_loads)
        "wall_force_5ms_peak_N": moving_average_peak(t, raw, 0.005),
        "wall_force_20ms_peak_N": moving_average_peak(t, raw, 0.020),
        "impulse_Ns": impulse_Ns(t, raw),
        "first_impact_s": first_arrival_s(t, raw),
        "ke_at_toe_J": arr["kinetic_energy_at_toe_J"],
        "stones_reaching_wall": arr["stones_reaching_wall"],
        "n_stones": int(m["n_stones_inserted"]),
        "cluster_mass_kg": float(result.bodies.drop_duplicates("id")["mass"].sum()),
        "approach_speed_median_m_s": arr["approach_speed_median_m_s"],
        **{k: v for k, v in flow.items() if k != "flux_N"},
        "formula_hungr1984_N": hydrodynamic_force_from_flux_N(HUNGR_1984_ALPHA, 1.0,
                                                              flow["flux_N"]),
        "formula_kwan2012_N": hydrodynamic_force_from_flux_N(KWAN_2012_ALPHA, 1.0,
                                                             flow["flux_N"]),
        "sensor": pad.describe(),
        "wallclock_s": m["wallclock_s"], "created_utc": m["created_utc"],
        "run_dir": str(run_dir),
    }
    return {k: row[k] for k in ROW_COLUMNS}
