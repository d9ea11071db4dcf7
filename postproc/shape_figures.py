"""The figure of the heap calibration on shape (issue 26): the heap's angle against the faceted
stones' angularity (hull vertices) at friction 0.38 without rolling friction, 24 and 12 spheres
a clump, the 16-heap check with rolling friction 0.1, and Table 5's 26.2 +- 0.46 deg.  Reads
the table of every faceted heap (results/calibration/faceted-v1/heap_all_faceted.csv).

``python -m postproc.shape_figures HEAPS.csv OUT.png``
"""

from __future__ import annotations

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.ticker  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402


def plot_shape_heaps(heaps_csv, out_png, target=(26.2, 0.46)) -> Path:
    t = pd.read_csv(heaps_csv)
    plain = ((t["irregularity"] == 0) & (t["overlap"] == 0.7) & (t["min_radius_ratio"] == 0.3)
             & (t["roughness"] == 0) & (t["elongation_lo"] == 0.55) & (t["friction"] == 0.38))
    fig, ax = plt.subplots(figsize=(7.2, 4.4))
    ax.axhspan(target[0] - target[1], target[0] + target[1], color="0.85", zorder=0,
               label="Table 5: 26.2 ± 0.46°")
    groups = [("24 spheres a clump, no rolling friction", (t["spheres_per_clump"] == 24)
               & (t["rolling_friction"] == 0), "o", "C0"),
              ("12 spheres a clump, no rolling friction", (t["spheres_per_clump"] == 12)
               & (t["rolling_friction"] == 0), "^", "0.45"),
              ("24 spheres, rolling friction 0.1 (calibrated)", (t["spheres_per_clump"] == 24)
               & (t["rolling_friction"] == 0.1), "s", "C3")]
    for label, m, mk, col in groups:
        r = t[plain & m]
        if r.empty:
            continue
        ax.scatter(r["vertices"], r["repose_deg"], marker=mk, s=10, alpha=0.35, color=col)
        g = r.groupby("vertices")["repose_deg"].agg(["mean", "std", "count"])
        ax.errorbar(g.index, g["mean"], yerr=g["std"] / np.sqrt(g["count"]), fmt=mk + "-",
                    color=col, ms=7, capsize=3, label=label + " (mean ± SEM)")
        for v, row in g.iterrows():
            ax.annotate(f"{int(row['count'])}", (v, row["mean"]), textcoords="offset points",
                        xytext=(5, 4), fontsize=7, color=col)
    ax.set_xscale("log")
    ax.set_xticks([8, 10, 12, 16, 24, 32, 64])
    ax.get_xaxis().set_major_formatter(matplotlib.ticker.ScalarFormatter())
    ax.get_xaxis().set_minor_formatter(matplotlib.ticker.NullFormatter())
    ax.set_xlabel("hull vertices of the faceted stones (fewer: more angular)")
    ax.set_ylabel("angle of repose (deg)")
    ax.set_title("Heap test, faceted clumps, friction 0.38 (C1, 53 stones; n heaps marked)",
                 fontsize=10)
    ax.legend(fontsize=7.5, loc="lower left")
    fig.tight_layout()
    out = Path(out_png)
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return out


if __name__ == "__main__":
    print(plot_shape_heaps(sys.argv[1], sys.argv[2]))
