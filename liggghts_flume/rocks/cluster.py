"""A rock cluster of Table 1 as LIGGGHTS particle templates: spheres or multisphere clumps.

Grouping: the generated stones (:mod:`.gradation`) are sorted and split into ``size_classes``
classes of (nearly) equal count; inside each class the stones are dealt to the shapes in a seeded
order, so every (shape, class) template has at least one stone. A template's size starts as the
cube root of its members' mean volume and the template sizes are then refitted (same two-slope
transform and common scale as the generator) so that the templated cluster - the one LIGGGHTS
simulates - keeps exactly the count, the total mass and Table 1's Cu and Cc; this moves template
sizes by a few per cent. If that refit fails the class means are only scaled for the mass.

Both representations share the stones, templates and counts: "clumps" packs each shape mesh
(:mod:`.packing`), "spheres" replaces each template by one sphere of its d_eq; masses are equal.
"""

from __future__ import annotations

import hashlib
import logging
import os
import pickle

import time
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

import numpy as np
import pandas as pd

from ..atomic import write_bytes
from ..constants import MAX_SEED, MAX_SPHERES_PER_CLUMP
from ..errors import FlumeInputError, check_choice, check_int, check_range
from .gradation import fit_gradation, generate_stone_sizes, rng_for
from . import packing as packing_module
from .packing import Packing, pack_spheres
from .shapes import RockShape, StoneShape, generate_shapes, load_shape_files, stone_shape as _stone_shape
from .spec import ClusterSpec, cluster_spec
from .templates import StoneTemplate, mesh_template, sphere_template

REPRESENTATIONS = ("spheres", "clumps")
DEFAULT_SPHERES_PER_CLUMP = 12


@dataclass(frozen=True, eq=False)
class Cluster:
    """The templates of one cluster; ``count`` of each gives the stones."""

    name: str
    representation: str
    templates: tuple[StoneTemplate, ...]
    seed: int
    spec: ClusterSpec | None = None
    stone_diameters_m: np.ndarray = field(default_factory=lambda: np.zeros(0))  # generator's d_eq
    shapes: tuple[RockShape, ...] = ()
    build_seconds: float = 0.0

    def __post_init__(self):
        d = np.array(self.stone_diameters_m, dtype=float)
        d.setflags(write=False)
        object.__setattr__(self, "stone_diameters_m", d)
        object.__setattr__(self, "templates", tuple(self.templates))

    @property
    def n_stones(self) -> int:
        return int(sum(t.count for t in self.templates))

    @property
    def total_mass_kg(self) -> float:
        return float(sum(t.count * t.mass_kg for t in self.templates))

    @property
    def n_templates(self) -> int:
        return len(self.templates)

    @property
    def n_spheres_total(self) -> int:
        """Spheres in the whole cluster (what LIGGGHTS' cost scales with)."""
        return int(sum(t.count * t.n_spheres for t in self.templates))

    def templates_table(self) -> pd.DataFrame:
        """One row per template: count, spheres, size, mass and the clump's geometric errors."""
        rows = []
        for t in self.templates:
            r = t.spheres[:, 3]
            rows.append({
                "template": t.name, "shape": t.shape_id, "size_class": t.size_class, "count": t.count,
                "spheres": t.n_spheres, "d_eq_cm": 100 * t.d_eq_m, "caliper_cm": 100 * t.caliper_m,
                "mass_kg": t.mass_kg, "volume_error": t.volume_error,
                "inscribed_volume_error": t.inscribed_volume_error, "shape_error": t.shape_error,
                "r_min_over_r_max": float(r.min() / r.max()),
                "max_protrusion_mm": 1000 * t.max_protrusion_m,
                "com_offset_mm": 1000 * float(np.linalg.norm(t.union_centroid_m)),
            })
        return pd.DataFrame(rows)

    def write_sphere_files(self, directory) -> list[Path]:
        """Write ``<template>.txt`` files of ``x y z r`` lines (m, whitespace separated)."""
        out_dir = Path(directory)
        out_dir.mkdir(parents=True, exist_ok=True)
        paths = []
        for t in self.templates:
            p = out_dir / f"{t.name}.txt"
            np.savetxt(p, t.spheres, fmt="%.9e", delimiter=" ")
            paths.append(p)
        return paths

    def __eq__(self, other):
        if not isinstance(other, Cluster):
            return NotImplemented
        return (self.name == other.name and self.representation == other.representation
                and self.seed == other.seed and self.templates == other.templates
                and np.array_equal(self.stone_diameters_m, other.stone_diameters_m))

    __hash__ = None


