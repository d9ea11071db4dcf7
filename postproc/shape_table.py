"""The stone shapes' descriptors table (issue 26): per stone-shape variant and shape of C1's
templates (seed 1, the flume's default), the mesh's axis ratios, Zingg class, sphericities,
convexity, edge angularity and the clump's spheres, volume/shape error and bumpiness
(``liggghts_flume.rocks.descriptors``).  ``python -m postproc.shape_table OUT.csv`` writes it.
"""

from __future__ import annotations

import sys
from pathlib import Path

import pandas as pd

from liggghts_flume.rocks import build_cluster
from liggghts_flume.rocks.descriptors import descriptors_table
from liggghts_flume.rocks.shapes import StoneShape


def variants(faceted: StoneShape | None = None) -> list[tuple[str, StoneShape, int]]:
    """(label, stone shape, spheres a clump): the shapes before and after issue 26 and the
    angularities the heap calibration swept."""
    faceted = faceted or StoneShape()
    out = [("rounded-v1, 12 spheres", StoneShape.rounded_v1(), 12),
           ("rounded-v1, 24 spheres", StoneShape.rounded_v1(), 24)]
    out.append((f"faceted-v1 ({faceted.vertices} vertices), 24 spheres", faceted, 24))
    out.append((f"faceted-v1 ({faceted.vertices} vertices), 12 spheres", faceted, 12))
    for v in (8, 9, 16, 32, 64):
        out.append((f"faceted {v} vertices, 24 spheres", faceted.replace(vertices=v), 24))
    return out


def shape_table(faceted: StoneShape | None = None, cluster: str = "C1", seed: int = 1) -> pd.DataFrame:
    frames = []
    for label, shape, n in variants(faceted):
        c = build_cluster(cluster, "clumps", seed, spheres_per_clump=n, stone_shape=shape)
        t = descriptors_table(c)
        t.insert(0, "variant", label)
        frames.append(t)
    return pd.concat(frames, ignore_index=True)


def summary(table: pd.DataFrame) -> pd.DataFrame:
    num = table.select_dtypes("number").columns.drop("shape")
    return table.groupby("variant", sort=False)[list(num)].mean().reset_index()


if __name__ == "__main__":
    from liggghts_flume.calibrated import stone_shape_preset

    out = Path(sys.argv[1] if len(sys.argv) > 1 else "results/shapes/descriptors.csv")
    out.parent.mkdir(parents=True, exist_ok=True)
    t = shape_table(stone_shape_preset("faceted-v1"))
    t.to_csv(out, index=False, float_format="%.4g")
    summary(t).to_csv(out.with_name("descriptors_summary.csv"), index=False, float_format="%.4g")
    print(summary(t).to_string(index=False, float_format=lambda v: f"{v:.3f}"))
