"""Planar triangulations in 2-D, before they are placed in 3-D.

Two meshers, both without new dependencies:

* :func:`rect_grid`, a structured grid for rectangles, with cells close to square so
  that no triangle is a sliver (LIGGGHTS warns below 0.5 deg and we aim far higher);
* :func:`conforming_mesh`, a small Delaunay-refinement mesher (Ruppert's rules) on top of
  ``scipy.spatial.Delaunay``, for polygons with holes (the perforated sheet) and the
  non-convex sidewalls.  Shewchuk's ``triangle`` would do this too, but its licence
  forbids commercial redistribution, which does not sit with this GPL project.

All triangles come out counter-clockwise in the 2-D coordinates.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial import Delaunay, cKDTree

from ..errors import MeshError


def triangle_angles_deg(points: np.ndarray, tris: np.ndarray) -> np.ndarray:
    """(T, 3) interior angles (degrees) at each triangle's vertices; 2-D or 3-D points."""
    p = np.asarray(points, float)[np.asarray(tris)]
    out = np.empty((len(p), 3))
    for k in range(3):
        a = p[:, (k + 1) % 3] - p[:, k]
        b = p[:, (k + 2) % 3] - p[:, k]
        cos = (a * b).sum(1) / (np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1))
        out[:, k] = np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))
    return out


def min_angles_deg(points: np.ndarray, tris: np.ndarray) -> np.ndarray:
    """Smallest interior angle of each triangle (degrees)."""
    return triangle_angles_deg(points, tris).min(axis=1)


def signed_areas(points: np.ndarray, tris: np.ndarray) -> np.ndarray:
    p = np.asarray(points, float)[np.asarray(tris)]
    a, b = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
    return 0.5 * (a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0])


def rect_grid(len1: float, len2: float) -> tuple[np.ndarray, np.ndarray]:
    """[0, len1] x [0, len2] as a grid of near-square cells, two triangles each.

    The short side gets one cell and the long side round(long/short) cells, so the cell
    aspect ratio stays within 1.5 (smallest angle >= 33.7 deg) with the fewest triangles.
    """
    n1, n2 = (max(1, round(len1 / len2)), 1) if len1 >= len2 else (1, max(1, round(len2 / len1)))
    return grid(len1, len2, n1, n2)


def grid(len1: float, len2: float, n1: int, n2: int) -> tuple[np.ndarray, np.ndarray]:
    """An n1 x n2 cell grid; cell (row j along axis 2, column i along axis 1) is cell
    k = j*n1 + i and owns triangles 2k and 2k+1 (the pads rely on this order)."""
    a = np.linspace(0.0, len1, n1 + 1)
    b = np.linspace(0.0, len2, n2 + 1)
    pts = np.array([(x, y) for y in b for x in a])
    tris = []
    for j in range(n2):
        for i in range(n1):
            p00 = j * (n1 + 1) + i
            p10, p01, p11 = p00 + 1, p00 + n1 + 1, p00 + n1 + 2
            tris += [(p00, p10, p11), (p00, p11, p01)]
    return pts, np.array(tris, dtype=np.int64)


def ring_edges(ring: np.ndarray) -> np.ndarray:
    """(K, 2, 2) edges of a closed polygon given as (K, 2) vertices."""
    ring = np.asarray(ring, float)
    return np.stack([ring, np.roll(ring, -1, axis=0)], axis=1)