def assign_templates(d: np.ndarray, n_shapes: int, n_classes: int, rng: np.random.Generator):
    """(shape index, class index) per stone of sorted sizes ``d``; every pair gets >= 1 stone."""
    n = len(d)
    bounds = np.round(np.linspace(0, n, n_classes + 1)).astype(int)
    cls = np.repeat(np.arange(n_classes), np.diff(bounds))
    shape = np.empty(n, dtype=int)
    for c in range(n_classes):
        idx = np.nonzero(cls == c)[0]
        shape[idx] = rng.permutation(np.arange(len(idx)) % n_shapes)
    return shape, cls


_PACK_CACHE: dict[tuple, Packing] = {}


def _disk_cache_dir() -> Path | None:
    """Where packings persist between processes (each flume run is a new process and packing
    C1's four shapes costs ~5 s): $LIGGGHTS_FLUME_CACHE, else the platform's cache directory
    ($XDG_CACHE_HOME, default ~/.cache) /liggghts-flume; 'off' disables it.  Entries are keyed
    by the packing code's hash, the shape mesh's hash and every parameter."""
    default = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "liggghts-flume"
    where = os.environ.get("LIGGGHTS_FLUME_CACHE", str(default))
    return None if where == "off" else Path(where)


@lru_cache(maxsize=1)
def packing_code_digest() -> str:
    """Hash of the code that packs spheres into a mesh (rocks/packing.py): part of every
    packing cache key, so a changed packing is packed again, never read from the cache."""
    return hashlib.sha256(Path(packing_module.__file__).read_bytes()).hexdigest()[:16]


def _packing(shape: RockShape, n_spheres, min_radius_ratio, overlap, resolution, match_volume) -> Packing:
    key = (packing_code_digest(), shape.key, n_spheres, min_radius_ratio, overlap, resolution,
           match_volume)
    if key in _PACK_CACHE:
        return _PACK_CACHE[key]
    cache = _disk_cache_dir()
    path = None
    if cache is not None:
        digest = hashlib.sha256(repr(key).encode()).hexdigest()[:24]
        path = cache / f"packing-{digest}.pkl"
        if path.exists():
            try:
                with open(path, "rb") as f:
                    packing = pickle.load(f)
                if not isinstance(packing, Packing):
                    raise TypeError(type(packing).__name__)
                _PACK_CACHE[key] = packing
                return packing
            except (OSError, EOFError, pickle.UnpicklingError, AttributeError, ImportError,
                    TypeError) as err:      # an unreadable or stale entry: pack again
                # A cache entry only: packing again gives the same spheres (it is
                # deterministic); the entry is replaced below.  Said, not silent.
                logging.getLogger("liggghts_flume").warning(
                    "packing cache entry %s is unreadable (%s): packing again", path,
                    type(err).__name__)
    packing = pack_spheres(shape.mesh, n_spheres, min_radius_ratio, overlap, resolution, match_volume)
    _PACK_CACHE[key] = packing
    if path is not None:
        write_bytes(path, pickle.dumps(packing))   # atomic: never half a file
    return packing


