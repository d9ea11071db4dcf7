"""Angle of repose of a heap from its final particle positions (the heap test, Table 5).

The method (``repose_angle``), chosen to be robust for a heap only three or four stones high:

1. **Free surface.** A height field is ray-cast from above on a square grid of ``cell_m``:
   at each cell centre the height is that of the highest sphere surface above it,
   ``max(z + sqrt(r^2 - rho^2))`` over the spheres whose horizontal distance ``rho`` to the
   centre is below their radius, minus the base height; cells above bare plate are 0.
2. **Radial profile along the spreading directions.** Cells are binned in rings of ``ring_m``
   by their horizontal distance ``d`` from the heap's axis (a vertical line through ``axis_xy``:
   for the heap test the inner corner of the two hopper walls that stay), over the directions
   in ``sector_deg`` (the open side of the hopper).  A ring's height is the ``quantile``
   (default 0.9) of its cells' heights -- the upper envelope of the surface, so gaps between
   stones do not count as surface -- then a running median over three rings, so one stone
   stacked on another does not make a crest or a toe.
3. **Top and toe.** The crest is the highest ring (height ``H`` at ``d_c``); the toe is where
   the profile, going outward from the crest, first crosses half a stone's height
   (``toe_height_m / 2``: beyond it the rings are mostly bare plate), at ``d_t``
   (interpolated between rings).
4. **The angle of repose is that of the line from the top of the heap to its toe**,
   ``atan(H / (d_t - d_c))`` -- what a ruler on a photograph of the heap gives (tan = height
   over run-out).  Also reported: the Theil-Sen slope of the profile between the crest
   plateau (above 0.9 H) and the toe (``flank_angle_deg``, with 95 % bounds), and the angle in
   ``n_sectors`` sub-sectors (``sector_angles_deg``: how round the heap is).
   A crest below 1.5 ``toe_height_m`` is no heap (the stones lie in one layer, as spheres
   without rolling resistance do): the angle is 0 (``collapsed``).

For a cone of small stones the top-to-toe angle is the cone's (``synthetic_heap`` checks it in
the tests); for a heap only a few stones high the toe's single layer and the rounded crest make
it a few degrees lower than the slope of the heap's middle, and both values scatter by several
degrees from heap to heap: an ensemble of heaps is measured.

Input: spheres as an (n, 4) array ``x y z r`` in metres (a final ``dump custom`` of every
sphere: for clumps each clump sphere, for spheres each stone).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pandas as pd
from scipy import ndimage, stats

from liggghts_flume.errors import FlumeInputError, NotMeasurable, check_int, check_positive, check_range

COLLAPSE_LAYERS = 1.5   # a crest below 1.5 toe heights (one layer of stones) is no heap


@dataclass(frozen=True)
class ReposeFit:
    """The measured angle and what it was measured from (SI, degrees)."""

    angle_deg: float                 # top-to-toe angle over all spreading directions
    crest_height_m: float            # H: the highest ring above the base
    crest_distance_m: float          # d_c
    toe_distance_m: float            # d_t
    flank_angle_deg: float = math.nan    # Theil-Sen slope between the crest plateau and the toe
    flank_lo_deg: float = math.nan
    flank_hi_deg: float = math.nan
    n_rings: int = 0                 # rings in the flank fit
    sector_angles_deg: tuple[float, ...] = ()
    ring_distance_m: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    ring_height_m: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    ring_used: np.ndarray = field(default_factory=lambda: np.zeros(0, bool), repr=False)
    intercept_m: float = math.nan    # of the flank line
    collapsed: bool = False          # no heap: the crest is about one layer high

    @property
    def sector_sd_deg(self) -> float:
        a = np.array([v for v in self.sector_angles_deg if math.isfinite(v)])
        return float(a.std(ddof=1)) if len(a) > 1 else float("nan")

    def to_dict(self) -> dict:
        return {"angle_deg": self.angle_deg, "crest_height_m": self.crest_height_m,
                "crest_distance_m": self.crest_distance_m,
                "toe_distance_m": self.toe_distance_m,
                "flank_angle_deg": self.flank_angle_deg, "flank_lo_deg": self.flank_lo_deg,
                "flank_hi_deg": self.flank_hi_deg, "n_rings": self.n_rings,
                "sector_angles_deg": list(self.sector_angles_deg),
                "sector_sd_deg": self.sector_sd_deg, "intercept_m": self.intercept_m,
                "collapsed": self.collapsed}


def height_field(spheres, x_edges, y_edges, base_z: float = 0.0) -> np.ndarray:
    """Ray-cast surface height above ``base_z`` at the cell centres of a grid (ny, nx)."""
    s = _spheres(spheres)
    xc = 0.5 * (np.asarray(x_edges)[1:] + np.asarray(x_edges)[:-1])
    yc = 0.5 * (np.asarray(y_edges)[1:] + np.asarray(y_edges)[:-1])
    h = np.zeros((len(yc), len(xc)))
    if not len(s):
        return h
    for x, y, z, r in s:
        i0, i1 = np.searchsorted(xc, [x - r, x + r])
        j0, j1 = np.searchsorted(yc, [y - r, y + r])
        if i0 >= i1 or j0 >= j1:
            continue
        rho2 = (xc[None, i0:i1] - x) ** 2 + (yc[j0:j1, None] - y) ** 2
        top = np.where(rho2 < r * r, z + np.sqrt(np.clip(r * r - rho2, 0.0, None)) - base_z, 0.0)
        np.maximum(h[j0:j1, i0:i1], top, out=h[j0:j1, i0:i1])
    return np.clip(h, 0.0, None)


def repose_angle(spheres, axis_xy=(0.0, 0.0), *, base_z: float = 0.0,
                 sector_deg: tuple[float, float] = (0.0, 90.0),
                 toe_height_m: float | None = None, cell_m: float | None = None,
                 ring_m: float | None = None, quantile: float = 0.9, n_sectors: int = 3,
                 max_distance_m: float | None = None) -> ReposeFit:
    """The heap's angle of repose (module docstring: height field, ring envelope, top-to-toe).

    ``toe_height_m`` is the size of one stone (default 2.5 median sphere radii; give the
    stones' size for clumps, whose spheres are smaller than the stones); ``ring_m`` defaults to
    a quarter of it, ``cell_m`` to a fifth of ``ring_m``.  Raises :class:`FlumeInputError` for
    bad arguments, ``ValueError`` if the profile has no toe beyond its crest.
    """
    s = _spheres(spheres)
    if len(s) < 3:
        raise FlumeInputError("spheres", f"{len(s)} spheres", "at least 3 spheres to form a heap")
    r_med = float(np.median(s[:, 3]))
    toe = check_positive("toe_height_m", toe_height_m if toe_height_m is not None
                         else 2.5 * r_med, "m")
    ring = check_positive("ring_m", ring_m if ring_m is not None else toe / 4.0, "m")
    cell = check_positive("cell_m", cell_m if cell_m is not None else ring / 5.0, "m")
    quantile = check_range("quantile", quantile, 0.0, 1.0, lo_open=True)
    a0, a1 = (float(v) for v in sector_deg)
    if not 0.0 < a1 - a0 <= 360.0:
        raise FlumeInputError("sector_deg", sector_deg, "(start, end) with 0 < end - start <= 360")
    n_sectors = check_int("n_sectors", n_sectors, 1, 36)
    ax, ay = (float(v) for v in axis_xy)

    reach = max_distance_m if max_distance_m is not None else float(
        np.max(np.hypot(s[:, 0] - ax, s[:, 1] - ay) + s[:, 3])) + 2 * ring
    reach = check_positive("max_distance_m", reach, "m")
    # the grid covers the sector's bounding box only
    phis = np.radians(np.linspace(a0, a1, 181))
    bx = np.concatenate([[0.0], reach * np.cos(phis)])
    by = np.concatenate([[0.0], reach * np.sin(phis)])
    x_edges = np.arange(ax + bx.min() - cell, ax + bx.max() + 2 * cell, cell)
    y_edges = np.arange(ay + by.min() - cell, ay + by.max() + 2 * cell, cell)
    h = height_field(s, x_edges, y_edges, base_z)
    xc = 0.5 * (x_edges[1:] + x_edges[:-1])
    yc = 0.5 * (y_edges[1:] + y_edges[:-1])
    gx, gy = np.meshgrid(xc, yc)
    d = np.hypot(gx - ax, gy - ay)
    rel = (np.degrees(np.arctan2(gy - ay, gx - ax)) - a0) % 360.0
    inside = (rel <= a1 - a0) & (d <= reach)

    dist, env = _envelope(d[inside], h[inside], ring, quantile)
    if not len(env) or env.max() <= 0.0:
        raise NotMeasurable("no sphere above the base in the sector: no heap to measure")
    c = int(np.argmax(env))
    if env[c] < COLLAPSE_LAYERS * toe:
        return ReposeFit(angle_deg=0.0, crest_height_m=float(env[c]),
                         crest_distance_m=float(dist[c]), toe_distance_m=math.nan,
                         flank_angle_deg=0.0, flank_lo_deg=0.0, flank_hi_deg=0.0,
                         sector_angles_deg=(0.0,) * (n_sectors if n_sectors > 1 else 0),
                         ring_distance_m=dist, ring_height_m=env,
                         ring_used=np.zeros(len(dist), bool), collapsed=True)
    top = _top_to_toe(dist, env, toe, ring)
    if top is None:
        raise NotMeasurable(f"the profile does not fall below {toe / 2:.3g} m beyond its crest "
                         f"(at {dist[c]:.3f} m): no toe within {reach:.3f} m")
    angle, crest, toe_d = top
    used, slope, inter, s_lo, s_hi = _flank(dist, env, crest, toe_d)
    sectors = []
    if n_sectors > 1:
        width = (a1 - a0) / n_sectors
        for k in range(n_sectors):
            m = inside & (rel >= k * width) & (rel <= (k + 1) * width)
            sd, se = _envelope(d[m], h[m], ring, quantile)
            r = _top_to_toe(sd, se, toe, ring) if len(se) else None
            sectors.append(r[0] if r is not None else math.nan)
    return ReposeFit(
        angle_deg=angle, crest_height_m=float(env[crest]), crest_distance_m=float(dist[crest]),
        toe_distance_m=float(toe_d), flank_angle_deg=_deg(slope), flank_lo_deg=_deg(s_hi),
        flank_hi_deg=_deg(s_lo), n_rings=int(used.sum()), sector_angles_deg=tuple(sectors),
        ring_distance_m=dist, ring_height_m=env, ring_used=used, intercept_m=float(inter))


def _top_to_toe(dist, env, toe, ring):
    """(angle, crest index, toe distance) of a smoothed profile, or None without a toe."""
    if len(env) < 2:
        return None
    c = int(np.argmax(env))
    below = np.nonzero(env[c:] < 0.5 * toe)[0]
    if not len(below) or below[0] == 0:
        return None
    k = c + below[0]                                   # the first (mostly) bare ring
    level = 0.5 * toe                                  # the toe: where the profile crosses it
    toe_d = float(dist[k - 1] + (env[k - 1] - level) / (env[k - 1] - env[k])
                  * (dist[k] - dist[k - 1]))
    run = toe_d - float(dist[c])
    if run <= 0:
        return None
    return float(np.degrees(np.arctan(env[c] / run))), c, toe_d


def _flank(dist, env, crest, toe_d):
    """Theil-Sen line through the rings between the crest plateau (above 0.9 H) and the toe."""
    used = (np.arange(len(dist)) >= crest) & (dist < toe_d) & (env <= 0.9 * env[crest])
    if used.sum() < 3:
        return used, math.nan, math.nan, math.nan, math.nan
    slope, inter, lo, hi = stats.theilslopes(env[used], dist[used], alpha=0.95)
    return used, float(slope), float(inter), float(lo), float(hi)


def _spheres(spheres) -> np.ndarray:
    s = np.asarray(spheres, dtype=float)
    if s.ndim != 2 or s.shape[1] != 4:
        raise FlumeInputError("spheres", f"array of shape {s.shape}", "an (n, 4) array of x y z r")
    if not np.isfinite(s).all() or (s[:, 3] <= 0).any():
        raise FlumeInputError("spheres", "non-finite values or radii <= 0",
                              "finite x y z and radii > 0")
    return s


def _envelope(d, h, ring, q):
    """Ring centres and the q-quantile of the cell heights in each ring (rings with fewer than
    three cells dropped), smoothed by a running median over three rings."""
    if not len(d):
        return np.zeros(0), np.zeros(0)
    k = np.floor(np.asarray(d) / ring).astype(np.int64)
    by_ring = pd.Series(np.asarray(h, float)).groupby(k)
    count, quantile = by_ring.size(), by_ring.quantile(q)      # linear, as numpy's default
    keep = (count >= 3).to_numpy()
    rings, env = quantile.index.to_numpy()[keep], quantile.to_numpy()[keep]
    if len(env) >= 3:
        env = ndimage.median_filter(env, size=3, mode="nearest")
    return (rings + 0.5) * ring, env


def _deg(slope: float) -> float:
    return float(np.degrees(np.arctan(-slope))) if math.isfinite(slope) else float("nan")


def synthetic_heap(angle_deg: float, *, height_m: float = 0.18, axis_xy=(0.0, 0.0),
                   sector_deg=(0.0, 90.0), r_range_m=(0.012, 0.03), noise_m: float = 0.01,
                   n_strays: int = 8, seed: int = 0) -> np.ndarray:
    """Spheres (n, 4) of a heap whose flank has a known slope (for tests and checks).

    A cone of ``angle_deg`` around ``axis_xy`` over ``sector_deg``, up to ``height_m``, is
    filled with random spheres whose tops follow the cone surface plus Gaussian noise of
    ``noise_m`` (the surface roughness of stones); ``n_strays`` single spheres lie on the plate
    beyond the toe.
    """
    rng = np.random.default_rng(seed)
    t = math.tan(math.radians(check_range("angle_deg", angle_deg, 0.0, 80.0, lo_open=True)))
    reach = height_m / t
    a0, a1 = np.radians(sector_deg[0]), np.radians(sector_deg[1])
    out = []
    # surface layer: dense enough to cover the surface
    area = 0.5 * (a1 - a0) * reach ** 2
    r_mean = float(np.mean(r_range_m))
    n_surface = int(4.0 * area / (math.pi * r_mean ** 2)) + 50
    for _ in range(n_surface):
        rr = reach * math.sqrt(rng.uniform())
        ph = rng.uniform(a0, a1)
        r = rng.uniform(*r_range_m)
        top = height_m - t * rr + rng.normal(0.0, noise_m)
        z = max(top - r, r)
        out.append((axis_xy[0] + rr * math.cos(ph), axis_xy[1] + rr * math.sin(ph), z, r))
        # (the body of the heap under the surface layer would not change the surface)
    for _ in range(n_strays):
        rr = reach * rng.uniform(1.1, 1.6)
        ph = rng.uniform(a0, a1)
        r = rng.uniform(*r_range_m)
        out.append((axis_xy[0] + rr * math.cos(ph), axis_xy[1] + rr * math.sin(ph), r, r))
    return np.array(out)
