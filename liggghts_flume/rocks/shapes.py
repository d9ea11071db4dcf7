"""Rounded river-stone surface meshes: seeded generation or user STL files.

Every shape is *normalised*: centre of mass at the origin, principal axes of inertia along x, y, z
(x the long axis, i.e. the smallest moment), volume pi/6 (volume-equivalent diameter 1). A stone of
size ``d_eq`` is that mesh scaled by ``d_eq``; the paper's clump templates were four distinct
stones (its Figs. 5 and 7), hence four generated shapes by default.

Generated shape: an icosphere whose unit directions n are pushed out radially by
``1 + eps * g(n)``, with g a seeded random combination of the degree 2-4 monomials of n (smooth,
low order; normalised to max |g| = 1 and eps in [0.10, 0.20]), then scaled to an ellipsoid with axis
ratios typical of river gravel, b/a ~ U(0.6, 0.9) and c/b ~ U(0.5, 0.9). The surface stays
star-shaped about the centre, hence watertight and free of self-intersections; a draw whose
volume is below 97 % of its convex hull is damped until it is convex-ish.
"""

from __future__ import annotations

import hashlib
import itertools
import struct
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import trimesh

from ..errors import FlumeInputError, check_int
from .gradation import rng_for

_MONOMIALS = [e for e in itertools.product(range(5), repeat=3) if 2 <= sum(e) <= 4]
_ICO = 3   # icosphere subdivisions: 642 vertices, 1280 faces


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


def generate_shapes(n_shapes: int = 4, seed: int = 1) -> tuple[RockShape, ...]:
    """``n_shapes`` distinct normalised river-stone meshes, reproducible from ``seed``."""
    n_shapes = check_int("n_shapes", n_shapes, 1, 64)
    seed = check_int("seed", seed, 0)
    return tuple(_generated(seed, k) for k in range(n_shapes))


_GEN_CACHE: dict[tuple[int, int], RockShape] = {}


def _generated(seed: int, k: int) -> RockShape:
    if (seed, k) not in _GEN_CACHE:
        mesh = normalise_mesh(_river_stone(rng_for(seed, "shape", k)))
        _GEN_CACHE[(seed, k)] = RockShape(k + 1, mesh, f"generated seed={seed} #{k + 1}", _key(mesh))
    return _GEN_CACHE[(seed, k)]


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
