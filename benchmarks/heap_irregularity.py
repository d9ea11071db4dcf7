"""Issue 26: does more irregularity let the faceted-v1 stones stand at 26.2 deg?

The heap calibration checked irregularity 0.35 with 4 heaps only (25.1 +- 2.1 deg, rolling
friction 0); this runs the 16-heap check (fill seeds 11-26, the calibration's verify seeds)
at the irregularities and rolling frictions given, everything else faceted-v1's (10
vertices, 24 spheres, friction 0.38, its drop damping), and writes
results/calibration/faceted-v1/heap_irregularity_<value>.csv.

    python benchmarks/heap_irregularity.py [--rolling 0,0.1] [IRREGULARITY ...]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd

from liggghts_flume.calibrated import calibrated_contact, stone_shape_preset
from liggghts_flume.calibration.pool import heap_point, run_parallel
from liggghts_flume.experiments.heap import HeapTest

CAL = "inputs/calibrated-faceted-v1.toml"
SEEDS = range(11, 27)
OUT = Path("results/calibration/faceted-v1")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--rolling", default="0", help="comma-separated rolling frictions (epsd2)")
    ap.add_argument("irregularity", nargs="*", type=float, default=[0.35])
    a = ap.parse_args()
    values, rolling = a.irregularity, [float(r) for r in a.rolling.split(",")]
    base_shape = stone_shape_preset("faceted-v1")
    base = HeapTest(shape="clumps", base_contact=calibrated_contact("clumps", CAL, parts=("drop",)),
                    spheres_per_clump=24, friction=0.38, stone_shape=base_shape)
    tests = [base.replace(stone_shape=base_shape.replace(irregularity=v),
                          rolling_friction=r, seed=s)
             for v in values for r in rolling for s in SEEDS]
    rows = run_parallel(heap_point, [(t, "runs") for t in tests], workers=2,
                        desc="heaps (irregularity)")
    for row, t in zip(rows, tests):
        row["irregularity"] = t.stone_shape.irregularity
    table = pd.DataFrame(rows)
    for v in values:
        name = OUT / f"heap_irregularity_{v:g}.csv"
        table[table["irregularity"] == v].to_csv(name, index=False)
    g = table.groupby(["irregularity", "rolling_friction"])["repose_deg"]
    print(pd.DataFrame({"mean": g.mean(), "sem": g.sem(), "sd": g.std(), "n": g.count()}).round(2))


if __name__ == "__main__":
    main()
