"""The clumps of two campaigns side by side with the spheres (issue 26): from each campaign's
``summary.csv`` (cells of Tables 2-3 with the simulated mean), per shape the log-RMSE over the
measured cells, by slope angle and by location, and at 30 deg the log-RMSE, the mean log ratio
simulated/measured and the set-back walls (x > 0) that no stone reaches (simulated mean below
``UNREACHED_N``, as the criticism's round 2 counts them).

``python -m postproc.compare_campaigns OUT.csv NAME=DIR [NAME=DIR ...]``
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pandas as pd

from liggghts_flume.scoring import rms

UNREACHED_N = 1.5




def compare(campaigns: dict[str, Path]) -> pd.DataFrame:
    rows = []
    for name, d in campaigns.items():
        s = pd.read_csv(Path(d) / "summary.csv")
        s = s[s["measured_mean_N"].notna()]
        for shape, r in s.groupby("shape"):
            at30 = r[r["angle_deg"] == 30]
            walls30 = at30[(at30["location"] == "wall") & (at30["offset_m"] > 0)]
            row = {"campaign": name, "shape": shape, "cells": len(r),
                   "log_rmse": rms(r["log_ratio"]),
                   "mean_log_ratio": float(r["log_ratio"].mean())}
            for a, g in r.groupby("angle_deg"):
                row[f"log_rmse_{int(a)}deg"] = rms(g["log_ratio"])
            for loc, g in r.groupby("location"):
                row[f"log_rmse_{loc}"] = rms(g["log_ratio"])
            row.update({"mean_log_ratio_30deg": float(at30["log_ratio"].mean()),
                        "setback_walls_30deg": len(walls30),
                        "setback_walls_30deg_unreached": int((walls30["sim_mean_N"]
                                                              < UNREACHED_N).sum())})
            rows.append(row)
    return pd.DataFrame(rows)


if __name__ == "__main__":
    out = Path(sys.argv[1])
    camps = dict(a.split("=", 1) for a in sys.argv[2:])
    t = compare({k: Path(v) for k, v in camps.items()})
    t.to_csv(out, index=False, float_format="%.4g")
    out.with_suffix(".json").write_text(json.dumps(t.to_dict(orient="records"), indent=1) + "\n")
    print(t.T.to_string())
