"""Stone shapes of issue 26: the faceted generator, the rounded-v1 generator kept as it was,
the shape descriptors and the validation of every shape parameter (fast tier)."""

import math

import numpy as np
import pytest
import trimesh

from liggghts_flume.errors import FlumeInputError
from liggghts_flume.rocks import build_cluster, generate_shapes
from liggghts_flume.rocks.descriptors import descriptors_table, mesh_descriptors, zingg_class
from liggghts_flume.rocks.shapes import StoneShape, shape_dict, stone_shape


def test_a_cubes_descriptors_are_the_textbook_values():
    d = mesh_descriptors(trimesh.creation.box((1.0, 1.0, 1.0)))
    assert d["wadell_sphericity"] == pytest.approx(math.pi ** (1 / 3) * 6 ** (2 / 3) / 6)
    assert d["wadell_sphericity"] == pytest.approx(0.806, abs=1e-3)
    assert d["edge_angularity_deg"] == pytest.approx(90.0)
    assert d["sharp_edge_fraction"] == pytest.approx(1.0)       # face diagonals are no edges
    assert d["convexity"] == pytest.approx(1.0)
    assert d["zingg_class"] == "spheroid"


def test_a_smooth_ball_has_no_edges_and_sphericity_one():
    d = mesh_descriptors(trimesh.creation.icosphere(subdivisions=4))
    assert d["wadell_sphericity"] == pytest.approx(1.0, abs=3e-3)
    assert d["sharp_edge_fraction"] == 0.0 and d["edge_angularity_deg"] == 0.0


def test_a_box_of_known_axes_is_in_its_zingg_class():
    d = mesh_descriptors(trimesh.creation.box((1.0, 0.5, 0.2)))
    assert d["b_over_a"] == pytest.approx(0.5) and d["c_over_b"] == pytest.approx(0.4)
    assert d["krumbein_sphericity"] == pytest.approx((0.5 * 0.2) ** (1 / 3))
    assert d["corey_shape_factor"] == pytest.approx(0.2 / math.sqrt(0.5))
    assert d["zingg_class"] == "blade"
    assert [zingg_class(*p) for p in ((0.8, 0.8), (0.8, 0.5), (0.5, 0.8), (0.5, 0.5))] == [
        "spheroid", "disc", "rod", "blade"]


def test_faceted_stones_are_reproducible_watertight_normalised_and_angular():
    a = generate_shapes(4, 3, StoneShape(vertices=10))
    b = generate_shapes(4, 3, StoneShape(vertices=10))
    assert [s.key for s in a] == [s.key for s in b]
    assert len({s.key for s in a}) == 4
    for s in a:
        assert s.mesh.is_watertight and s.mesh.is_winding_consistent
        assert s.mesh.volume == pytest.approx(math.pi / 6, rel=1e-9)
        assert np.allclose(s.mesh.center_mass, 0.0, atol=1e-9)
        assert mesh_descriptors(s.mesh)["convexity"] == pytest.approx(1.0)
    # fewer hull points: fewer faces, sharper edges, less spherical
    few = [mesh_descriptors(s.mesh) for s in generate_shapes(4, 3, StoneShape(vertices=8))]
    many = [mesh_descriptors(s.mesh) for s in generate_shapes(4, 3, StoneShape(vertices=200))]
    assert max(d["faces"] for d in few) < min(d["faces"] for d in many)
    assert np.mean([d["wadell_sphericity"] for d in few]) < np.mean(
        [d["wadell_sphericity"] for d in many])
    assert np.mean([d["sharp_edge_fraction"] for d in few]) > np.mean(
        [d["sharp_edge_fraction"] for d in many])


def test_faceted_axis_ratios_stay_in_their_ranges():
    shape = StoneShape(vertices=200, elongation=(0.6, 0.7), flatness=(0.5, 0.6))
    for s in generate_shapes(6, 2, shape):
        d = mesh_descriptors(s.mesh)
        # the hull of points on the ellipsoid, its axes re-found from the inertia: near the draw
        assert 0.55 < d["b_over_a"] < 0.75 and 0.45 < d["c_over_b"] < 0.65


def test_the_rounded_v1_stones_are_the_stones_before_issue_26():
    """Seed 1's stones as the generator of 2026-12-21 made them (main at ac41202): their
    principal extents (the mesh hashes, b4b7b0fe..., also matched on this machine, but their
    last bits follow the CPU's LAPACK path, see templates.principal_frame_inertia)."""
    extents = [[1.473242909, 0.977299776, 0.702258073], [1.282216219, 1.044593592, 0.74583677],
               [1.380745688, 1.050734012, 0.684459489], [1.446875784, 1.19205288, 0.583230416]]
    for shapes in (generate_shapes(4, 1), generate_shapes(4, 1, "rounded-v1")):
        got = [sorted(s.mesh.extents, reverse=True) for s in shapes]
        assert np.allclose(got, extents, rtol=0, atol=2e-9)
    c = build_cluster("C1", "clumps", 1, stone_shape=StoneShape.rounded_v1())
    assert c == build_cluster("C1", "clumps", 1)


