"""What a barrier is sized for, read from one run's wall force -- beside what a pad senses.

The pad's sensed peak is what Tables 2-3 measured, and the criticism compares it with them;
a structure does not feel a pad reading but the contact force, filtered by its own
dynamics.  A designer therefore takes, from the DEM wall force F(t) (all contacts on the
wall's face, every time step summed into box-car bins at the deck's force rate):

* the **impulse** I = integral of F dt (N s) over the whole run: the momentum the wall takes
  from the flow, plus the weight of whatever comes to rest against it times the time it rests
  there (a wall at the toe holds a wedge of stones; read the force curve before the number);
* the **peak of F averaged over a structural response time** T, max over t of
  (1/T) integral_{t-T}^{t} F dt (N), for the response times the user sets (default 5, 20
  and 50 ms: about the natural periods of small steel posts, of flexible fences' posts and of
  rigid concrete walls; set your structure's own).  A structure whose period is long beside
  the impact's duration responds to the impulse, one whose period is short to the peak; the
  T-average is the usual stand-in between them (e.g. the quasi-static equivalent load of
  Kwan 2012, GEO Report No. 270, is a force over a duration);
* the **raw contact peak** (N): the largest bin, a property of the DEM's contact stiffness
  more than of the flow;
* the **impact energy** (J): the kinetic energy the stones carry past the chute's toe
  (:func:`postproc.mechanisms.arrivals`), what an energy-absorbing barrier is rated by;
* the **hydrodynamic formula** F = alpha rho v^2 h w with the flow's inputs measured in the
  run (a sweep row's: :mod:`liggghts_flume.sweep.rows`, :mod:`liggghts_flume.design_formulas`).

Each load carries what validates it (``VALIDATED_BY``): the pad comparison with the lab
(the sensed peak only), the seed scatter (every DEM quantity), and its sensitivity to the
contact stiffness -- measured from the surface screening's runs, where the wall pad's
modulus is switched between 0.001 and 1 times the stone's
(``liggghts_flume.diagnosis.screening.load_sensitivity``, results/design-loads/).  A load that moves with the stiffness is set by a number the lab
data do not fix.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from liggghts_flume.errors import FlumeInputError

RESPONSE_TIMES_S = (0.005, 0.020, 0.050)    # defaults; see the module docstring
MAX_RESPONSE_TIME_S = 1.0                   # beyond this an average over the whole impact

VALIDATED_BY = {
    "sensed_peak_N": "pad comparison with Tables 2-3 (the criticism's held-out log-RMSE)",
    "raw_peak_N": "seed scatter only; set by the contact stiffness (see its sensitivity)",
    "averaged_peak_N": "seed scatter; its sensitivity to the wall's contact stiffness",
    "impulse_Ns": "seed scatter; its sensitivity to the wall's contact stiffness",
    "impact_energy_J": "seed scatter (upstream of the wall: no wall stiffness in it)",
    "formula_N": "seed scatter of the flow inputs; the coefficient alpha is the source's",
}


def check_response_times(response_times_s) -> tuple[float, ...]:
    """The structural response times (s): each in (0, 1] s, at least one, no repeats."""
    try:
        vals = tuple(float(v) for v in response_times_s)
    except (TypeError, ValueError):
        raise FlumeInputError("response_times_s", response_times_s,
                              "a list of times in seconds") from None
    if not vals:
        raise FlumeInputError("response_times_s", response_times_s, "at least one time (s)")
    for v in vals:
        if not (math.isfinite(v) and 0.0 < v <= MAX_RESPONSE_TIME_S):
            raise FlumeInputError("response_times_s", v,
                                  f"a time in (0, {MAX_RESPONSE_TIME_S:g}] s")
    if len(set(vals)) != len(vals):
        raise FlumeInputError("response_times_s", response_times_s, "distinct times")
    return tuple(sorted(vals))


def averaged_peak_N(t_s: np.ndarray, force_N: np.ndarray, window_s: float) -> float:
    """max over t of the mean of the box-car series over (t - window_s, t] (N); exact at the
    bins' edges, the window rounded to whole bins (bins are 1 ms at the default rate)."""
    from .pad_response import bin_width_s

    f = np.asarray(force_N, float)
    if f.size == 0:
        return float("nan")
    dt = bin_width_s(t_s) if np.size(t_s) > 1 else window_s
    k = min(max(1, int(round(window_s / dt))), f.size)
    c = np.concatenate([[0.0], np.cumsum(f)])
    return float(np.max((c[k:] - c[:-k]) / k))


