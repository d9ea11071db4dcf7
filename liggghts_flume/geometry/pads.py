"""Sensing pads: n x n cells (paper: 256 = 16 x 16 square cells per TactArray pad).

A pad is a planar rectangle of n x n cells, rows along ``axis_v`` and columns along
``axis_u``, cell k = row * n + col.  LIGGGHTS sees it as two triangles: each contact's
point on the mesh (``compute wall/gran/local pos``) is mapped to its cell by
:meth:`PadLayout.cell_index`.  Why not one pair of triangles a cell: a 512-triangle pad under
resting stones doubled the time a step took (C1 spheres 45 deg, wall 0.25 m off: 22.6 s
against 12.5 s for the same 1.6 s of flow, farm-bench 2026-12-21), and binning by contact
point gave the same cell as the triangle for 31,608 of 31,608 pad contacts of that run.
:meth:`PadLayout.cell_mesh` is the n x n grid (two triangles a cell, cell k owning 2k and
2k+1) for maps and renders.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh

from .mesh2d import grid
from .meshes import planar_mesh


@dataclass(frozen=True, eq=False)
class PadLayout:
    name: str
    origin: np.ndarray        # (3,) corner of cell 0 (row 0, col 0)
    axis_u: np.ndarray        # (3,) unit, along a row (columns advance along it)
    axis_v: np.ndarray        # (3,) unit, rows advance along it
    normal: np.ndarray        # (3,) unit, facing the flow (the side stones hit)
    cell_size_u_m: float
    cell_size_v_m: float
    n: int                    # cells per side

    def __post_init__(self):
        for name in ("origin", "axis_u", "axis_v", "normal"):
            a = np.array(getattr(self, name), dtype=float)
            a.setflags(write=False)
            object.__setattr__(self, name, a)

    @property
    def n_cells(self) -> int:
        return self.n * self.n

    @property
    def size_u_m(self) -> float:
        return self.n * self.cell_size_u_m

    @property
    def size_v_m(self) -> float:
        return self.n * self.cell_size_v_m

    @property
    def cell_centres(self) -> np.ndarray:
        """(n*n, 3) cell centres in cell order."""
        row, col = np.divmod(np.arange(self.n_cells), self.n)
        return (self.origin + np.outer((col + 0.5) * self.cell_size_u_m, self.axis_u)
                + np.outer((row + 0.5) * self.cell_size_v_m, self.axis_v))

    @property
    def cell_areas(self) -> np.ndarray:
        """(n*n,) cell areas (m^2); all equal."""
        return np.full(self.n_cells, self.cell_size_u_m * self.cell_size_v_m)

    @property
    def triangle_cell(self) -> np.ndarray:
        """(2*n*n,) cell index of each triangle of :meth:`cell_mesh`, in its order."""
        return np.repeat(np.arange(self.n_cells), 2)

    def cell_index(self, points, max_distance_m: float | None = None,
                   edge_tolerance_m: float = 0.0) -> np.ndarray:
        """Cell index of each point (N, 3), or -1 outside the pad.

        Points are projected along the pad's normal: contact points lie on the pad, but a
        stone's centre (what some LIGGGHTS outputs give) lies a radius off it.  With
        ``max_distance_m``, points farther than that from the pad's plane also get -1; points
        up to ``edge_tolerance_m`` outside an edge belong to the edge cell.
        """
        p = np.atleast_2d(np.asarray(points, dtype=float)) - self.origin
        a = p @ self.axis_u / self.cell_size_u_m
        b = p @ self.axis_v / self.cell_size_v_m
        tu, tv = edge_tolerance_m / self.cell_size_u_m, edge_tolerance_m / self.cell_size_v_m
        ok = (a >= -tu) & (a <= self.n + tu) & (b >= -tv) & (b <= self.n + tv)
        col = np.clip(np.floor(a).astype(np.int64), 0, self.n - 1)
        row = np.clip(np.floor(b).astype(np.int64), 0, self.n - 1)
        if edge_tolerance_m == 0.0:   # the far edges themselves are outside, as before
            ok &= (a < self.n) & (b < self.n)
        if max_distance_m is not None:
            ok &= np.abs(p @ self.normal) <= max_distance_m
        return np.where(ok, row * self.n + col, -1)

    def contact_cell(self, points, tolerance_m: float = 1e-6) -> np.ndarray:
        """Cell of each contact point on the pad's mesh (N, 3): a point on an edge can round
        to just outside the rectangle, and within ``tolerance_m`` (m, also off the plane) it
        goes to the edge cell; a point farther off is not on this pad and gets -1."""
        return self.cell_index(points, max_distance_m=tolerance_m, edge_tolerance_m=tolerance_m)

    def mesh(self) -> trimesh.Trimesh:
        """The pad as LIGGGHTS meshes it: the rectangle in two triangles."""
        pts, tris = grid(self.size_u_m, self.size_v_m, 1, 1)
        return planar_mesh(pts, tris, self.origin, self.axis_u, self.axis_v, self.normal)

    def cell_mesh(self) -> trimesh.Trimesh:
        """The n x n cells, two triangles a cell (cell k owns triangles 2k and 2k+1)."""
        pts, tris = grid(self.size_u_m, self.size_v_m, self.n, self.n)
        # planar_mesh only flips all triangles at once, so the cell order is kept
        return planar_mesh(pts, tris, self.origin, self.axis_u, self.axis_v, self.normal)

    def to_dict(self) -> dict:
        """JSON-able description (the keys ``postproc.run.PadInfo`` reads)."""
        return {"name": self.name, "n": self.n, "origin": self.origin.tolist(),
                "axis_u": self.axis_u.tolist(), "axis_v": self.axis_v.tolist(),
                "normal": self.normal.tolist(), "size_u_m": self.size_u_m,
                "size_v_m": self.size_v_m, "cell_area_m2": self.cell_areas.tolist(),
                "cell_size_u_m": self.cell_size_u_m, "cell_size_v_m": self.cell_size_v_m,
                "cells_by": "contact_point"}
