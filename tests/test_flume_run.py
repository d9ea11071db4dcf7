"""A real LIGGGHTS flume run on a reduced case (about a minute), and what it must show."""

import dataclasses
import shutil

import numpy as np
import pytest

from liggghts_flume.contact import ContactModel
from liggghts_flume.experiments.flume import run_flume
from liggghts_flume.runstore import RunStore
from postproc.readers import ReadError, read_wall_contacts
from postproc.run import FlumeRunResult
from postproc.statics import resting_load
from postproc.summary import flume_summary

from .flume_cases import reduced_scenario

pytestmark = [pytest.mark.liggghts,
              pytest.mark.skipif(shutil.which("liggghts") is None,
                                 reason="LIGGGHTS not installed (make system-deps)")]


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    store = RunStore(tmp_path_factory.mktemp("runs"))
    # Table 6 explicitly: the machinery checks must not depend on inputs/calibrated.toml
    # (with its clump rolling friction of 0.76 these stones stop before the wall).  30 steps per
    # shortest contact and a 0.8 s quench, not the defaults (10, 0.3 s), so that most of the
    # deposit is at rest for the statics check: after 0.3 s two or three of the six stones still
    # rolled at 3-8 cm/s, after 0.8 s at most one at 1.3-1.7 cm/s (runs of 2026-12-15)
    base = reduced_scenario(contact=ContactModel(timestep_safety=30.0))
    scenario = base.replace(control=dataclasses.replace(base.control, quench_time_s=0.8))
    record = run_flume(scenario, store=store, progress=False)
    return scenario, store, record, FlumeRunResult(record.path)


def test_every_stone_inserted_and_none_lost(finished):
    scenario, _, record, _ = finished
    m = record.manifest
    assert m["n_stones_inserted"] == scenario.n_stones == 6
    assert m["n_spheres_inserted"] == m["n_spheres_expected"]
    assert m["n_spheres_final"] == m["n_spheres_inserted"]
    assert m["n_stones_lost"] == 0


def test_the_door_opened_downstream_and_out_of_the_way(finished):
    scenario, _, record, _ = finished
    flume = scenario.flume
    closed = flume.parts()["door"].centroid
    opened = np.array(record.manifest["door_reference_point_final"])
    assert (opened - closed) @ flume.downslope_unit > 0.1          # swung downslope
    assert opened[1] == pytest.approx(-flume.width_m / 2 - 0.01, abs=2e-3)  # flat, outside


def test_the_wall_saw_force_and_the_sensor_lowers_the_raw_peak(finished):
    _, _, _, result = finished
    s = flume_summary(result)
    assert s["wall_impulse_Ns"] > 0.05
    assert s["raw_peak_force_N"] > 1.0
    assert 0 < s["impact_force_N"] < s["raw_peak_force_N"]
    # Table 2, C1, 30 deg, x = 0.25 m: tests 30.7, 20.4, 16.2 (printed mean 22.4)
    assert s["measured_mean_N"] == pytest.approx((30.7 + 20.4 + 16.2) / 3)


def test_settled_load_on_the_base_pads_equals_the_weight_resting_on_them(finished):
    _, _, _, result = finished
    pads = [p for p in result.pads if p.startswith("base_pad")]
    load = resting_load(result, pads, window_s=0.0)
    assert load.n_closed_piles >= 1, "no stone came to rest on the base pads only"
    expected = load.closed_weight_N + load.open_pad_force_N
    # measured 0.00-0.03 % off in five runs (quench 0.3 or 0.8 s, 10 or 30 steps, skin 2 or 4 mm)
    assert load.pad_force_N == pytest.approx(expected, rel=0.005)
    assert load.closed_weight_N > 0.5 * load.pad_force_N   # mostly a pure weight comparison


def test_final_mesh_dump_of_a_pad_matches_its_force(finished):
    """pyvista reads LIGGGHTS' legacy VTK mesh dump; per-triangle stress x area sums to the
    pad's total force of the same (last) step."""
    _, _, _, result = finished
    for pad in ("base_pad_toe", "base_pad_wall"):
        mesh = result.final_pad_mesh(pad)
        assert mesh.n_cells == 2            # the pad's two triangles (cells are binned)
        # 'stresscomponents' is written as the 3-component cell array 'stress' (force / area)
        assert {"stress", "normal_stress_average", "area"} <= set(mesh.cell_data.keys())
        force = (np.asarray(mesh.cell_data["stress"]) *
                 np.asarray(mesh.cell_data["area"])[:, None]).sum(axis=0)
        normal = -(force @ result.pads[pad].normal)
        total = result.normal_force(pad, include_quench=True)[-1]
        assert normal == pytest.approx(total, rel=0.02, abs=0.05)


