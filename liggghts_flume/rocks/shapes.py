"""River-stone surface meshes: seeded generation (two styles) or user STL files.

Every shape is *normalised*: centre of mass at the origin, principal axes of inertia along x, y, z
(x the long axis, i.e. the smallest moment), volume pi/6 (volume-equivalent diameter 1). A stone of
size ``d_eq`` is that mesh scaled by ``d_eq``; the paper's clump templates were four distinct
stones (its Figs. 5 and 7), hence four generated shapes by default.

Two generated styles, chosen by a :class:`StoneShape` (the one home of the shape parameters,
with their defaults and sources; the named presets are ``calibrated.STONE_SHAPE_FILES``):

``"faceted"`` (issue 26; the calibrated preset "faceted-v1"): the convex hull of ``vertices`` points drawn
uniformly in direction on an ellipsoid a >= b >= c, with b/a ~ U(``elongation``) and c/b ~
U(``flatness``), each point pushed out radially by a factor 1 + ``roughness`` * U(-1, 1). A
convex polyhedron: flat faces and sharp edges, watertight by construction. ``vertices`` sets the
angularity (8 points: a blocky, freshly broken stone with a dozen faces; 200: a faceted
ellipsoid, nearly smooth); it is the parameter the heap test calibrates (issue 26).

Axis ratios: Zingg's (1935) classes split form at b/a = 2/3 and c/b = 2/3 (spheroid, disc,
blade, rod); fluvial gravels scatter over all four with means near b/a 0.7 and c/b 0.6-0.7
(Sneed & Folk 1958, lower Colorado River, Texas; Gale 2021, Geosciences 11:161, a review of
fluvial gravel form; Blott & Pye 2008, Sedimentology 55:31-63, for the descriptors). The
defaults b/a ~ U(0.55, 0.85), c/b ~ U(0.45, 0.80) centre on those means (0.70, 0.625) and reach
into each Zingg class; the numbers of those sources are quoted from memory and were not
checked against the papers (issue 26 note).

``"rounded-v1"`` (the generator before issue 26, kept so its clumps stay reproducible): an
icosphere whose unit directions n are pushed out radially by
``1 + eps * g(n)``, with g a seeded random combination of the degree 2-4 monomials of n (smooth,
low order; normalised to max |g| = 1 and eps in [0.10, 0.20]), then scaled to an ellipsoid with axis
ratios typical of river gravel, b/a ~ U(0.6, 0.9) and c/b ~ U(0.5, 0.9). The surface stays
star-shaped about the centre, hence watertight and free of self-intersections; a draw whose
volume is below 97 % of its convex hull is damped until it is convex-ish. Smooth and
convex-ish: its 12-sphere clumps do not hold the lab's 26.2 deg heap at friction 0.38 without a
rolling resistance of 0.61 (issue 15).
"""

from __future__ import annotations

import hashlib
import itertools
import struct
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import trimesh

from ..errors import FlumeInputError, check_choice, check_int, check_range
from .gradation import rng_for

_MONOMIALS = [e for e in itertools.product(range(5), repeat=3) if 2 <= sum(e) <= 4]
_IRREGULAR = [e for e in itertools.product(range(6), repeat=3) if 2 <= sum(e) <= 5]
_ICO = 3   # icosphere subdivisions: 642 vertices, 1280 faces


STYLES = ("faceted", "rounded-v1")
_ROUNDED_V1_AXES = ((0.6, 0.9), (0.5, 0.9))     # rounded-v1's b/a and c/b ranges (fixed)


def _ratio_range(name: str, value) -> tuple[float, float]:
    try:
        lo, hi = (float(v) for v in value)
    except (TypeError, ValueError):
        raise FlumeInputError(name, value, "a pair (low, high) of ratios in (0, 1]") from None
    if not (0.0 < lo <= hi <= 1.0):
        raise FlumeInputError(name, value, "a pair (low, high) with 0 < low <= high <= 1")
    return (lo, hi)


