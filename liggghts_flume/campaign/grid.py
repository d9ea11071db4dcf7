"""The paper's campaign as a list of Scenarios.

Tables 2 and 3: clusters C1, C2 x slope angles 30, 45, 60 deg x wall offsets 0, 0.25, 0.40,
0.60 m, three tests each; the simulation adds the shape (spheres, clumps) and replaces the
lab's repeated tests by seeds (each seed a new random cluster: sizes, shapes, packing and
orientations in the release box).  3 seeds -> 2 x 3 x 4 x 2 x 3 = 144 runs.

Every Scenario keeps the default contact model (``Scenario.contact=None``: the calibration
of its shape in inputs/calibrated.toml, the paper's Table 6 where that is absent).
"""

from __future__ import annotations

import dataclasses
from typing import Iterable, Sequence

from ..constants import SHAPES as _SHAPES
from ..errors import FlumeInputError, check_int
from ..scenario import Scenario

CLUSTERS = ("C1", "C2")
ANGLES_DEG = (30.0, 45.0, 60.0)
OFFSETS_M = (0.0, 0.25, 0.40, 0.60)
SHAPES = tuple(reversed(_SHAPES))     # the campaign tables' row order: spheres, clumps
KEYS = ("cluster", "angle_deg", "offset_m", "shape", "seed")


def _seeds(seeds: int | Sequence[int]) -> tuple[int, ...]:
    if isinstance(seeds, int):
        return tuple(range(1, check_int("seeds", seeds, 1, 1000) + 1))
    out = tuple(int(s) for s in seeds)
    if not out or len(set(out)) != len(out):
        raise FlumeInputError("seeds", seeds, "a count >= 1 or a list of distinct seeds")
    return out


def cell_scenario(base: Scenario, cluster: str, angle_deg: float, offset_m: float, shape: str,
                  seed: int) -> Scenario:
    """``base`` at one cell of the grid (the contact follows the shape, see Scenario.replace)."""
    flume = dataclasses.replace(base.flume, slope_angle_deg=float(angle_deg),
                                wall_offset_m=float(offset_m))
    return base.replace(flume=flume, cluster=cluster, shape=shape, seed=int(seed))


def grid(*, clusters: Iterable[str] = CLUSTERS, angles_deg: Iterable[float] = ANGLES_DEG,
         offsets_m: Iterable[float] = OFFSETS_M, shapes: Iterable[str] = SHAPES,
         seeds: int | Sequence[int] = 3, base: Scenario | None = None) -> list[Scenario]:
    """The cross product, in a fixed order (cluster, angle, offset, shape, seed)."""
    base = base or Scenario()
    return [cell_scenario(base, c, a, o, s, k)
            for c in clusters for a in angles_deg for o in offsets_m for s in shapes
            for k in _seeds(seeds)]


def paper_grid(seeds: int | Sequence[int] = 3, base: Scenario | None = None) -> list[Scenario]:
    """The full campaign: 48 configurations x ``seeds`` (144 runs for 3 seeds)."""
    return grid(seeds=seeds, base=base)


def small_grid(seeds: int | Sequence[int] = 2, base: Scenario | None = None) -> list[Scenario]:
    """A quick look (8 runs for 2 seeds, ~15 min on 2 cores): C1 at 45 deg, wall at the toe
    and at 0.40 m, spheres and clumps.  Both are measured cells (Table 2; Table 3 at 0.40 m)."""
    return grid(clusters=("C1",), angles_deg=(45.0,), offsets_m=(0.0, 0.40), seeds=seeds,
                base=base)


def scenario_keys(s: Scenario) -> dict:
    """The grid keys of a Scenario (the columns that identify a run in runs.csv)."""
    return {"cluster": s.cluster, "angle_deg": float(s.flume.slope_angle_deg),
            "offset_m": round(float(s.flume.wall_offset_m), 4), "shape": s.shape,
            "seed": int(s.seed)}


def settle_group(s: Scenario) -> str:
    """Scenarios with the same group settle the same packing (the settling never sees the wall:
    experiments/settle.py); the group is the Scenario with its wall offset set to 0."""
    from ..runstore import canonical_json

    at_toe = s.replace(flume=dataclasses.replace(s.flume, wall_offset_m=0.0))
    return canonical_json(at_toe.to_params())


def relative_cost(s: Scenario) -> float:
    """A run's expected LIGGGHTS cost, up to a factor: (stones)^0.79 x (spheres a stone)^0.37,
    the cost per step measured over 53-400 stones and 1-24 spheres a clump on 2026-12-15
    (0.63 and 0.52 on 2026-12-21: the same order of the paper's runs, C2 clumps, C1 clumps,
    C2 spheres, C1 spheres).  Only the order matters (spread_settle_groups)."""
    from ..rocks.spec import cluster_spec

    n = s.n_stones or cluster_spec(s.cluster).n_stones
    spheres = s.clump_spheres if s.shape == "clumps" else 1
    return n ** 0.79 * spheres ** 0.37


def spread_settle_groups(scenarios: Sequence[Scenario]) -> list[int]:
    """An order of ``scenarios`` (indices) in which the first member of every settle group
    comes before any second member, and so on: workers that start together settle different
    states, and a later offset finds its state already stored instead of waiting for it.
    Within a rank the costlier runs go first (longest first), so that the campaign's last runs
    are short ones and the workers finish close together."""
    rank, seen = [], {}
    for s in scenarios:
        g = settle_group(s)
        rank.append(seen.get(g, 0))
        seen[g] = rank[-1] + 1
    cost = [relative_cost(s) for s in scenarios]
    return sorted(range(len(scenarios)), key=lambda i: (rank[i], -cost[i], i))