def build_cluster(name: str | ClusterSpec = "C1", representation: str = "clumps", seed: int = 1,
                  spheres_per_clump: int = DEFAULT_SPHERES_PER_CLUMP, shape_files=None, *,
                  n_shapes: int = 4, size_classes: int = 3, min_radius_ratio: float | None = None,
                  overlap: float | None = None, resolution: int = 40, match_volume: bool = True,
                  stone_shape: StoneShape | str | None = None) -> Cluster:
    """Build cluster ``name`` ("C1", "C2" or a ClusterSpec) from ``seed``.

    ``representation`` "clumps": each template is the sphere packing of its shape mesh (at most
    ``spheres_per_clump`` spheres, none below ``min_radius_ratio`` of the largest); "spheres": one
    sphere of the template's volume-equivalent diameter. ``shape_files`` (STL paths) replace the
    ``n_shapes`` generated shapes. Templates: shapes x ``size_classes``, largest first.
    ``stone_shape`` (a :class:`~.shapes.StoneShape`; None: "rounded-v1", the generator before
    issue 26 - a Scenario passes its own, by default "rounded-v1" too) sets
    the generated shapes and the clumps' ``overlap`` and ``min_radius_ratio``, unless those are
    given here (then they win; a user's STL shapes take only the clump settings).

    Time on this 2-core machine: a first "clumps" build packs each shape once, about 1.3 s a shape
    (C1 or C2 with 4 shapes: about 5 s); the packings are cached per shape and parameters, so later
    builds with the same seed (either cluster) take about 0.03 s; "spheres" builds take 0.01 s.
    """
    t0 = time.perf_counter()
    spec = cluster_spec(name)
    representation = check_choice("representation", representation, REPRESENTATIONS)
    seed = check_int("seed", seed, 0, MAX_SEED)
    size_classes = check_int("size_classes", size_classes, 1, 20)
    shape_spec = StoneShape.rounded_v1() if stone_shape is None else _stone_shape(stone_shape)
    min_radius_ratio = shape_spec.min_radius_ratio if min_radius_ratio is None else min_radius_ratio
    overlap = shape_spec.overlap if overlap is None else overlap
    if shape_files is not None:
        shapes = load_shape_files(shape_files)
    else:
        shapes = generate_shapes(check_int("n_shapes", n_shapes, 1, 64), seed, shape_spec)
    if len(shapes) > spec.n_stones // size_classes:
        raise FlumeInputError("n_shapes", len(shapes),
                              f"at most {spec.n_stones // size_classes} shapes for {size_classes} size classes "
                              f"of {spec.n_stones} stones (every template needs a stone)")
    if representation == "clumps":
        spheres_per_clump = check_int("spheres_per_clump", spheres_per_clump, 1, MAX_SPHERES_PER_CLUMP)
        check_range("min_radius_ratio", min_radius_ratio, 0.0, 1.0)

    d = generate_stone_sizes(spec, seed)
    shape_idx, cls = assign_templates(d, len(shapes), size_classes, rng_for(seed, "assign", spec.name))
    groups = [(c, s) for c in range(size_classes) for s in range(len(shapes))]
    counts = np.array([np.sum((cls == c) & (shape_idx == s)) for c, s in groups])
    d0 = np.array([np.mean(d[(cls == c) & (shape_idx == s)] ** 3) ** (1 / 3) for c, s in groups])
    sizes = fit_gradation(d0, counts, spec.cu, spec.cc, spec.mass_kg, spec.density_kg_m3)
    if sizes is None or sizes.min() < spec.d_min_m or sizes.max() > spec.d_max_m:
        sizes = d0 * (spec.mass_kg / (spec.density_kg_m3 * np.pi / 6 * np.sum(counts * d0 ** 3))) ** (1 / 3)

    templates = []
    for (c, s), n, size in zip(groups, counts, sizes):
        shape = shapes[s]
        tname = f"{spec.name}_size{c + 1}_shape{shape.shape_id}"
        if representation == "spheres":
            templates.append(sphere_template(tname, shape.shape_id, c + 1, int(n), float(size),
                                             spec.density_kg_m3))
        else:
            pk = _packing(shape, spheres_per_clump, float(min_radius_ratio), float(overlap), int(resolution),
                          bool(match_volume))
            templates.append(mesh_template(tname, shape.shape_id, c + 1, int(n), shape.mesh, pk, float(size),
                                           spec.density_kg_m3))
    templates.sort(key=lambda t: (-t.d_eq_m, t.shape_id))
    return Cluster(spec.name, representation, tuple(templates), seed, spec, d, shapes,
                   time.perf_counter() - t0)