@dataclass(frozen=True)
class StoneShape:
    """How the stones' shapes are generated and how closely their clumps follow them.

    Shape (see the module docstring for the sources):

    * ``style``: "faceted" (convex polyhedra) or "rounded-v1" (the smooth generator before
      issue 26; its axis ranges are fixed, ``vertices``/``roughness`` do not apply);
    * ``vertices``: faceted only, points on the ellipsoid whose hull is the stone, 8-400 (fewer:
      more angular); calibrated on the heap test (the preset "faceted-v1" is the calibrated
      shape recorded in inputs/calibrated-faceted-v1.toml, ``calibrated.stone_shape_preset``);
    * ``elongation`` (b/a) and ``flatness`` (c/b): uniform ranges of the axis ratios;
    * ``roughness``: faceted only, radial scatter of the hull points, 0-0.3 (0: on the
      ellipsoid);
    * ``irregularity``: faceted only, 0-0.4: the amplitude of a smooth random radial
      deviation (degree 2-5 in the direction: bumps and hollows of a third to a fifth of the
      stone's length) applied to the subdivided polyhedron, making it non-convex (0: convex).

    Clump (the paper's Fig. 6: the spheres' overlap and their radius ratio):

    * ``overlap``: how far the next sphere may reach into the previous one, as a fraction of its
      radius, 0-0.95 (``packing.pack_spheres``; 0.7 before issue 26);
    * ``min_radius_ratio``: the smallest sphere against the largest, 0-1 (the paper's 0.3).

    The clump's sphere count is the Scenario's ``spheres_per_clump``.
    """

    style: str = "faceted"
    vertices: int | None = 12
    elongation: tuple[float, float] = (0.55, 0.85)
    flatness: tuple[float, float] = (0.45, 0.80)
    roughness: float = 0.0
    irregularity: float = 0.0
    overlap: float = 0.7
    min_radius_ratio: float = 0.3

    def __post_init__(self):
        check_choice("style", self.style, STYLES)
        set_ = lambda k, v: object.__setattr__(self, k, v)  # noqa: E731 (frozen dataclass)
        set_("elongation", _ratio_range("elongation", self.elongation))
        set_("flatness", _ratio_range("flatness", self.flatness))
        set_("overlap", float(check_range("overlap", self.overlap, 0.0, 0.95)))
        set_("min_radius_ratio", float(check_range("min_radius_ratio", self.min_radius_ratio,
                                                   0.0, 1.0)))
        if self.style == "rounded-v1":
            if self.vertices is not None:
                raise FlumeInputError("vertices", self.vertices,
                                      "None for style rounded-v1 (a smooth surface)")
            if float(self.roughness) != 0.0:
                raise FlumeInputError("roughness", self.roughness, "0 for style rounded-v1")
            if float(self.irregularity) != 0.0:
                raise FlumeInputError("irregularity", self.irregularity, "0 for style rounded-v1")
            if (self.elongation, self.flatness) != _ROUNDED_V1_AXES:
                raise FlumeInputError("elongation/flatness", (self.elongation, self.flatness),
                                      f"{_ROUNDED_V1_AXES} for style rounded-v1 (its generator)")
        else:
            if isinstance(self.vertices, bool) or not isinstance(self.vertices, int):
                raise FlumeInputError("vertices", self.vertices, "an integer in [8, 400]")
            check_int("vertices", self.vertices, 8, 400)
            set_("roughness", float(check_range("roughness", self.roughness, 0.0, 0.3)))
            set_("irregularity", float(check_range("irregularity", self.irregularity, 0.0, 0.4)))

    @classmethod
    def rounded_v1(cls) -> "StoneShape":
        """The generator and clump packing before issue 26."""
        return cls(style="rounded-v1", vertices=None, elongation=_ROUNDED_V1_AXES[0],
                   flatness=_ROUNDED_V1_AXES[1], roughness=0.0, overlap=0.7,
                   min_radius_ratio=0.3)

    def replace(self, **changes) -> "StoneShape":
        import dataclasses

        return dataclasses.replace(self, **changes)

    @property
    def name(self) -> str:
        """A short description of the parameters."""
        if self == StoneShape.rounded_v1():
            return "rounded-v1"
        if self.style == "rounded-v1":
            return f"rounded-v1 (overlap {self.overlap:g}, ratio {self.min_radius_ratio:g})"
        return (f"faceted ({self.vertices} vertices, b/a {self.elongation[0]:g}-"
                f"{self.elongation[1]:g}, c/b {self.flatness[0]:g}-{self.flatness[1]:g}, "
                f"roughness {self.roughness:g}, overlap {self.overlap:g}, "
                f"ratio {self.min_radius_ratio:g})")


