"""The perforated ebonite sheet, in its own 2-D coordinates (y across, s up the slope).

Only the sheet's top surface is meshed, with the holes' rims as its inner boundary: a
stone in a hole rests on the rim edges (LIGGGHTS computes edge and corner contacts) or,
if small enough, on the bed 1.5 mm below, which is a separate part.  The hole walls and
the underside would add triangles that no stone can reach first.

Lattice (paper: 202 openings of 5.0 cm, "staggered at 8.0-cm center spacing", read as a
triangular lattice with 8 cm between neighbouring holes):

* columns of holes run down the slope, 8 cm apart along a column; neighbouring columns
  are sqrt(3)/2 * 8 = 6.93 cm apart and shifted by 4 cm along the slope;
* across the flume the pattern is centred on the axis with as many columns as have their
  centre inside the width: 9 columns for 0.6 m.  The outermost hole centres are then at
  +-0.2771 m: their 5 cm circles run 2.1 mm, their polygons' flats 0.2 mm, under the
  sidewalls, where they are clipped (notches in the sheet's edge);
* along the slope only whole holes are used, centred in the slope length: the columns
  alternate 23 and 22 holes on 1.82 m, the centre column taking the 22-hole phase.

That gives 5 x 22 + 4 x 23 = 202 holes, the paper's count.  (The other phase would give
203.  Whole holes only, on both axes, could not exceed ~182: 202 holes at this density
need 1.12 m^2, more than the 1.09 m^2 of the slope, so the real sheet must also have had
holes at or under its edges.)

Each hole is a regular polygon with its vertices on the 5 cm circle and flats facing the
flume's axes (for 8 sides; the open area is 90 % of the circle's).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy.spatial import cKDTree

from .mesh2d import conforming_mesh, even_odd_inside

# Refinement target.  LIGGGHTS only warns below 0.5 deg, and the sheet's extra cost grows with its
# triangles (6-sided holes, 18 % fewer triangles: 0.936 of the perforated run's time), so the
# target is the lowest that keeps triangles well-shaped: 20 deg with no interior seeds gives 2,142
# triangles (smallest angle 21.8 deg) where 25 deg with the lattice's Voronoi vertices as seeds gave
# 2,906 (26.3 deg).  Same surface, same holes: only the triangulation of the flat top differs.
SHEET_MIN_ANGLE_DEG = 20.0


@dataclass(frozen=True, eq=False)
class SheetMesh2D:
    points: np.ndarray      # (P, 2) as (y, s)
    triangles: np.ndarray   # (T, 3), counter-clockwise in (y, s)
    centres: np.ndarray     # (H, 2) hole centres (y, s)
    holes: tuple            # H arrays (K, 2): hole polygons, clipped to the sheet


def hole_centres(length: float, width: float, diameter: float, pitch: float) -> np.ndarray:
    """Hole centres (y, s) of the staggered lattice described in the module docstring."""
    r = diameter / 2.0
    col = pitch * math.sqrt(3.0) / 2.0
    half = width / 2.0
    # odd count (a column on the axis) or even count (straddling it): whichever puts
    # more column centres strictly inside the width; ties go to the odd pattern
    n_odd = 2 * (math.ceil(half / col - 1e-12) - 1) + 1      # at 0, +-col, ...
    n_even = 2 * (math.ceil(half / col + 0.5 - 1e-12) - 1)   # at +-col/2, +-3col/2, ...
    n_cols = n_odd if n_odd >= n_even else n_even
    ys = (np.arange(n_cols) - (n_cols - 1) / 2.0) * col
    avail = length - 2.0 * r
    if avail < 0:
        return np.zeros((0, 2))
    n_half = math.floor(avail / (pitch / 2.0) + 1e-9)   # half-pitch steps that fit
    s0 = r + (avail - n_half * pitch / 2.0) / 2.0
    centre_col = (n_cols - 1) / 2.0
    out = []
    for q, y in enumerate(ys):
        # the centre column takes odd half-steps: 202 holes for the paper's flume
        phase = (int(round(q - centre_col)) + 1) % 2 if n_cols % 2 else q % 2
        for k in range(phase, n_half + 1, 2):
            out.append((y, s0 + k * pitch / 2.0))
    return np.array(out).reshape(-1, 2)


def _clip_to_rect(poly: np.ndarray, width: float, length: float) -> np.ndarray:
    """Sutherland-Hodgman clip of a convex polygon to -W/2 <= y <= W/2, 0 <= s <= L.
    Cut points are put exactly on the edge line so they match the edge's vertices."""
    for axis, value, sign in ((0, -width / 2, 1), (0, width / 2, -1), (1, 0.0, 1), (1, length, -1)):
        out = []
        for i in range(len(poly)):
            a, b = poly[i], poly[(i + 1) % len(poly)]
            a_in, b_in = sign * (a[axis] - value) >= 0, sign * (b[axis] - value) >= 0
            if a_in:
                out.append(a)
            if a_in != b_in:
                t = (value - a[axis]) / (b[axis] - a[axis])
                c = a + t * (b - a)
                c[axis] = value
                out.append(c)
        poly = np.array(out)
    return poly


