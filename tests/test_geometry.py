"""Flume geometry: dimensions, normals, sheet, pads, door, insertion region, STL files."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import trimesh

from liggghts_flume.errors import FlumeInputError
from liggghts_flume.geometry import DOOR_HINGE_CLEARANCE_M, Flume, mesh_problems
from liggghts_flume.geometry.mesh2d import min_angles_deg

PAPER_ANGLES = (30.0, 45.0, 60.0)
PAPER_OFFSETS = (0.0, 0.25, 0.40, 0.60)


@pytest.fixture(scope="module")
def flume() -> Flume:
    return Flume()


@pytest.fixture(scope="module")
def parts(flume):
    return flume.parts()


def _slope_coords(f: Flume, p):
    """(s up the slope, y, height along n) of points p."""
    p = np.atleast_2d(p)
    return p @ -f.downslope_unit, p[:, 1], p @ f.bed_normal


def _boundary_vertices(mesh):
    e = np.sort(mesh.edges, axis=1)
    uniq, count = np.unique(e, axis=0, return_counts=True)
    return mesh.vertices[np.unique(uniq[count == 1])]


# --- dimensions ---------------------------------------------------------------------------

def test_bed_dimensions_and_toe_at_origin(flume, parts):
    s, y, h = _slope_coords(flume, parts["bed"].vertices)
    assert s.min() == pytest.approx(0.0, abs=1e-12) and s.max() == pytest.approx(1.82)
    assert y.min() == pytest.approx(-0.3) and y.max() == pytest.approx(0.3)
    assert np.abs(h).max() < 1e-12
    assert np.allclose(flume.toe, 0.0)
    assert np.allclose(flume.slope_point(0.0, 0.0), 0.0)
    c45 = math.cos(math.pi / 4)
    assert np.allclose(flume.top_of_slope, [-1.82 * c45, 0, 1.82 * c45])
    assert parts["bed"].area == pytest.approx(1.82 * 0.6)


@pytest.mark.parametrize("angle", [10.0, 30.0, 45.0, 60.0, 75.0])
def test_slope_angle_from_bed_normal(angle):
    f = Flume(slope_angle_deg=angle)
    n = f.parts()["bed"].face_normals.mean(axis=0)
    assert math.degrees(math.acos(n[2])) == pytest.approx(angle)
    assert n[0] > 0   # the slope rises towards -x: its normal leans downstream
    a = math.radians(angle)
    assert np.allclose(f.downslope_unit, [math.cos(a), 0, -math.sin(a)])
    assert np.dot(f.downslope_unit, f.bed_normal) == pytest.approx(0.0, abs=1e-15)


def test_sidewall_heights(flume, parts):
    v = parts["sidewalls"].vertices
    assert set(np.round(v[:, 1], 12)) == {-0.3, 0.3}
    slope = v[v[:, 0] < -0.2]   # well up the slope, beyond the knee
    s, _, h = _slope_coords(flume, slope)
    assert h.min() == pytest.approx(0.0, abs=1e-12) and h.max() == pytest.approx(0.3)
    assert s.max() == pytest.approx(1.82)
    runout = v[v[:, 0] > 0.2]
    assert runout[:, 2].max() == pytest.approx(0.3) and runout[:, 0].max() == pytest.approx(0.9)


@pytest.mark.parametrize("offset", PAPER_OFFSETS)
def test_wall_dimensions_and_offset(offset):
    p = Flume(wall_offset_m=offset).parts()
    v = p["wall_pad"].vertices
    assert np.allclose(v[:, 0], offset)
    assert v[:, 1].min() == pytest.approx(-0.3) and v[:, 1].max() == pytest.approx(0.3)
    assert v[:, 2].min() == pytest.approx(0.0) and v[:, 2].max() == pytest.approx(0.3)
    w = p["wall"].vertices
    assert w[:, 0].min() == pytest.approx(offset) and w[:, 0].max() == pytest.approx(offset + 0.02)
    assert w[:, 2].max() == pytest.approx(0.3)


# --- normals and mesh validity ------------------------------------------------------------

@pytest.mark.parametrize("angle", PAPER_ANGLES)
@pytest.mark.parametrize("offset", PAPER_OFFSETS)
def test_every_part_valid_and_facing_the_flow(angle, offset):
    f = Flume(slope_angle_deg=angle, wall_offset_m=offset)
    parts, normals = f.parts(), f.part_normals()
    for name, mesh in parts.items():
        assert mesh_problems(mesh, normals[name]) == [], name
    a = math.radians(angle)
    n = np.array([math.sin(a), 0, math.cos(a)])
    assert np.allclose(normals["bed"], n) and np.allclose(normals["sheet"], n)
    assert np.allclose(normals["runout_base"], [0, 0, 1])
    assert np.allclose(normals["wall_pad"], [-1, 0, 0])
    assert np.dot(normals["door"], f.downslope_unit) == pytest.approx(-1.0)   # up-slope
    assert np.dot(normals["box"], f.downslope_unit) == pytest.approx(1.0)     # downslope
    for pad in f.pad_names:
        if pad != "wall_pad":
            assert np.allclose(normals[pad], [0, 0, 1])
    # sidewalls face inwards
    sw = parts["sidewalls"]
    y = sw.triangles_center[:, 1]
    assert np.allclose(sw.face_normals[y < 0], [0, 1, 0])
    assert np.allclose(sw.face_normals[y > 0], [0, -1, 0])
    # the wall body faces out of the body
    wall = parts["wall"]
    centre = np.array([offset + 0.01, 0.0, 0.15])
    assert (np.einsum("ij,ij->i", wall.face_normals, wall.triangles_center - centre) > 0).all()


# --- perforated sheet ---------------------------------------------------------------------

def test_hole_count_and_lattice(flume):
    assert flume.n_holes == 202   # the paper's count (see geometry/sheet.py for the layout)
    c = flume.hole_centres()
    d = np.linalg.norm(c[:, None] - c[None], axis=2)
    np.fill_diagonal(d, np.inf)
    assert d.min() == pytest.approx(0.08)
    six = (np.abs(d - 0.08) < 1e-9).sum(axis=1)
    assert six.max() == 6 and (six == 6).sum() > 100   # a triangular lattice inside
    s, y, h = _slope_coords(flume, c)
    assert np.allclose(h, 0.0015)
    assert s.min() >= 0.025 and s.max() <= 1.82 - 0.025   # whole holes along the slope
    assert np.abs(y).max() < 0.3                           # centres inside the width


def test_hole_diameter_and_rim(flume, parts):
    rim = _boundary_vertices(parts["sheet"])
    c = flume.hole_centres()
    d = np.linalg.norm(rim[:, None] - c[None], axis=2)
    near = d < 0.03
    r_max = np.where(near, d, 0).max(axis=0)
    assert np.allclose(r_max, 0.025)   # polygon vertices on the 5 cm circle
    assert d[near].min() >= 0.025 * math.cos(math.pi / 8) - 1e-12
    on_circle = (np.abs(d - 0.025) < 1e-9).sum(axis=0)
    whole = np.abs(c[:, 1]) + 0.025 < 0.3
    assert (on_circle[whole] == 8).all()


def test_sheet_is_lean_without_slivers(parts):
    sheet = parts["sheet"]
    assert len(sheet.faces) <= 4000
    assert min_angles_deg(sheet.vertices, sheet.faces).min() >= 20.0
    ends = sheet.vertices[sheet.edges]
    edges = np.linalg.norm(ends[:, 0] - ends[:, 1], axis=1)
    assert edges.min() > 1e-3


def test_sheet_area_and_position(flume, parts):
    sheet = parts["sheet"]
    octagon = 2 * math.sqrt(2) * 0.025 ** 2
    expected = 1.82 * 0.6 - 202 * octagon
    clipped = sheet.area - expected   # rims of the outer columns run 0.2 mm under the sidewalls
    assert 0 < clipped < 1e-3
    _, _, h = _slope_coords(flume, sheet.vertices)
    assert np.allclose(h, 0.0015)


def test_smooth_bed_has_no_sheet():
    f = Flume(bed="smooth")
    assert "sheet" not in f.parts() and f.n_holes == 0 and len(f.hole_centres()) == 0
    assert f.case_name == "a45_x0.00_smooth"


# --- pads ---------------------------------------------------------------------------------

@pytest.mark.parametrize("offset", [0.15, 0.25, 0.60])
def test_pads_grid_and_cell_mapping(offset):
    f = Flume(wall_offset_m=offset)
    parts = f.parts()
    rng = np.random.default_rng(3)
    for name in f.pad_names:
        lay, mesh = f.pad_layout(name), parts[name]
        # LIGGGHTS meshes the pad as one rectangle of two triangles; the cells are binned
        assert lay.n == 16 and lay.n_cells == 256 and len(mesh.faces) == 2
        assert mesh.area == pytest.approx(lay.size_u_m * lay.size_v_m)
        assert lay.cell_centres.shape == (256, 3) and lay.cell_areas.shape == (256,)
        cells = lay.cell_mesh()
        assert len(cells.faces) == 512
        assert np.array_equal(lay.triangle_cell, np.repeat(np.arange(256), 2))
        # in the cell mesh cell k owns triangles 2k and 2k+1, cells in row-major order
        assert np.array_equal(lay.cell_index(cells.triangles_center), lay.triangle_cell)
        assert np.array_equal(lay.contact_cell(cells.triangles_center), lay.triangle_cell)
        assert lay.cell_areas.sum() == pytest.approx(mesh.area)
        assert np.allclose(cells.face_normals, mesh.face_normals[0])
        # random points on the pad land in the cell computed by hand
        fu, fv = rng.random(2000), rng.random(2000)
        pts = (lay.origin + np.outer(fu * lay.size_u_m, lay.axis_u)
               + np.outer(fv * lay.size_v_m, lay.axis_v))
        expect = np.floor(fv * 16).astype(int) * 16 + np.floor(fu * 16).astype(int)
        assert np.array_equal(lay.cell_index(pts), expect)
        assert np.array_equal(lay.contact_cell(pts), expect)
        # and off the pad: -1; a stone centre a radius off the plane still maps
        before = pts - (0.5 * lay.size_u_m + 1e-6) * lay.axis_u
        assert (lay.cell_index(before)[fu < 0.5] == -1).all()
        lifted = pts + 0.04 * lay.normal
        assert np.array_equal(lay.cell_index(lifted), expect)
        assert (lay.cell_index(lifted, max_distance_m=0.01) == -1).all()
        # a contact point is on the mesh: rounded just past an edge it is the edge cell,
        # farther off (or off the plane) it is not this pad's
        corners = lay.origin + np.array([[0, 0], [1, 0], [0, 1], [1, 1]]) @ np.vstack(
            [lay.size_u_m * lay.axis_u, lay.size_v_m * lay.axis_v])
        out = corners + 1e-9 * (np.sign([[-1, -1], [1, -1], [-1, 1], [1, 1]]) @ np.vstack(
            [lay.axis_u, lay.axis_v]))
        assert lay.contact_cell(out).tolist() == [0, 15, 240, 255]
        assert (lay.contact_cell(before)[fu < 0.5] == -1).all()
        assert (lay.contact_cell(lifted) == -1).all()
        d = lay.to_dict()
        assert d["n"] == 16 and d["cells_by"] == "contact_point" and "triangle_cell" not in d


def test_pad_lengths_follow_the_wall():
    f = Flume(wall_offset_m=0.40)
    toe, wall = f.pad_layout("base_pad_toe"), f.pad_layout("base_pad_wall")
    assert toe.origin[0] == pytest.approx(0.0) and toe.size_u_m == pytest.approx(0.10)
    assert wall.origin[0] + wall.size_u_m == pytest.approx(0.40)
    assert wall.size_u_m == pytest.approx(0.10)
    short = Flume(wall_offset_m=0.15)   # too short for two 0.10 m pads: offset/2 each
    assert short.pad_layout("base_pad_toe").size_u_m == pytest.approx(0.075)
    assert short.pad_layout("base_pad_wall").origin[0] == pytest.approx(0.075)
    with pytest.raises(FlumeInputError) as e:
        Flume().pad_layout("base_pad_toe")
    assert e.value.parameter == "name"


@pytest.mark.parametrize("offset", [0.0, 0.1, 0.15, 0.25, 0.40, 0.60, 0.78])
def test_base_and_pads_tile_the_runout(offset):
    f = Flume(wall_offset_m=offset)
    parts = f.parts()
    names = ["runout_base"] + [p for p in f.pad_names if p != "wall_pad"]
    assert sum(parts[n].area for n in names) == pytest.approx(0.9 * 0.6, rel=1e-12)
    # every point of the base is covered by exactly one triangle of one part
    rng = np.random.default_rng(7)
    pts = np.column_stack([rng.random(3000) * 0.9, (rng.random(3000) - 0.5) * 0.6])
    cover = np.zeros(len(pts), int)
    for n in names:
        m = parts[n]
        assert np.allclose(m.vertices[:, 2], 0.0)
        for tri in m.triangles[:, :, :2]:
            a, b, c = tri
            det = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
            px, py = pts[:, 0], pts[:, 1]
            l1 = ((b[0] - px) * (c[1] - py) - (b[1] - py) * (c[0] - px)) / det
            l2 = ((c[0] - px) * (a[1] - py) - (c[1] - py) * (a[0] - px)) / det
            cover += (l1 > 0) & (l2 > 0) & (1 - l1 - l2 > 0)
    assert (cover == 1).all()


def test_no_base_pads_with_the_wall_at_the_toe(flume, parts):
    assert flume.pad_names == ["wall_pad"]
    assert not any(k.startswith("base_pad") for k in parts)
    assert parts["runout_base"].area == pytest.approx(0.9 * 0.6)


# --- door ---------------------------------------------------------------------------------

@pytest.mark.parametrize("angle", PAPER_ANGLES)
def test_door_opens_downstream_outside_the_flume(angle):
    f = Flume(slope_angle_deg=angle)
    door = f.parts()["door"]
    origin, axis = f.door_hinge()
    assert np.linalg.norm(axis) == pytest.approx(1.0)
    assert origin[1] == pytest.approx(-0.3 - DOOR_HINGE_CLEARANCE_M)
    s, y, h = _slope_coords(f, door.vertices)
    assert np.allclose(s, 1.82 - 0.35)
    assert y.min() == pytest.approx(-0.31) and y.max() == pytest.approx(0.3)
    assert h.min() == pytest.approx(0.0, abs=1e-12) and h.max() == pytest.approx(0.3)
    opened = door.copy()
    opened.apply_transform(trimesh.transformations.rotation_matrix(math.pi / 2, axis, origin))
    moved = (opened.centroid - door.centroid) @ f.downslope_unit
    assert moved == pytest.approx((0.61 / 2), rel=1e-9)          # free edge swung downslope
    assert np.allclose(opened.vertices[:, 1], -0.3 - DOOR_HINGE_CLEARANCE_M)   # 1 cm outside
    assert np.allclose(opened.face_normals @ [0, 1, 0], 1.0)    # parallel to the sidewall
    # the other sense would swing it into the box, on the stones
    wrong = door.copy()
    wrong.apply_transform(trimesh.transformations.rotation_matrix(-math.pi / 2, axis, origin))
    assert (wrong.centroid - door.centroid) @ f.downslope_unit < 0
    quarter = trimesh.transformations.rotation_matrix(math.pi / 2, axis, origin)
    assert np.allclose(f.door_rotation(90.0), quarter)


# --- insertion region and domain ----------------------------------------------------------

@pytest.mark.parametrize("angle", PAPER_ANGLES)
@pytest.mark.parametrize("bed", ["perforated", "smooth"])
@pytest.mark.parametrize("margin", [0.0, 0.01, 0.03])
def test_insertion_prism_inside_the_box(angle, bed, margin):
    f = Flume(slope_angle_deg=angle, bed=bed)
    pr = f.insertion_prism(margin)
    a = math.radians(angle)
    assert pr.xlo < pr.xhi and pr.ylo < pr.yhi and pr.zlo < pr.zhi
    assert pr.xy == 0 and pr.yz == 0
    assert pr.xz == pytest.approx((pr.zhi - pr.zlo) * math.tan(a))
    s, y, h = _slope_coords(f, pr.corners())
    tol = 1e-9
    assert (s >= f.door_s_m + margin - tol).all() and (s <= 1.82 - margin + tol).all()
    assert (np.abs(y) <= 0.3 - margin + tol).all()
    assert (h >= f.surface_offset_m + margin - tol).all() and (h <= 0.3 - margin + tol).all()
    assert pr.volume == pytest.approx((pr.xhi - pr.xlo) * (pr.yhi - pr.ylo) * (pr.zhi - pr.zlo))
    assert 0 < pr.volume < 0.35 * 0.6 * 0.3
    assert len(pr.region_args().split()) == 9
    assert pr.contains(pr.corners().mean(axis=0, keepdims=True)).all()


def test_insertion_prism_too_large_margin():
    with pytest.raises(FlumeInputError) as e:
        Flume().insertion_prism(0.2)
    assert e.value.parameter == "margin_m"


def test_domain_bounds_enclose_parts_and_door_swing():
    f = Flume(wall_offset_m=0.6)
    xlo, xhi, ylo, yhi, zlo, zhi = f.domain_bounds(0.0)
    origin, axis = f.door_hinge()
    clouds = [m.vertices for m in f.parts().values()]
    door = f.parts()["door"]
    for deg in np.linspace(0, 90, 31):
        m = door.copy()
        m.apply_transform(trimesh.transformations.rotation_matrix(math.radians(deg), axis, origin))
        clouds.append(m.vertices)
    v = np.vstack(clouds)
    tol = 1e-9
    assert (v.min(axis=0) >= np.array([xlo, ylo, zlo]) - tol).all()
    assert (v.max(axis=0) <= np.array([xhi, yhi, zhi]) + tol).all()
    assert xlo == pytest.approx(-1.82 * math.cos(math.pi / 4)) and xhi == pytest.approx(0.9)
    assert ylo == pytest.approx(-0.31) and zlo == pytest.approx(0.0)
    m = f.domain_bounds(0.05)
    assert m[0] == pytest.approx(xlo - 0.05) and m[5] == pytest.approx(zhi + 0.05)


# --- files --------------------------------------------------------------------------------

def test_stl_files_round_trip(tmp_path):
    f = Flume(wall_offset_m=0.25)
    paths = f.write_stl(tmp_path / "meshes")
    parts = f.parts()
    assert set(paths) == set(parts)
    for name, path in paths.items():
        text = path.read_text()
        assert text.startswith(f"solid {name}\n") and text.rstrip().endswith(f"endsolid {name}")
        back = trimesh.load(path, process=False)
        assert len(back.faces) == len(parts[name].faces)
        # same triangles in the same order (pad cells depend on it)
        assert np.allclose(back.triangles, parts[name].triangles, atol=1e-9)
        assert np.allclose(back.face_normals, parts[name].face_normals, atol=1e-9)


def test_case_name_and_immutability(flume):
    assert flume.case_name == "a45_x0.00_perforated"
    assert Flume(slope_angle_deg=60, wall_offset_m=0.4).case_name == "a60_x0.40_perforated"
    with pytest.raises(dataclasses.FrozenInstanceError):
        flume.slope_angle_deg = 30.0
    assert dataclasses.replace(flume, slope_angle_deg=30).slope_angle_deg == 30.0
    with pytest.raises(FlumeInputError):
        dataclasses.replace(flume, slope_angle_deg=90)
    assert flume == Flume() and hash(flume) == hash(Flume())


# --- bad input ----------------------------------------------------------------------------

@pytest.mark.parametrize("field, value", [
    ("slope_angle_deg", 80), ("slope_angle_deg", 5), ("slope_angle_deg", "steep"),
    ("slope_angle_deg", float("nan")),
    ("wall_offset_m", 0.85), ("wall_offset_m", 0.79), ("wall_offset_m", -0.1),
    ("sheet_thickness_m", -0.001), ("sheet_thickness_m", 0.0), ("wall_thickness_m", -0.02),
    ("bed", "bumpy"), ("width_m", 0.0), ("box_height_m", 0.35), ("box_length_m", 1.5),
    ("hole_diameter_m", 0.08), ("hole_segments", 8.5), ("hole_segments", 40),
    ("pad_cells", 0), ("base_pad_length_m", -0.1), ("runout_length_m", 0.1),
])
def test_bad_input_names_the_parameter(field, value):
    with pytest.raises(FlumeInputError) as e:
        Flume(**{field: value})
    assert e.value.parameter == field
    assert field in str(e.value)


def test_wall_offset_limit_follows_runout():
    assert Flume(wall_offset_m=0.78).wall_offset_m == pytest.approx(0.78)
    with pytest.raises(FlumeInputError) as e:
        Flume(wall_offset_m=0.6, runout_length_m=0.6)   # the wall beyond the run-out
    assert e.value.parameter == "wall_offset_m" and "0.48" in e.value.allowed


# --- LIGGGHTS itself ----------------------------------------------------------------------

@pytest.mark.liggghts
def test_liggghts_reads_every_part_and_opens_the_door_downstream(tmp_path):
    """All parts import without a warning (angles, duplicates, neighbours, domain), a prism
    insertion fills, and `fix move/mesh rotate` with a positive period about door_hinge()
    turns the door the way :meth:`Flume.door_rotation` does (right-hand rule)."""
    import subprocess

    from liggghts_flume.runner import Profile

    exe = Profile().resolve()              # skipped where absent: tests/conftest.py
    f = Flume(wall_offset_m=0.25)
    names = list(f.write_stl(tmp_path))
    origin, axis = f.door_hinge()
    fmt = "{:.10g}".format
    deck = ["atom_style granular", "atom_modify map array sort 0 0.0", "boundary f f f",
            "newton off", "communicate single vel yes", "units si",
            "region domain block " + " ".join(map(fmt, f.domain_bounds(0.05))) + " units box",
            "create_box 1 domain", "neighbor 0.005 bin", "neigh_modify delay 0",
            "fix m1 all property/global youngsModulus peratomtype 5e6",
            "fix m2 all property/global poissonsRatio peratomtype 0.3",
            "fix m3 all property/global coefficientRestitution peratomtypepair 1 0.3",
            "fix m4 all property/global coefficientFriction peratomtypepair 1 0.5",
            "pair_style gran model hertz tangential history", "pair_coeff * *", "timestep 1e-3"]
    deck += [f"fix {n} all mesh/surface/stress file {n}.stl type 1 verbose yes" for n in names]
    deck += [f"fix walls all wall/gran model hertz tangential history mesh n_meshes {len(names)} "
             f"meshes {' '.join(names)}",
             f"region ins prism {f.insertion_prism(0.01).region_args()} units box",
             "fix pts all particletemplate/sphere 15485863 atom_type 1 density constant 2600 "
             "radius constant 0.02",
             "fix pdd all particledistribution/discrete 15485867 1 pts 1.0",
             "fix ins all insert/pack seed 32452843 distributiontemplate pdd insert_every once "
             "overlapcheck yes all_in yes particles_in_region 20 region ins",
             "run 1",
             "fix mv all move/mesh mesh door rotate origin " + " ".join(map(fmt, origin))
             + " axis " + " ".join(map(fmt, axis)) + " period 4.0",
             "run 1000",   # a quarter period: +90 deg
             "dump dm all mesh/stl 1 door_open*.stl door", "run 0"]
    (tmp_path / "in.check").write_text("\n".join(deck) + "\n")
    run = subprocess.run([exe, "-in", "in.check", "-log", "none"], cwd=tmp_path,
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stdout[-2000:]
    bad = [line for line in run.stdout.splitlines() if "WARNING" in line or "ERROR" in line]
    assert bad == []
    assert "inserted 20 particle templates" in run.stdout
    opened = trimesh.load(sorted(tmp_path.glob("door_open*.stl"))[-1])
    expect = f.parts()["door"]
    expect.apply_transform(f.door_rotation(90.0))
    assert np.allclose(np.sort(opened.vertices, axis=0)[[0, -1]],
                       np.sort(expect.vertices, axis=0)[[0, -1]], atol=1e-4)
    assert np.allclose(opened.vertices[:, 1], -0.3 - DOOR_HINGE_CLEARANCE_M, atol=1e-4)