def even_odd_inside(edges: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Even-odd rule: is each point x (N, 2) inside the rings whose edges are given?

    ``edges`` is (K, 2, 2), shared by all points, or (N, K, 2, 2), one set per point.
    Zero-length (padding) edges never count as a crossing.
    """
    x = np.asarray(x, float)
    e = np.asarray(edges, float)
    if e.ndim == 3:
        e = e[None]
    xa, ya = e[..., 0, 0], e[..., 0, 1]
    xb, yb = e[..., 1, 0], e[..., 1, 1]
    px, py = x[:, 0:1], x[:, 1:2]
    straddles = (ya > py) != (yb > py)
    with np.errstate(divide="ignore", invalid="ignore"):
        x_cross = xa + (py - ya) * (xb - xa) / (yb - ya)
    crossings = straddles & (px < x_cross)
    return (crossings.sum(axis=-1) % 2) == 1


def _circumcentres(p: np.ndarray, tris: np.ndarray) -> np.ndarray:
    a, b, c = p[tris[:, 0]], p[tris[:, 1]], p[tris[:, 2]]
    d = 2.0 * (a[:, 0] * (b[:, 1] - c[:, 1]) + b[:, 0] * (c[:, 1] - a[:, 1])
               + c[:, 0] * (a[:, 1] - b[:, 1]))
    a2, b2, c2 = (a ** 2).sum(1), (b ** 2).sum(1), (c ** 2).sum(1)
    ux = (a2 * (b[:, 1] - c[:, 1]) + b2 * (c[:, 1] - a[:, 1]) + c2 * (a[:, 1] - b[:, 1])) / d
    uy = (a2 * (c[:, 0] - b[:, 0]) + b2 * (a[:, 0] - c[:, 0]) + c2 * (b[:, 0] - a[:, 0])) / d
    return np.column_stack([ux, uy])


class _Refiner:
    """Conforming Delaunay refinement: segments are kept Gabriel (no point inside their
    diametral circle), which guarantees they are edges of the unconstrained Delaunay
    triangulation; bad triangles get their circumcentre inserted unless it would
    encroach a segment, in which case the segment is split instead (Ruppert 1995)."""

    def __init__(self, points, segments, inside):
        self.p = [tuple(map(float, q)) for q in points]
        self.segs = {tuple(sorted(map(int, s))) for s in segments}
        self.inside = inside
        self.apex = self._small_angle_apexes()

    def _small_angle_apexes(self) -> set[int]:
        """Input vertices where two segments meet at < 60 deg.  A triangle whose smallest
        angle sits in such a corner cannot be improved, and trying makes Ruppert's
        refinement cycle (e.g. where a hole's rim meets the sheet's edge at a notch)."""
        p = self._array()
        spokes: dict[int, list] = {}
        for i, j in self.segs:
            spokes.setdefault(i, []).append(p[j] - p[i])
            spokes.setdefault(j, []).append(p[i] - p[j])
        apex = set()
        for v, vec in spokes.items():
            u = np.array(vec) / np.linalg.norm(vec, axis=1)[:, None]
            cos = u @ u.T
            np.fill_diagonal(cos, -1.0)
            if cos.max() > 0.5:
                apex.add(v)
        return apex

    def _array(self):
        return np.array(self.p)

    def _split(self, seg):
        """Split a segment at its midpoint, or, if one end is a small-angle apex, on the
        power-of-two "concentric shell" around that apex closest to the midpoint: the
        segments meeting there then get split at the same radii and stop encroaching
        each other (otherwise they would split each other forever)."""
        i, j = seg
        a, b = np.array(self.p[i]), np.array(self.p[j])
        t = 0.5
        if (i in self.apex) != (j in self.apex):
            length = float(np.linalg.norm(b - a))
            shell = 2.0 ** round(math.log2(length / 2.0))
            t = shell / length if i in self.apex else 1.0 - shell / length
        self.p.append(tuple(a + t * (b - a)))
        k = len(self.p) - 1
        self.segs.discard(seg)
        self.segs.update({tuple(sorted((i, k))), tuple(sorted((k, j)))})

    def _encroached(self, probes=None):
        """Segments with a point strictly inside their diametral circle.

        With ``probes`` (candidate points not yet inserted) returns, per encroached
        segment, which probes encroach it; otherwise tests the mesh's own points."""
        p = self._array()
        segs = np.array(sorted(self.segs))
        mid = 0.5 * (p[segs[:, 0]] + p[segs[:, 1]])
        half = 0.5 * np.linalg.norm(p[segs[:, 1]] - p[segs[:, 0]], axis=1)
        tree = cKDTree(p if probes is None else probes)
        hits = tree.query_ball_point(mid, half * (1.0 - 1e-9))
        out = []
        for k, h in enumerate(hits):
            if probes is None:
                h = [q for q in h if q not in (segs[k, 0], segs[k, 1])]
            if h:
                out.append((tuple(segs[k]), h))
        return out

    def triangulate(self):
        p = self._array()
        tris = Delaunay(p).simplices
        area = signed_areas(p, tris)
        tris[area < 0] = tris[area < 0][:, [0, 2, 1]]
        keep = self.inside(p[tris].mean(axis=1)) & (np.abs(area) > 1e-14)
        return p, tris[keep]

    def _make_gabriel(self):
        while True:
            enc = self._encroached()
            if not enc:
                return
            for seg, _h in enc:
                self._split(seg)

    def run(self, min_angle_deg: float, max_rounds: int = 60):
        for _ in range(max_rounds):
            self._make_gabriel()
            p, tris = self.triangulate()
            angles = triangle_angles_deg(p, tris)
            ang = angles.min(axis=1)
            at = tris[np.arange(len(tris)), angles.argmin(axis=1)]
            is_bad = (ang < min_angle_deg) & ~np.isin(at, list(self.apex))
            if not is_bad.any():
                return p, tris
            bad = tris[is_bad][np.argsort(ang[is_bad])]   # worst first
            cc = _circumcentres(p, bad)
            enc = self._encroached(probes=cc)
            blocked = set()
            for seg, h in enc:
                blocked.update(h)
                self._split(seg)
            ok = np.array([k for k in range(len(cc)) if k not in blocked], dtype=int)
            if ok.size:
                ok = ok[self.inside(cc[ok])]
            # insert many circumcentres per round, but not two close to each other
            size = np.sqrt(np.abs(signed_areas(p, bad)))
            chosen: list[int] = []
            for k in ok:
                if all(np.hypot(*(cc[k] - cc[c])) > 0.5 * size[k] for c in chosen):
                    chosen.append(k)
            self.p.extend(tuple(cc[k]) for k in chosen)
            if not enc and not chosen:
                break   # nothing more can be done (should not happen)
        self._make_gabriel()
        return self.triangulate()


def conforming_mesh(points, segments, inside, min_angle_deg: float = 25.0
                    ) -> tuple[np.ndarray, np.ndarray]:
    """Quality triangulation of a planar straight-line graph.

    ``points`` (N, 2) and ``segments`` (M, 2) index pairs give the boundary (outer and
    hole rings; extra interior points are welcome as seeds).  ``inside(x)`` tells which
    triangle centroids belong to the domain.  Returns (points, triangles), every segment
    (possibly split into collinear pieces) an edge of the result, every angle
    >= ``min_angle_deg`` where the input's own angles allow (keep it <= ~28 deg).
    """
    ref = _Refiner(points, segments, inside)
    p, tris = ref.run(min_angle_deg)
    edges = {tuple(sorted(e)) for t in tris for e in ((t[0], t[1]), (t[1], t[2]), (t[2], t[0]))}
    missing = [s for s in ref.segs if s not in edges]
    if missing:  # a bug, not an input error: the domain's boundary would be wrong
        raise MeshError(f"conforming_mesh lost {len(missing)} boundary segments")
    used = np.unique(tris)
    remap = -np.ones(len(p), dtype=np.int64)
    remap[used] = np.arange(used.size)
    return p[used], remap[tris]