@pytest.mark.parametrize("fields, name", [
    ({"vertices": 5}, "vertices"), ({"vertices": 500}, "vertices"),
    ({"vertices": 12.5}, "vertices"), ({"vertices": None}, "vertices"),
    ({"elongation": (0.9, 0.5)}, "elongation"), ({"flatness": (0.0, 0.5)}, "flatness"),
    ({"flatness": "wide"}, "flatness"),
    ({"roughness": 0.5}, "roughness"), ({"overlap": 1.2}, "overlap"),
    ({"min_radius_ratio": -0.1}, "min_radius_ratio"), ({"style": "spiky"}, "style"),
    ({"style": "rounded-v1", "vertices": 12}, "vertices"),
    ({"style": "rounded-v1", "vertices": None, "elongation": (0.5, 0.9)}, "elongation/flatness"),
])
def test_a_bad_shape_parameter_is_named_with_its_value(fields, name):
    with pytest.raises(FlumeInputError) as err:
        StoneShape(**fields)
    assert err.value.parameter == name
    assert "not allowed" in str(err.value)


def test_a_shape_is_given_as_a_table_or_rounded_v1_and_nothing_else():
    s = StoneShape(vertices=16, roughness=0.1)
    assert stone_shape(shape_dict(s)) == s
    assert stone_shape("rounded-v1") == StoneShape.rounded_v1()
    with pytest.raises(FlumeInputError, match="stone_shape"):
        stone_shape({"vertices": 16, "spikes": 3})
    with pytest.raises(FlumeInputError, match="stone_shape"):
        stone_shape(12)


def test_the_clump_follows_the_shapes_overlap_and_radius_ratio():
    base = StoneShape(vertices=12)
    tight = build_cluster("C1", "clumps", 1, stone_shape=base)
    loose = build_cluster("C1", "clumps", 1, stone_shape=base.replace(min_radius_ratio=0.6))
    r_tight = min(float(t.spheres[:, 3].min() / t.spheres[:, 3].max()) for t in tight.templates)
    r_loose = min(float(t.spheres[:, 3].min() / t.spheres[:, 3].max()) for t in loose.templates)
    assert r_tight < 0.6 <= r_loose + 1e-9
    # same stones, same mass: only the spheres differ
    assert tight.total_mass_kg == pytest.approx(loose.total_mass_kg)


def test_the_descriptors_table_has_one_row_per_shape():
    c = build_cluster("C1", "clumps", 1, stone_shape=StoneShape(vertices=12))
    t = descriptors_table(c)
    assert list(t["shape"]) == [1, 2, 3, 4]
    assert (t["spheres"] <= 12).all() and (t["wadell_sphericity"] < 1).all()
    assert {"b_over_a", "c_over_b", "zingg_class", "edge_angularity_deg", "shape_error",
            "bumpiness"} <= set(t.columns)


def test_the_faceted_preset_is_the_shape_its_calibration_file_records():
    """The faceted-v1 clumps' stones are what the heap calibration wrote, read from the file
    (one home: inputs/calibrated-faceted-v1.toml [clumps.heap] stone_shape), at its resolution;
    the default clumps stay the rounded-v1 ones (results/campaign/ was made with them)."""
    from liggghts_flume.calibrated import (calibration_model, data_path, read_calibrated,
                                           stone_shape_file, stone_shape_preset)
    from liggghts_flume.scenario import Scenario

    path = data_path("calibrated-faceted-v1.toml")
    rec = read_calibrated(path)["clumps"]["heap"]
    assert stone_shape_preset("faceted-v1") == stone_shape(dict(rec["stone_shape"]))
    assert rec["calibrated"] in ("stone_shape.vertices", "rolling_friction")
    assert rec["friction"] == 0.38 and rec["rolling_friction"] <= 0.1
    assert stone_shape_file("faceted-v1") == path
    assert stone_shape_file("rounded-v1") is None
    s = Scenario(stone_shape="faceted-v1")
    assert s.stone_shape_spec == stone_shape_preset("faceted-v1")
    assert s.clump_spheres == calibration_model(path)["spheres_per_clump"] == 24
    assert s.contact_model.source.startswith("inputs/calibrated-faceted-v1.toml [clumps]")
    for s in (Scenario(), Scenario(stone_shape="rounded-v1")):
        assert s.stone_shape_spec == StoneShape.rounded_v1()
        assert s.clump_spheres == 12
        assert s.contact_model.source.startswith("inputs/calibrated.toml [clumps]")
    with pytest.raises(FlumeInputError, match="stone_shape"):
        Scenario(stone_shape="angular")
    with pytest.raises(FlumeInputError, match="spheres_per_clump"):     # no calibration of it
        Scenario(stone_shape={"vertices": 30}).clump_spheres


def test_a_shape_heap_plan_checks_its_values():
    from liggghts_flume.calibration import ShapeHeapPlan

    assert ShapeHeapPlan().rolling_friction == 0.0 and len(ShapeHeapPlan().verify_seeds) >= 16
    with pytest.raises(FlumeInputError, match="vertices"):
        ShapeHeapPlan(parameter="vertices", values=(4, 16))
    with pytest.raises(FlumeInputError, match="irregularity"):
        ShapeHeapPlan(values=(0.0, 0.6))
    with pytest.raises(FlumeInputError, match="parameter"):
        ShapeHeapPlan(parameter="colour")
    with pytest.raises(FlumeInputError, match="rolling_friction"):
        ShapeHeapPlan(rolling_friction=0.3)          # the issue's bound: at most 0.1
    with pytest.raises(FlumeInputError, match="base_shape"):
        ShapeHeapPlan(base_shape=StoneShape.rounded_v1())


def test_heap_shape_calibration_refuses_a_file_of_other_stones(tmp_path, capsys):
    from liggghts_flume.cli import main

    assert main(["calibrate", "heap-shape", "--calibration", str(tmp_path / "c.toml")]) == 2
    assert "faceted-v1" in capsys.readouterr().err
