"""Rock clusters of Table 1 (liggghts_flume.rocks): fast, no LIGGGHTS.

Tolerances stated here:
* count exact; total mass to 1e-12 relative;
* Cu and Cc of the generated stones and of the templated cluster to 1e-6 relative of Table 1;
* clump sphere-union volume within 1 % of the mesh volume (volume matched), inscribed packing
  between -40 % and 0 %; symmetric difference below 20 %;
* spheres inside the mesh offset by the reported protrusion (at most 6 % of d_eq).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import trimesh

from liggghts_flume.errors import FlumeInputError
from liggghts_flume.rocks import (CLUSTERS, ClusterSpec, build_cluster, cluster_spec, generate_shapes,
                                  generate_stone_sizes, gradation_coefficients, gradation_report,
                                  load_shape_file, pack_spheres)

RHO = 2600.0
NAMES = ("C1", "C2")
REPS = ("spheres", "clumps")


@pytest.fixture(scope="module")
def clusters():
    return {(n, r): build_cluster(n, r, seed=1) for n in NAMES for r in REPS}


# --- Table 1 ---------------------------------------------------------------

def test_table1_values():
    c1, c2 = CLUSTERS["C1"], CLUSTERS["C2"]
    assert (c1.n_stones, c1.mass_kg, c1.mean_diameter_m, c1.cu, c1.cc) == (53, 8.0, 0.051, 1.6, 1.0)
    assert (c2.n_stones, c2.mass_kg, c2.mean_diameter_m, c2.cu, c2.cc) == (99, 13.0, 0.053, 1.5, 0.9)
    for s in (c1, c2):
        assert s.density_kg_m3 == 2600.0 and (s.d_min_m, s.d_max_m) == (0.03, 0.09)
    assert c1.mean_volume_diameter_m == pytest.approx(0.0480, abs=1e-4)   # PAPER-NOTES


def test_unknown_cluster_lists_choices():
    with pytest.raises(FlumeInputError) as e:
        cluster_spec("C3")
    assert "'C1'" in str(e.value) and "'C2'" in str(e.value) and e.value.parameter == "cluster"
    with pytest.raises(FlumeInputError):
        build_cluster("c3", "spheres", 1)


@pytest.mark.parametrize("kw", [{"mass_kg": 0.0}, {"mass_kg": -8.0}, {"n_stones": 0}, {"n_stones": -3},
                                {"mass_kg": float("nan")}, {"n_stones": 2.5}])
def test_non_positive_mass_or_count(kw):
    args = {"name": "X", "n_stones": 53, "mass_kg": 8.0} | kw
    with pytest.raises(FlumeInputError):
        ClusterSpec(**args)


def test_bad_arguments():
    with pytest.raises(FlumeInputError):
        build_cluster("C1", "cubes", 1)
    with pytest.raises(FlumeInputError):
        build_cluster("C1", "spheres", -1)
    with pytest.raises(FlumeInputError):
        build_cluster("C1", "clumps", 1, spheres_per_clump=0)
    with pytest.raises(FlumeInputError):   # 20 shapes x 3 classes > 53 stones
        build_cluster("C1", "spheres", 1, n_shapes=20)
    with pytest.raises(FlumeInputError):   # mean stone too big for 3-9 cm
        ClusterSpec("X", n_stones=2, mass_kg=20.0)


# --- gradation -------------------------------------------------------------

@pytest.mark.parametrize("name", NAMES)
def test_generator_count_mass_range_gradation(name):
    spec = CLUSTERS[name]
    d = generate_stone_sizes(name, seed=1)
    assert len(d) == spec.n_stones
    assert RHO * math.pi / 6 * np.sum(d ** 3) == pytest.approx(spec.mass_kg, rel=1e-12)
    assert d.min() >= 0.030 and d.max() <= 0.090
    cu, cc = gradation_coefficients(d)
    assert cu == pytest.approx(spec.cu, rel=1e-6) and cc == pytest.approx(spec.cc, rel=1e-6)
    # the mean d_eq is below Table 1's average diameter: it cannot be d_eq (see gradation.py)
    assert d.mean() < spec.mean_volume_diameter_m < spec.mean_diameter_m


@pytest.mark.parametrize("seed", [0, 2, 7, 12345])
def test_generator_other_seeds(seed):
    for name in NAMES:
        spec = CLUSTERS[name]
        d = generate_stone_sizes(name, seed)
        cu, cc = gradation_coefficients(d)
        assert len(d) == spec.n_stones and d.min() >= 0.03 and d.max() <= 0.09
        assert cu == pytest.approx(spec.cu, rel=1e-6) and cc == pytest.approx(spec.cc, rel=1e-6)


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("rep", REPS)
def test_cluster_count_mass_and_sizes(clusters, name, rep):
    c, spec = clusters[(name, rep)], CLUSTERS[name]
    assert c.n_stones == spec.n_stones
    assert c.total_mass_kg == pytest.approx(spec.mass_kg, rel=1e-12)
    assert all(t.count >= 1 for t in c.templates)
    assert all(0.030 <= t.d_eq_m <= 0.090 for t in c.templates)
    d = [t.d_eq_m for t in c.templates]
    cu, cc = gradation_coefficients(d, [t.count for t in c.templates])
    assert cu == pytest.approx(spec.cu, rel=1e-6) and cc == pytest.approx(spec.cc, rel=1e-6)
    assert c.n_templates == 12 and len({t.name for t in c.templates}) == 12


def test_gradation_report(clusters):
    df = gradation_report(clusters[("C1", "clumps")])
    assert list(df.columns) == ["table1", "stones_d_eq", "templates_d_eq", "templates_caliper"]
    assert {"n_stones", "total_mass_kg", "d_min_cm", "d_max_cm", "d_mean_cm", "Cu", "Cc"} <= set(df.index)
    assert df.loc["n_stones"].tolist() == [53, 53, 53, 53]
    assert df.loc["total_mass_kg"].tolist() == pytest.approx([8.0] * 4, rel=1e-12)
    assert df.loc["Cu", "templates_d_eq"] == pytest.approx(1.6, rel=1e-6)
    # the shaped stones' caliper size exceeds d_eq
    assert df.loc["d_mean_cm", "templates_caliper"] > df.loc["d_mean_cm", "templates_d_eq"]
    by_name = gradation_report("C2", seed=1)
    assert by_name.loc["n_stones", "stones_d_eq"] == 99
    assert by_name.loc["Cc", "stones_d_eq"] == pytest.approx(0.9, rel=1e-6)


# --- reproducibility -------------------------------------------------------

def test_same_seed_same_cluster(clusters):
    for rep in REPS:
        again = build_cluster("C1", rep, seed=1)
        assert again == clusters[("C1", rep)]
        assert all(np.array_equal(a.spheres, b.spheres) for a, b in zip(again.templates, clusters[("C1", rep)].templates))


def test_different_seed_different_cluster(clusters):
    other = build_cluster("C1", "spheres", seed=2)
    assert other != clusters[("C1", "spheres")]
    assert not np.array_equal(generate_stone_sizes("C1", 1), generate_stone_sizes("C1", 2))
    a, b = generate_shapes(4, 1), generate_shapes(4, 2)
    assert all(not np.allclose(x.mesh.vertices, y.mesh.vertices) for x, y in zip(a, b))


# --- shapes ----------------------------------------------------------------

def test_at_least_four_distinct_shapes(clusters):
    for name in NAMES:
        c = clusters[(name, "clumps")]
        assert len({t.shape_id for t in c.templates}) >= 4
        axes = np.array([s.axes for s in c.shapes])
        assert len(c.shapes) >= 4 and len(np.unique(np.round(axes, 6), axis=0)) == len(c.shapes)
        for s in c.shapes:
            m = s.mesh
            assert m.is_watertight and m.volume > 0
            assert m.volume == pytest.approx(math.pi / 6, rel=1e-9)
            assert np.allclose(m.center_mass, 0, atol=1e-9)
            assert m.volume > 0.95 * m.convex_hull.volume          # convex-ish
            a, b, cc = s.axes
            assert 0.5 <= b / a <= 1.0 and 0.4 <= cc / b <= 1.0    # river-gravel ratios, noise included


# --- clumps: mass, inertia, geometry ---------------------------------------

@pytest.mark.parametrize("name", NAMES)
def test_clump_mass_and_inertia_from_mesh(clusters, name):
    for t in clusters[(name, "clumps")].templates:
        m = trimesh.Trimesh(t.mesh.vertices, t.mesh.faces)
        m.density = RHO
        assert t.volume_m3 == pytest.approx(m.volume, rel=1e-12)
        assert t.mass_kg == pytest.approx(m.volume * RHO, rel=1e-12)
        assert t.volume_m3 == pytest.approx(math.pi / 6 * t.d_eq_m ** 3, rel=1e-9)
        assert np.allclose(t.inertia_kg_m2, m.moment_inertia, rtol=1e-10, atol=1e-18)
        assert np.allclose(m.center_mass, 0.0, atol=1e-9 * t.d_eq_m)   # template origin = mesh COM
        assert np.all(np.linalg.eigvalsh(t.inertia_kg_m2) > 0)
        assert np.allclose(t.inertia_kg_m2, t.inertia_kg_m2.T)
        # principal frame: the products of inertia are exactly 0, not CPU-dependent round-off
        assert np.count_nonzero(t.inertia_kg_m2 - np.diag(np.diag(t.inertia_kg_m2))) == 0


def test_principal_frame_inertia_drops_round_off_only():
    from liggghts_flume.rocks.templates import principal_frame_inertia

    box = trimesh.creation.box(extents=(0.1, 0.06, 0.03))
    box.density = RHO
    tilted = box.copy()
    tilted.apply_transform(trimesh.transformations.rotation_matrix(0.3, (1.0, 1.0, 0.0)))
    real = np.asarray(tilted.moment_inertia)            # products of inertia 0.9-6 % of the trace
    assert np.array_equal(principal_frame_inertia(real), real)
    noisy = np.diag([8e-5, 1.4e-4, 1.7e-4]) + 3.5e-21 * (np.ones((3, 3)) - np.eye(3))
    assert np.array_equal(principal_frame_inertia(noisy), np.diag([8e-5, 1.4e-4, 1.7e-4]))


@pytest.mark.parametrize("name", NAMES)
def test_clump_spheres_inside_mesh_and_volume_error(clusters, name):
    for t in clusters[(name, "clumps")].templates:
        r = t.spheres[:, 3]
        assert 10 <= t.n_spheres <= 16
        assert r.min() >= 0.3 * r.max()
        inside = trimesh.proximity.signed_distance(t.mesh, t.spheres[:, :3])   # > 0 inside
        assert np.all(inside > 0)
        assert np.all(r - inside <= t.max_protrusion_m + 1e-9 * t.d_eq_m)
        assert 0 <= t.max_protrusion_m <= 0.06 * t.d_eq_m
        assert abs(t.volume_error) < 0.01
        assert t.shape_error < 0.20
        assert np.linalg.norm(t.union_centroid_m) < 0.03 * t.d_eq_m


def test_inscribed_packing_and_more_spheres():
    shape = generate_shapes(1, seed=1)[0]
    pk = pack_spheres(shape.mesh, 12, match_volume=False)
    inside = trimesh.proximity.signed_distance(shape.mesh, pk.spheres[:, :3])
    assert np.all(pk.spheres[:, 3] <= inside + 1e-9)
    assert pk.radius_offset == 0.0 and -0.40 < pk.volume_error < 0.0
    more = pack_spheres(shape.mesh, 30, match_volume=False)
    assert len(more.spheres) > len(pk.spheres)
    assert more.volume_error > pk.volume_error
    assert more.spheres[:, 3].min() >= 0.3 * more.spheres[:, 3].max()


def test_templates_table(clusters):
    c = clusters[("C2", "clumps")]
    tab = c.templates_table()
    assert len(tab) == c.n_templates and tab["count"].sum() == 99
    assert {"count", "spheres", "mass_kg", "volume_error"} <= set(tab.columns)
    assert (tab["count"] * tab["mass_kg"]).sum() == pytest.approx(13.0, rel=1e-12)
    assert c.n_spheres_total == int((tab["count"] * tab["spheres"]).sum())


def test_liggghts_keywords(clusters):
    t = clusters[("C1", "clumps")].templates[0]
    kw = t.liggghts_mass_inertia().split()
    assert kw[0] == "mass" and float(kw[1]) == pytest.approx(t.mass_kg, rel=1e-9)
    assert kw[2] == "inertia_tensor" and kw[-1] == "use_density" and len(kw) == 10
    i = t.inertia_kg_m2
    assert [float(x) for x in kw[3:9]] == pytest.approx([i[0, 0], i[0, 1], i[0, 2], i[1, 1], i[1, 2], i[2, 2]],
                                                         rel=1e-9, abs=1e-30)


# --- spheres ---------------------------------------------------------------

def test_sphere_templates_analytic(clusters):
    for name in NAMES:
        for t in clusters[(name, "spheres")].templates:
            assert t.spheres.shape == (1, 4) and np.all(t.spheres[0, :3] == 0)
            r = t.spheres[0, 3]
            assert 2 * r == pytest.approx(t.d_eq_m)
            assert t.mass_kg == pytest.approx(RHO * 4 / 3 * math.pi * r ** 3, rel=1e-12)
            assert np.allclose(t.inertia_kg_m2, np.eye(3) * 0.4 * t.mass_kg * r * r)
            assert t.volume_error == 0.0 and t.mesh is None
    # both representations: same templates, counts and masses
    s, c = clusters[("C1", "spheres")], clusters[("C1", "clumps")]
    assert [(t.name, t.count) for t in s.templates] == [(t.name, t.count) for t in c.templates]
    assert [t.mass_kg for t in s.templates] == pytest.approx([t.mass_kg for t in c.templates], rel=1e-9)


# --- files -----------------------------------------------------------------

@pytest.mark.parametrize("rep", REPS)
def test_write_sphere_files(clusters, tmp_path, rep):
    c = clusters[("C2", rep)]
    paths = c.write_sphere_files(tmp_path / "spheres")
    assert len(paths) == c.n_templates
    for p, t in zip(paths, c.templates):
        text = p.read_text()
        assert "," not in text
        rows = [line.split() for line in text.splitlines() if line.strip()]
        assert len(rows) == t.n_spheres and all(len(r) == 4 for r in rows)
        vals = np.array([[float(x) for x in r] for r in rows])
        assert np.allclose(vals, t.spheres, rtol=1e-8, atol=0)


def test_user_stl(tmp_path):
    stone = trimesh.creation.icosphere(subdivisions=3)
    stone.apply_scale([30.0, 22.0, 15.0])          # millimetres: units do not matter
    stone.apply_translation([5.0, -3.0, 2.0])
    path = tmp_path / "my stone.stl"
    stone.export(path)
    c = build_cluster("C1", "clumps", 1, shape_files=[path])
    assert c.n_stones == 53 and c.total_mass_kg == pytest.approx(8.0, rel=1e-12)
    assert c.shapes[0].source == str(path) and c.n_templates == 3
    for t in c.templates:
        assert t.mass_kg == pytest.approx(RHO * t.mesh.volume, rel=1e-12)
        ext = np.sort(t.mesh.extents)[::-1]
        assert ext / ext[0] == pytest.approx([1.0, 22 / 30, 15 / 30], rel=0.02)
    s = load_shape_file(path)
    assert s.mesh.volume == pytest.approx(math.pi / 6, rel=1e-9)


def test_bad_stl_files(tmp_path):
    box = trimesh.creation.box([1.0, 2.0, 3.0])
    holed = trimesh.Trimesh(box.vertices, box.faces[:-1])
    p_open = tmp_path / "open_box.stl"
    holed.export(p_open)
    with pytest.raises(FlumeInputError, match="open_box.stl.*watertight"):
        load_shape_file(p_open)
    with pytest.raises(FlumeInputError, match="open_box.stl"):
        build_cluster("C1", "clumps", 1, shape_files=[p_open])

    inverted = box.copy()
    inverted.invert()
    p_inv = tmp_path / "inverted.stl"
    inverted.export(p_inv)
    with pytest.raises(FlumeInputError, match="inverted.stl.*positive volume"):
        load_shape_file(p_inv)

    p_junk = tmp_path / "junk.stl"
    p_junk.write_bytes(b"this is not an STL file\x00\x01\x02")
    with pytest.raises(FlumeInputError, match="junk.stl"):
        load_shape_file(p_junk)
    with pytest.raises(FlumeInputError, match="missing.stl"):
        load_shape_file(tmp_path / "missing.stl")


@pytest.mark.parametrize("n", [1, 2, 5])
def test_reduced_cluster(n):
    """Few-stone clusters (quick runs): exact count and mass; Cu/Cc only when >= 3 stones."""
    import dataclasses
    import warnings

    spec = CLUSTERS["C1"]
    small = dataclasses.replace(spec, name=f"C1-{n}", n_stones=n, mass_kg=spec.mass_kg * n / spec.n_stones)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        c = build_cluster(small, "spheres", 1, n_shapes=max(1, n // 2), size_classes=1)
    assert c.n_stones == n and c.total_mass_kg == pytest.approx(small.mass_kg, rel=1e-12)
    assert all(0.03 <= t.d_eq_m <= 0.09 and t.count >= 1 for t in c.templates)