@lru_cache(maxsize=8)
def sheet_mesh_2d(length: float, width: float, diameter: float, pitch: float,
                  segments: int) -> SheetMesh2D:
    """The sheet's top surface, triangulated: rectangle minus the clipped hole polygons.

    Vertices: the hole polygons and the sheet's corners only, then Delaunay refinement to
    >= SHEET_MIN_ANGLE_DEG.  That is ~11 triangles per hole, 2,142 for the paper's sheet (a
    14,900-triangle sheet made LIGGGHTS 3x slower; see SHEET_MIN_ANGLE_DEG).
    """
    r, half = diameter / 2.0, width / 2.0
    centres = hole_centres(length, width, diameter, pitch)
    theta = (np.arange(segments) + 0.5) * 2.0 * np.pi / segments
    unit = np.column_stack([np.cos(theta), np.sin(theta)])
    tol = 0.2 * 2.0 * r * math.sin(math.pi / segments)   # a fifth of a hole's side
    holes = tuple(_tidy(_clip_to_rect(c + r * unit, width, length), width, length, tol)
                  for c in centres)

    index: dict[tuple, int] = {}

    def vid(pt) -> int:
        key = (round(float(pt[0]), 12), round(float(pt[1]), 12))
        return index.setdefault(key, len(index))

    def sides(pt) -> set[int]:   # which sheet edges a point lies on (two at a corner)
        y, s = pt
        return {k for k, d in enumerate((s, y - half, s - length, y + half)) if abs(d) <= 1e-12}

    segs, on_edge = set(), set()
    for poly in holes:
        ids = [vid(v) for v in poly]
        for i in range(len(ids)):
            seg = tuple(sorted((ids[i], ids[(i + 1) % len(ids)])))
            # a clipped hole's edge lying on the sheet's edge is the notch's open side
            shared = sides(poly[i]) & sides(poly[(i + 1) % len(poly)])
            (on_edge if shared else segs).add(seg)
    for c in ((-half, 0.0), (half, 0.0), (half, length), (-half, length)):
        vid(c)
    pts = np.array(list(index.keys()))
    # the sheet's edges, split at every vertex on them, less the notches' open sides
    for k in range(4):
        axis = 0 if k in (0, 2) else 1
        ids = np.array([i for i, p in enumerate(pts) if k in sides(p)])
        ids = ids[np.argsort(pts[ids, axis])]
        for a, b in zip(ids[:-1], ids[1:]):
            seg = tuple(sorted((int(a), int(b))))
            if seg not in on_edge:
                segs.add(seg)

    tree = cKDTree(centres) if len(centres) else None
    kmax = max((len(h) for h in holes), default=0)
    hole_edges = np.zeros((len(holes), kmax, 2, 2))
    for i, h in enumerate(holes):
        hole_edges[i, :len(h)] = np.stack([h, np.roll(h, -1, axis=0)], axis=1)
        hole_edges[i, len(h):] = h[0]   # zero-length padding

    def inside(x):
        x = np.asarray(x, float)
        ok = (x[:, 0] > -half) & (x[:, 0] < half) & (x[:, 1] > 0.0) & (x[:, 1] < length)
        if tree is not None:
            _, j = tree.query(x)   # holes are disjoint: only the nearest can contain x
            ok &= ~even_odd_inside(hole_edges[j], x)
        return ok

    mesh_pts, tris = conforming_mesh(pts, np.array(sorted(segs)), inside, SHEET_MIN_ANGLE_DEG)
    for a in (mesh_pts, tris, centres):
        a.setflags(write=False)
    return SheetMesh2D(mesh_pts, tris, centres, holes)


def _tidy(poly: np.ndarray, width: float, length: float, tol: float) -> np.ndarray:
    """Snap vertices within ``tol`` of a sheet edge onto it and merge vertices closer than
    ``tol``: a hole grazing an edge would otherwise leave a sliver of sheet or a tiny edge,
    and the refinement would fill it with tiny triangles.  (No-op for the paper's sheet.)"""
    poly = poly.copy()
    for axis, value in ((0, -width / 2), (0, width / 2), (1, 0.0), (1, length)):
        near = np.abs(poly[:, axis] - value) < tol
        poly[near, axis] = value
    out = [poly[0]]
    for v in poly[1:]:
        if np.hypot(*(v - out[-1])) > tol:
            out.append(v)
    if len(out) > 1 and np.hypot(*(out[0] - out[-1])) <= tol:
        out.pop()
    return np.array(out)
