"""The design chart's table from a sweep's rows (no LIGGGHTS: rows made here)."""

import itertools
import math

import numpy as np
import pandas as pd
import pytest

from postproc.design_chart import chart_axes, chart_table

BAND = {"heldout_log_rmse": 0.5, "factor": math.exp(0.5), "what": "test", "shape": "spheres",
        "source": "test"}


def rows(offsets, angles, seeds=(1, 2, 3)):
    out = []
    for o, a, s in itertools.product(offsets, angles, seeds):
        f = 100.0 / (1 + o) * a / 30 * (1 + 0.1 * s)     # a made-up, known force
        out.append({"wall.offset_m": o, "flume.slope_angle_deg": a, "seed": s, "shape": "spheres",
                    "sensed_peak_N": f, "raw_peak_N": 50 * f, "wall_force_50ms_peak_N": 2 * f,
                    "formula_hungr1984_N": 1.5 * f, "formula_kwan2012_N": 2.5 * f,
                    "flow_speed_m_s": 1.0, "flow_depth_m": 0.1, "flow_bulk_density_kg_m3": 300.0,
                    "stones_reaching_wall": 5, "ke_at_toe_J": 10.0, "impulse_Ns": 1.0})
    return pd.DataFrame(out)


def test_one_panel_per_charted_key_and_one_series_per_other_value():
    runs = rows([0.5, 1.0], [30.0, 40.0])
    varied = ["wall.offset_m", "flume.slope_angle_deg"]
    assert chart_axes(runs, varied) == varied
    t = chart_table(runs, varied, "sensed", {"spheres": BAND})
    by_offset = t[t["panel"] == "wall.offset_m"]
    assert sorted(by_offset["series"].unique()) == ["flume.slope_angle_deg = 30.0",
                                                    "flume.slope_angle_deg = 40.0"]
    cell = by_offset[(by_offset["x"] == 1.0) & (by_offset["series"].str.endswith("40.0"))].iloc[0]
    f = [100.0 / 2 * 40 / 30 * (1 + 0.1 * s) for s in (1, 2, 3)]
    assert (cell["n_seeds"], cell["mean_N"], cell["min_N"], cell["max_N"]) == pytest.approx(
        (3, np.mean(f), min(f), max(f)))
    assert cell["error_band_hi_N"] == pytest.approx(np.mean(f) * math.exp(0.5))
    assert cell["error_band_lo_N"] == pytest.approx(np.mean(f) / math.exp(0.5))
    assert cell["formula_kwan2012_N"] == pytest.approx(2.5 * np.mean(f))
    raw = chart_table(runs, varied, "raw", {"spheres": None})
    assert raw["mean_N"].max() == pytest.approx(50 * t["mean_N"].max())
    assert raw["error_band_hi_N"].isna().all()       # no validated band: none drawn


def test_a_sweep_of_something_else_is_charted_against_it():
    runs = rows([0.5], [30.0]).assign(**{"cluster.cu": [1.4, 1.6, 1.8]})
    assert chart_axes(runs, ["cluster.cu"]) == ["cluster.cu"]
    with pytest.raises(ValueError):
        chart_axes(runs.assign(**{"bed.kind": "smooth"}), ["bed.kind"])
