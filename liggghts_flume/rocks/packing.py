"""Pack a surface mesh with overlapping spheres: the Euclidean-distance-transform method.

Method (Angelidakis, Nadimi, Otsubo & Utili 2021, "CLUMP: A Code Library to generate Universal
Multi-sphere Particles", SoftwareX 15:100735, the "Euclidean 3D" generator):

1. Voxelise the solid (here: exact inside test of voxel centres by ray parity along z).
2. Euclidean distance transform (``scipy.ndimage.distance_transform_edt``) of the solid voxels;
   its maximum is the centre and radius of the largest inscribed sphere.
3. Clear the voxels within ``(1 - overlap) * r`` of that centre, so the next sphere may overlap
   this one by ``overlap * r``; repeat from 2 until ``n_spheres`` spheres are placed or the next
   radius falls below ``min_radius_ratio`` times the first (the paper used 0.3).

Own implementation rather than the ``clump-python`` package (0.3.3, GPL-3): that package only
reads file paths, prints to stdout, ignores the voxel grid's origin and carves the image one voxel
off the recorded centre, so its spheres stuck out of a 6 cm ellipsoid by up to 1 mm in a trial.
Here centres are voxel centres in the mesh's own frame and each radius is capped by the exact
distance from the centre to the mesh surface, so the inscribed spheres are inside the mesh.

Inscribed spheres leave the rims out (about -25 % volume at 12 spheres). With ``match_volume``
(default) every radius is then increased by the same offset ``delta`` (found by bisection) until the
union volume equals the mesh volume: each sphere then lies inside the mesh offset outward by
``delta`` (about 4 % of d_eq), and the symmetric difference between the union and the mesh halves.
Union volume and centroid come from a manifold3d union of polyhedral spheres whose radius is
corrected so each has the exact sphere volume.
"""

from __future__ import annotations

from dataclasses import dataclass

import manifold3d
import numpy as np
import trimesh
from scipy import ndimage
from scipy.optimize import brentq

from ..constants import MAX_SPHERES_PER_CLUMP
from ..errors import FlumeInputError, check_int, check_range

_SEGMENTS = 48


@dataclass(frozen=True, eq=False)
class Packing:
    """Spheres (n, 4: x y z r) packed into one mesh, in the mesh's frame, and their errors."""

    spheres: np.ndarray
    mesh_volume: float
    union_volume: float
    inscribed_union_volume: float
    union_centroid: np.ndarray       # centroid of the sphere union (mesh COM is the origin)
    radius_offset: float             # delta added to the inscribed radii
    max_protrusion: float            # max over spheres of (r - distance from centre to surface)
    symmetric_difference: float      # vol(union XOR mesh) / vol(mesh)

    @property
    def volume_error(self) -> float:
        return self.union_volume / self.mesh_volume - 1.0

    def scaled(self, s: float) -> "Packing":
        return Packing(self.spheres * s, self.mesh_volume * s ** 3, self.union_volume * s ** 3,
                       self.inscribed_union_volume * s ** 3, self.union_centroid * s,
                       self.radius_offset * s, self.max_protrusion * s, self.symmetric_difference)


def inside_voxels(mesh: trimesh.Trimesh, pitch: float):
    """Boolean grid of voxel centres inside ``mesh`` and the centre of voxel (0, 0, 0).

    One padding layer of outside voxels surrounds the solid.
    """
    lo, hi = mesh.bounds
    n = np.ceil((hi - lo) / pitch).astype(int) + 3
    # centre the grid on the box; a tiny irrational shift keeps rays off edges and vertices
    origin = (lo + hi) / 2 - pitch * (n - 1) / 2 + pitch * np.array([3.1e-4, 1.7e-4, 0.0])
    for attempt in range(4):
        mask = _parity_fill(mesh, origin, pitch, n)
        if mask is not None:
            return mask, origin
        origin = origin + pitch * np.array([1.3e-3, 2.9e-3, 0.0]) * (attempt + 1)
    raise FlumeInputError("mesh", "surface", "a closed surface that rays cross an even number of times")


def _parity_fill(mesh, origin, pitch, n):
    xs = origin[0] + pitch * np.arange(n[0])
    ys = origin[1] + pitch * np.arange(n[1])
    zs = origin[2] + pitch * np.arange(n[2])
    px, py = (a.ravel() for a in np.meshgrid(xs, ys, indexing="ij"))
    tri = mesh.triangles
    cols, zhit = [], []
    with np.errstate(divide="ignore", invalid="ignore"):
        for s in range(0, len(tri), 256):
            a, b, c = tri[s:s + 256, 0], tri[s:s + 256, 1], tri[s:s + 256, 2]
            e0, e1 = b[:, :2] - a[:, :2], c[:, :2] - a[:, :2]
            den = e0[:, 0] * e1[:, 1] - e1[:, 0] * e0[:, 1]
            dx = px[None, :] - a[:, 0, None]
            dy = py[None, :] - a[:, 1, None]
            u = (dx * e1[:, 1, None] - e1[:, 0, None] * dy) / den[:, None]
            v = (e0[:, 0, None] * dy - dx * e0[:, 1, None]) / den[:, None]
            hit = (den[:, None] != 0) & (u >= 0) & (v >= 0) & (u + v <= 1)
            ti, ci = np.nonzero(hit)
            zhit.append(a[ti, 2] + u[ti, ci] * (b[ti, 2] - a[ti, 2]) + v[ti, ci] * (c[ti, 2] - a[ti, 2]))
            cols.append(ci)
    col, z = np.concatenate(cols), np.concatenate(zhit)
    order = np.lexsort((z, col))
    col, z = col[order], z[order]
    ids = np.arange(len(px))
    start, end = np.searchsorted(col, ids), np.searchsorted(col, ids, side="right")
    if np.any((end - start) % 2):
        return None
    mask = np.zeros((len(px), n[2]), dtype=bool)
    for ci in np.nonzero(end > start)[0]:
        mask[ci] = np.searchsorted(z[start[ci]:end[ci]], zs) % 2 == 1
    return mask.reshape(tuple(n))


