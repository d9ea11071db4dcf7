"""The angle-of-repose measurement (postproc/repose.py) on synthetic heaps of known slope."""

import math

import numpy as np
import pytest

from liggghts_flume.errors import FlumeInputError
from postproc.repose import height_field, repose_angle, synthetic_heap


@pytest.mark.parametrize("angle", [20.0, 26.2, 32.0])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_a_noisy_synthetic_heap_gives_its_slope_within_one_degree(angle, seed):
    # a quarter cone 0.25 m high of spheres 5-12 mm across... 12-24 mm, their tops scattered by
    # 5 mm about the cone (a rough surface), strays on the plate beyond the toe
    spheres = synthetic_heap(angle, height_m=0.25, r_range_m=(0.006, 0.012), noise_m=0.005,
                             n_strays=10, seed=seed)
    fit = repose_angle(spheres, toe_height_m=0.024)
    assert fit.angle_deg == pytest.approx(angle, abs=1.0)          # top-to-toe: the result
    assert fit.flank_angle_deg == pytest.approx(angle, abs=0.5)    # Theil-Sen of the flank
    assert fit.flank_lo_deg <= fit.flank_angle_deg <= fit.flank_hi_deg
    assert not fit.collapsed
    assert fit.crest_height_m == pytest.approx(0.25, abs=0.02)
    assert len(fit.sector_angles_deg) == 3
    assert all(abs(a - angle) < 4.0 for a in fit.sector_angles_deg)


def test_the_heap_axis_and_sector_are_honoured():
    spheres = synthetic_heap(26.2, height_m=0.25, r_range_m=(0.006, 0.012), noise_m=0.005,
                             axis_xy=(0.3, -0.2), sector_deg=(90.0, 180.0), seed=4)
    fit = repose_angle(spheres, axis_xy=(0.3, -0.2), sector_deg=(90.0, 180.0),
                       toe_height_m=0.024)
    assert fit.angle_deg == pytest.approx(26.2, abs=1.0)
    # measured about the wrong corner, the same spheres give no such slope
    wrong = repose_angle(spheres, axis_xy=(0.0, 0.0), sector_deg=(0.0, 90.0), toe_height_m=0.024)
    assert abs(wrong.angle_deg - 26.2) > 3.0 or wrong.collapsed


def test_a_single_layer_is_no_heap():
    rng = np.random.default_rng(0)
    r = 0.02
    xy = rng.uniform(0.0, 0.5, size=(60, 2))
    spheres = np.column_stack([xy, np.full(60, r), np.full(60, r)])
    fit = repose_angle(spheres, toe_height_m=2 * r)
    assert fit.collapsed and fit.angle_deg == 0.0


def test_height_field_is_the_top_of_the_highest_sphere():
    spheres = np.array([[0.0, 0.0, 0.1, 0.05], [0.0, 0.0, 0.02, 0.02]])
    edges = np.linspace(-0.1, 0.1, 41)
    h = height_field(spheres, edges, edges)
    assert h.max() == pytest.approx(0.15, abs=1e-3)
    assert h[0, 0] == 0.0                                   # a corner cell: bare plate
    centre = h[20, 20]
    assert centre == pytest.approx(0.1 + math.sqrt(0.05 ** 2 - 2 * 0.0025 ** 2), abs=1e-6)


@pytest.mark.parametrize("kw,name", [({"toe_height_m": 0.0}, "toe_height_m"),
                                     ({"quantile": 1.5}, "quantile"),
                                     ({"sector_deg": (10.0, 10.0)}, "sector_deg"),
                                     ({"n_sectors": 0}, "n_sectors")])
def test_bad_measurement_arguments_name_the_parameter(kw, name):
    spheres = synthetic_heap(26.2, seed=0)
    with pytest.raises(FlumeInputError) as err:
        repose_angle(spheres, **kw)
    assert name in str(err.value)


def test_spheres_must_be_an_n_by_4_array():
    with pytest.raises(FlumeInputError, match="spheres"):
        repose_angle(np.zeros((5, 3)))


def _heap_run_dir(path, spheres, seed):
    """A heap run directory as the heap experiment leaves it: its final spheres (a LIGGGHTS
    ``dump custom`` frame) and a manifest with the median stone size."""
    import json

    path.mkdir()
    n = len(spheres)
    rows = "\n".join(f"{i + 1} {x:.6f} {y:.6f} {z:.6f} {r:.6f}"
                     for i, (x, y, z, r) in enumerate(spheres))
    (path / "final_particles.txt").write_text(
        f"ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n{n}\nITEM: BOX BOUNDS ff ff ff\n"
        f"-1 1\n-1 1\n0 1\nITEM: ATOMS id x y z radius\n{rows}\n")
    (path / "manifest.json").write_text(json.dumps(
        {"median_d_eq_m": 0.024, "parameters": {"seed": seed}}))
    return path


def test_every_measuring_method_reads_a_cone_near_its_slope(tmp_path):
    """postproc.heap_methods on heaps of known slope: the calibration's method within 1 deg,
    every other method (another fit, envelope, face or toe) within 4 deg, and the summary
    the methods' mean over the heaps."""
    from postproc.heap_methods import METHODS, main, method_summary, method_table

    dirs = [_heap_run_dir(tmp_path / f"heap-{s}", synthetic_heap(
        26.2, height_m=0.25, r_range_m=(0.006, 0.012), noise_m=0.005, seed=s), s)
        for s in range(3)]
    table = method_table(dirs)
    assert len(table) == 3 * len(METHODS)
    summary = method_summary(table).set_index("method")
    assert summary.iloc[0]["mean_deg"] == pytest.approx(26.2, abs=1.0)
    assert (summary["mean_deg"] - 26.2).abs().max() < 4.0
    assert (summary["n"] == 3).all()
    assert main([str(d) for d in dirs] + ["--out", str(tmp_path / "m.csv")]) == 0
    assert (tmp_path / "m_summary.csv").exists()