def test_pad_contacts_are_binned_by_their_point_on_the_pad(finished):
    """'compute wall/gran/local pos' gives the contact point on the mesh: for a sphere on a
    flat pad it is the sphere centre's projection onto the pad, the centre a radius (less the
    overlap) off it; every pad contact falls in a cell, and the cells carry the pads' load."""
    from postproc.readers import read_dump_custom

    _, _, _, result = finished
    walls = read_wall_contacts(result.path / "final_walls.txt")
    walls = walls[walls["step"] == walls["step"].max()]
    atoms = read_dump_custom(result.path / "final_particles.txt")
    atoms = atoms[atoms["step"] == atoms["step"].max()].set_index("id")
    seen = 0
    for name, info in result.pads.items():
        c = walls[walls["mesh"] == info.mesh_index]
        seen += len(c)
        point = c[["px", "py", "pz"]].to_numpy()
        centre = atoms.loc[c["atom"].astype(int), ["x", "y", "z"]].to_numpy()
        radius = atoms.loc[c["atom"].astype(int), "radius"].to_numpy()
        height = (centre - info.origin) @ info.normal
        assert np.allclose(centre - np.outer(height, info.normal), point, atol=1e-6)
        assert ((height <= radius) & (height > 0.99 * radius)).all()
        assert (info.cells_of(c, name) >= 0).all()
        snap_t, cells = result.cell_snapshots(name)
        contacts = result.contacts[result.contacts["mesh"] == info.mesh_index]
        total = (contacts[["fx", "fy", "fz"]].to_numpy() @ info.normal).sum()
        assert cells.sum() == pytest.approx(total)
        assert cells.shape == (snap_t.size, 256)
    assert seen > 0, "no stone rests on a pad in the final state"


def test_a_finished_run_is_reused_not_recomputed(finished):
    scenario, store, record, _ = finished
    again = run_flume(scenario, store=store, progress=False)
    assert again.path == record.path
    assert again.manifest["created_utc"] == record.manifest["created_utc"]


def test_forces_are_totalled_for_every_part_but_the_sheet(finished):
    _, _, _, result = finished
    parts = result.mesh_names
    recorded = {c[:-2] for c in result.forces_all.columns if c[-2:] in ("_1", "_2", "_3")}
    assert "sheet" in parts and recorded == set(parts) - {"sheet"}
    with pytest.raises(ReadError, match="did not total the force on part 'sheet'"):
        result.normal_force("sheet")
    # the stones still touch it: its contacts are dumped with the pads'
    raw = read_wall_contacts(result.path / "contacts.txt")
    assert (raw["mesh"].astype(int) == parts.index("sheet")).sum() > 10


def test_one_particle_frame_is_the_nearest_frame_of_the_whole_dump(finished):
    _, _, _, result = finished
    every = result.particles
    times = np.unique(every["t_s"].to_numpy())
    target = 0.5 * (times[2] + times[3]) - 1e-9          # just nearer the third frame
    frame = result.particle_frame(target)
    expected = every[every["t_s"] == times[2]].reset_index(drop=True)
    assert frame["t_s"].nunique() == 1 and frame["t_s"].iloc[0] == times[2]
    np.testing.assert_array_equal(frame.to_numpy(), expected.to_numpy())


def test_a_reduced_run_is_not_printed_beside_the_full_clusters_lab_value(finished, tmp_path,
                                                                          capsys):
    # issue 13: a 6-stone run printed Table 2's value of the 53-stone cluster beside its own
    from liggghts_flume.cli import main

    _, _, record, _ = finished
    assert main(["plot", str(record.path), "--out", str(tmp_path / "report")]) == 0
    line = capsys.readouterr().out.splitlines()[0]
    assert line.startswith("impact force on the wall (sensed): ")
    assert "a reduced cluster of 6 stones: no lab value to compare" in line
    assert "measured" not in line


def test_force_series_times_come_from_the_steps_not_the_printed_digits(finished):
    """forces.txt prints t with 6 significant digits; the series' times are the step's, the
    mean time of each box-car interval, within that rounding of the printed ones."""
    _, _, _, result = finished
    from postproc.readers import read_ave_time

    t = result.forces_all["t_s"].to_numpy()
    printed = read_ave_time(result.path / "forces.txt")["t_release"].to_numpy()
    widths = np.diff(t)
    assert np.allclose(widths, widths[0], rtol=1e-9, atol=0)
    assert widths[0] == pytest.approx(round(widths[0] / result.dt_s) * result.dt_s, rel=1e-9)
    assert np.all(np.abs(t - printed) <= 5e-6 * np.maximum(np.abs(printed), 1e-3))