def stone_shape(value) -> StoneShape:
    """A StoneShape from itself, "rounded-v1" or a dict of its fields (the calibrated presets,
    e.g. "faceted-v1", are resolved by ``calibrated.stone_shape_preset``: rocks reads no file)."""
    if isinstance(value, StoneShape):
        return value
    if value == "rounded-v1":
        return StoneShape.rounded_v1()
    if isinstance(value, dict):
        fields = {k: (tuple(v) if isinstance(v, list) else v) for k, v in value.items()}
        unknown = sorted(set(fields) - set(StoneShape.__dataclass_fields__))
        if unknown:
            raise FlumeInputError("stone_shape", value,
                                  f"a table of StoneShape fields ({', '.join(StoneShape.__dataclass_fields__)})")
        return StoneShape(**fields)
    raise FlumeInputError("stone_shape", value, "a StoneShape, 'rounded-v1' or a table of its fields")


def shape_dict(shape: StoneShape) -> dict:
    """The fields of ``shape`` as plain JSON/TOML values (pairs as lists)."""
    import dataclasses

    return {k: (list(v) if isinstance(v, tuple) else v)
            for k, v in dataclasses.asdict(shape).items() if v is not None}


@dataclass(frozen=True, eq=False)
class RockShape:
    """A normalised stone surface (see module docstring)."""

    shape_id: int
    mesh: trimesh.Trimesh
    source: str            # "generated seed=S #k" or the STL path
    key: str               # content hash, used for caching

    @property
    def axes(self) -> np.ndarray:
        """Principal-frame bounding box extents (a >= b >= c) at d_eq = 1."""
        return np.sort(self.mesh.extents)[::-1]


def normalise_mesh(mesh: trimesh.Trimesh) -> trimesh.Trimesh:
    """Copy of ``mesh`` with COM at 0, principal axes on x/y/z (x longest), volume pi/6."""
    m = mesh.copy()
    m.apply_translation(-m.center_mass)
    vals, vecs = np.linalg.eigh(m.moment_inertia)          # ascending: x = long axis
    if np.linalg.det(vecs) < 0:
        vecs[:, 2] *= -1.0
    rot = np.eye(4)
    rot[:3, :3] = vecs.T
    m.apply_transform(rot)
    m.apply_scale((np.pi / 6.0 / m.volume) ** (1.0 / 3.0))
    m.apply_translation(-m.center_mass)                     # remove round-off
    return m


def _key(mesh: trimesh.Trimesh) -> str:
    h = hashlib.sha256()
    h.update(np.ascontiguousarray(mesh.vertices, dtype=np.float64).tobytes())
    h.update(np.ascontiguousarray(mesh.faces, dtype=np.int64).tobytes())
    return h.hexdigest()[:16]


def _river_stone(rng: np.random.Generator) -> trimesh.Trimesh:
    ball = trimesh.creation.icosphere(subdivisions=_ICO)
    n = ball.vertices / np.linalg.norm(ball.vertices, axis=1)[:, None]
    g = sum(rng.normal() * np.prod(n ** np.array(e), axis=1) for e in _MONOMIALS)
    g = g / np.abs(g).max()
    eps = rng.uniform(0.10, 0.20)
    ba, cb = rng.uniform(0.6, 0.9), rng.uniform(0.5, 0.9)
    axes = np.array([1.0, ba, ba * cb])
    for _ in range(20):
        v = n * (1.0 + eps * g)[:, None] * axes
        m = trimesh.Trimesh(v, ball.faces, process=False)
        if m.volume >= 0.97 * m.convex_hull.volume:
            return m
        eps *= 0.7
    return trimesh.Trimesh(n * axes, ball.faces, process=False)   # plain ellipsoid


