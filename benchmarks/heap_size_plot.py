"""Issue 26: the heap's angle and scatter against its size (the cluster's stones x copies).

Reads results/calibration/faceted-v1/heap_vertices_10_seeds11-18{,_x2,_x3}.csv (written by
``benchmarks/heap_shape_check.py --field vertices --copies N --seeds 11-18 --rolling 0.1 10``)
and draws heap_size.png beside them: each heap, the mean with its SEM, and Table 5's
26.2 +- 0.46 deg (30 lab heaps, mean +- SD).

    python benchmarks/heap_size_plot.py
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402

DIR = Path("results/calibration/faceted-v1")
FILES = {1: "heap_vertices_10_seeds11-18.csv", 2: "heap_vertices_10_seeds11-18_x2.csv",
         3: "heap_vertices_10_seeds11-18_x3.csv"}
LAB_DEG, LAB_SD_DEG = 26.2, 0.46          # Table 5: 30 heaps


def main() -> None:
    rows = []
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.axhspan(LAB_DEG - LAB_SD_DEG, LAB_DEG + LAB_SD_DEG, color="0.85",
               label="lab, Table 5 (mean ± SD of 30)")
    for copies, name in FILES.items():
        d = pd.read_csv(DIR / name)
        n = int(d["n_stones"].iloc[0])
        ax.scatter([n] * len(d), d["repose_deg"], s=12, color="C0", alpha=0.5)
        m, sem, sd = d["repose_deg"].mean(), d["repose_deg"].sem(), d["repose_deg"].std()
        ax.errorbar([n], [m], yerr=[sem], fmt="o", color="C3", capsize=4)
        rows.append({"copies": copies, "n_stones": n, "heaps": len(d), "mean_deg": round(m, 2),
                     "sem_deg": round(sem, 2), "sd_deg": round(sd, 2),
                     "crest_height_m": round(d["crest_height_m"].mean(), 3),
                     "toe_distance_m": round(d["toe_distance_m"].mean(), 3)})
    ax.errorbar([], [], yerr=[], fmt="o", color="C3", capsize=4, label="simulated, mean ± SEM")
    ax.set_xlabel("stones in the heap (C1's 53 × copies)")
    ax.set_ylabel("angle of repose (deg, the calibration's measure)")
    ax.set_title("faceted-v1, friction 0.38, rolling friction 0.1")
    ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    fig.savefig(DIR / "heap_size.png", dpi=120)
    table = pd.DataFrame(rows)
    table.to_csv(DIR / "heap_size_summary.csv", index=False)
    print(table.to_string(index=False))


if __name__ == "__main__":
    main()