def _surface_distance(mesh, points) -> np.ndarray:
    return np.abs(trimesh.proximity.closest_point(mesh, np.atleast_2d(points))[1])


def pack_spheres(mesh: trimesh.Trimesh, n_spheres: int = 12, min_radius_ratio: float = 0.3,
                 overlap: float = 0.6, resolution: int = 40, match_volume: bool = True) -> Packing:
    """Clump of at most ``n_spheres`` spheres for a closed ``mesh`` (see module docstring).

    ``resolution`` is the number of voxels across the mesh's shortest bounding-box edge.
    """
    n_spheres = check_int("spheres_per_clump", n_spheres, 1, MAX_SPHERES_PER_CLUMP)
    min_radius_ratio = check_range("min_radius_ratio", min_radius_ratio, 0.0, 1.0)
    overlap = check_range("overlap", overlap, 0.0, 1.0, hi_open=True)
    resolution = check_int("resolution", resolution, 8, 400)
    pitch = float(mesh.extents.min()) / resolution
    mask, origin = inside_voxels(mesh, pitch)
    centroid = mesh.center_mass
    spheres = []
    r_first = None
    for _ in range(n_spheres):
        edt = ndimage.distance_transform_edt(mask, sampling=pitch)
        dmax = edt.max()
        if dmax <= 0:
            break
        cand = np.argwhere(edt >= dmax * (1 - 1e-12))
        pts = origin + pitch * cand
        k = int(np.argmax(np.linalg.norm(pts - centroid, axis=1)))   # ties: farthest from centroid
        centre, idx = pts[k], cand[k]
        r = min(dmax, float(_surface_distance(mesh, centre)[0]))
        if r_first is None:
            r_first = r
        if r < min_radius_ratio * r_first or r <= 0:
            break
        spheres.append([*centre, r])
        reach = int(np.ceil(r / pitch)) + 1
        lo = np.maximum(idx - reach, 0)
        hi = np.minimum(idx + reach + 1, mask.shape)
        box = tuple(slice(lo[j], hi[j]) for j in range(3))
        g = np.stack(np.meshgrid(*(np.arange(lo[j], hi[j]) for j in range(3)), indexing="ij"), -1)
        near = np.linalg.norm(origin + pitch * g - centre, axis=-1) <= (1.0 - overlap) * r
        mask[box] &= ~near
    if not spheres:
        raise FlumeInputError("resolution", resolution, "a voxel resolution that resolves the mesh interior")
    sph = np.array(spheres, dtype=float)
    vol_mesh = float(mesh.volume)
    v_inscribed, _ = sphere_union(sph)
    delta = 0.0
    if match_volume and v_inscribed < vol_mesh:
        f = lambda d: sphere_union(_grow(sph, d))[0] - vol_mesh  # noqa: E731
        hi_d = 0.05 * float(mesh.extents.max())
        while f(hi_d) < 0:
            hi_d *= 2
        delta = brentq(f, 0.0, hi_d, xtol=1e-6 * float(mesh.extents.min()))
    sph = _grow(sph, delta)
    v_union, union = sphere_union(sph)
    centroid_u = _centroid(union)
    inter = union ^ _to_manifold(mesh)
    protrusion = float(np.max(sph[:, 3] - _surface_distance(mesh, sph[:, :3])))
    return Packing(sph, vol_mesh, v_union, v_inscribed, centroid_u - centroid, float(delta), protrusion,
                   float((v_union + vol_mesh - 2 * inter.volume()) / vol_mesh))


def _grow(sph: np.ndarray, delta: float) -> np.ndarray:
    out = sph.copy()
    out[:, 3] += delta
    return out


def sphere_union(spheres: np.ndarray):
    """(volume, manifold) of the union of spheres (n, 4)."""
    unit = manifold3d.Manifold.sphere(1.0, _SEGMENTS)
    k = (4.0 / 3.0 * np.pi / unit.volume()) ** (1.0 / 3.0)
    parts = [manifold3d.Manifold.sphere(float(r) * k, _SEGMENTS).translate((float(x), float(y), float(z)))
             for x, y, z, r in np.asarray(spheres, dtype=float)]
    union = manifold3d.Manifold.batch_boolean(parts, manifold3d.OpType.Add)
    return float(union.volume()), union


def _to_manifold(mesh: trimesh.Trimesh) -> manifold3d.Manifold:
    return manifold3d.Manifold(manifold3d.Mesh(vert_properties=np.asarray(mesh.vertices, dtype=np.float32),
                                               tri_verts=np.asarray(mesh.faces, dtype=np.uint32)))


def _centroid(man: manifold3d.Manifold) -> np.ndarray:
    m = man.to_mesh()
    tm = trimesh.Trimesh(np.asarray(m.vert_properties)[:, :3], np.asarray(m.tri_verts), process=False)
    return np.asarray(tm.center_mass, dtype=float)