def _faceted_stone(rng: np.random.Generator, shape: StoneShape) -> trimesh.Trimesh:
    ba = rng.uniform(*shape.elongation)
    cb = rng.uniform(*shape.flatness)
    axes = np.array([1.0, ba, ba * cb])
    n = rng.normal(size=(shape.vertices, 3))
    n /= np.linalg.norm(n, axis=1)[:, None]
    r = 1.0 + shape.roughness * rng.uniform(-1.0, 1.0, size=shape.vertices)
    pts = n * r[:, None] * axes
    hull = trimesh.Trimesh(pts, process=True).convex_hull
    m = trimesh.Trimesh(hull.vertices, hull.faces, process=True)
    if shape.irregularity > 0:
        # star-shaped about the hull's centroid: a radial factor > 0 keeps it a closed surface
        # without self-intersections; subdivided first so the hollows have vertices to form
        c = m.centroid
        v, f = trimesh.remesh.subdivide_to_size(m.vertices - c, m.faces, max_edge=0.08)
        u = v / np.linalg.norm(v, axis=1)[:, None]
        g = sum(rng.normal() * np.prod(u ** np.array(e), axis=1) for e in _IRREGULAR)
        g = g / np.abs(g).max()
        m = trimesh.Trimesh(v * (1.0 + shape.irregularity * g)[:, None], f, process=True)
    return m


def generate_shapes(n_shapes: int = 4, seed: int = 1,
                    shape: StoneShape | str | None = None) -> tuple[RockShape, ...]:
    """``n_shapes`` distinct normalised river-stone meshes of ``shape`` (default: the
    "rounded-v1" generator, as before issue 26; Scenarios pass their own), reproducible from
    ``seed``."""
    n_shapes = check_int("n_shapes", n_shapes, 1, 64)
    seed = check_int("seed", seed, 0)
    shape = StoneShape.rounded_v1() if shape is None else stone_shape(shape)
    return tuple(_generated(seed, k, shape) for k in range(n_shapes))


_GEN_CACHE: dict[tuple, RockShape] = {}


def _generated(seed: int, k: int, shape: StoneShape) -> RockShape:
    ck = (seed, k, shape.style, shape.vertices, shape.elongation, shape.flatness, shape.roughness,
          shape.irregularity)
    if ck not in _GEN_CACHE:
        if shape.style == "rounded-v1":
            # the stream "shape" of the seed, as before issue 26 (same meshes, same hashes)
            mesh = normalise_mesh(_river_stone(rng_for(seed, "shape", k)))
        else:
            mesh = normalise_mesh(_faceted_stone(rng_for(seed, "faceted-shape", k), shape))
        _GEN_CACHE[ck] = RockShape(k + 1, mesh, f"generated {shape.style} seed={seed} #{k + 1}"
                                   if shape.style != "rounded-v1"
                                   else f"generated seed={seed} #{k + 1}", _key(mesh))
    return _GEN_CACHE[ck]


def load_shape_file(path, shape_id: int = 1) -> RockShape:
    """Read a user STL (any units), check it and normalise it.

    Raises FlumeInputError naming the file if it is missing, unreadable, not a single watertight
    surface with consistent winding, or of non-positive volume (e.g. inverted normals).
    """
    p = Path(path)
    if not p.is_file():
        raise FlumeInputError("shape_files", str(p), "an existing STL file")
    try:
        mesh = trimesh.load_mesh(p, file_type=p.suffix.lstrip(".").lower() or "stl")
    except (ValueError, TypeError, KeyError, IndexError, AttributeError, OSError,
            struct.error) as exc:      # what trimesh raises for an unreadable file
        raise FlumeInputError("shape_files", str(p), f"a readable STL file ({type(exc).__name__}: {exc})") from None
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) < 4:
        raise FlumeInputError("shape_files", str(p), "an STL file holding one triangulated surface")
    if not mesh.is_watertight:
        raise FlumeInputError("shape_files", str(p), "a watertight closed surface (this file has open edges)")
    if not mesh.is_winding_consistent:
        raise FlumeInputError("shape_files", str(p), "a surface with consistently oriented triangles")
    if not np.isfinite(mesh.volume) or mesh.volume <= 0:
        raise FlumeInputError("shape_files", str(p),
                              f"a surface of positive volume (got {mesh.volume:.3g}; normals inverted?)")
    if mesh.body_count != 1:
        raise FlumeInputError("shape_files", str(p), f"a single closed body (got {mesh.body_count})")
    norm = normalise_mesh(mesh)
    return RockShape(check_int("shape_id", shape_id, 1), norm, str(p), _key(norm))


def load_shape_files(paths) -> tuple[RockShape, ...]:
    if isinstance(paths, (str, Path)):
        paths = [paths]
    paths = list(paths)
    if not paths:
        raise FlumeInputError("shape_files", paths, "None or a non-empty list of STL paths")
    return tuple(load_shape_file(pth, k + 1) for k, pth in enumerate(paths))