def averaged_key(window_s: float) -> str:
    return f"averaged_peak_{window_s * 1e3:g}ms_N"


def wall_loads(t_s: np.ndarray, force_N: np.ndarray,
               response_times_s=RESPONSE_TIMES_S) -> dict:
    """Raw peak, impulse and the averaged peaks of one wall force series."""
    from .summary import impulse_Ns

    t = np.asarray(t_s, float)
    f = np.asarray(force_N, float)
    out = {"raw_peak_N": float(f.max()) if f.size else float("nan"),
           "impulse_Ns": impulse_Ns(t, f) if f.size > 1 else float("nan")}
    for w in check_response_times(response_times_s):
        out[averaged_key(w)] = averaged_peak_N(t, f, w)
    return out


def design_loads(result, response_times_s=RESPONSE_TIMES_S) -> dict:
    """The design loads of a run (``postproc.run.FlumeRunResult``), each with its label (the
    hydrodynamic formula's value is a sweep row's, :mod:`liggghts_flume.sweep.rows`)."""
    from .mechanisms import arrivals

    t = result.forces["t_s"].to_numpy()
    loads = wall_loads(t, result.normal_force("wall_pad"), response_times_s)
    # the energy crossing the toe: none can cross a wall standing at the toe (None, not 0 J)
    at_toe = result.flume.wall_offset_m <= 0.0
    loads["impact_energy_J"] = (None if at_toe
                                else float(arrivals(result)["kinetic_energy_at_toe_J"]))
    return {"loads": loads, "validated_by": {k: validation_of(k) for k in loads},
            "response_times_s": list(check_response_times(response_times_s))}


def validation_of(key: str) -> str:
    if key.startswith("averaged_peak_"):
        return VALIDATED_BY["averaged_peak_N"]
    if key.startswith("formula_"):
        return VALIDATED_BY["formula_N"]
    return VALIDATED_BY[key]


def sensitivity_figure(eff: pd.DataFrame, path: Path, title: str, *, lo: float = 0.0,
                       hi: float = 1.0) -> None:
    """Each load's ratio at the factor's high level over its low level: per configuration
    (grey) and the geometric mean over them (blue)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    allc = eff[eff["configuration"] == "all"].sort_values("effect_log")
    per = eff[eff["configuration"] != "all"]
    fig, ax = plt.subplots(figsize=(8.5, 4.2))
    order = list(allc["load"])
    for k, load in enumerate(order):
        g = per[per["load"] == load]
        toe = g["offset_m"].to_numpy(float) == 0.0
        ax.scatter(g["ratio_high_over_low"][~toe], np.full((~toe).sum(), k), s=12, color="0.6",
                   label="a set-back wall" if k == 0 else None)
        ax.scatter(g["ratio_high_over_low"][toe], np.full(toe.sum(), k), s=14, color="C1",
                   label="a wall at the toe (x = 0)" if k == 0 else None)
        row = allc[allc["load"] == load].iloc[0]
        ax.plot(row["ratio_high_over_low"], k, "o", color="C0",
                label="geometric mean over the configurations" if k == 0 else None)
    ax.legend(fontsize=7, loc="lower right")
    ax.set_xscale("log")
    ax.axvline(1.0, color="k", lw=0.8)
    ax.set_yticks(range(len(order)), order)
    ax.set_xlabel(f"load at the factor's high level ({hi:g}) / at its low level ({lo:g})")
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
