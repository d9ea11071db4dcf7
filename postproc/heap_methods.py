"""How the heap's angle depends on the way it is measured (issue 26, item 3).

The calibration measures each heap by ``repose_angle``'s default: the line from the top of the
heap to its toe on the 0.9-quantile ring envelope of the ray-cast surface, over the open
quadrant (0-90 deg about the hopper's inner corner).  Here the same final spheres are measured
by variants of each choice:

* the fit: top-to-toe (default) or the Theil-Sen flank slope between the crest plateau (above
  0.9 H) and the toe (``flank``);
* the envelope: ring quantile 0.5 (median surface), 0.9 (default) or 1.0 (highest cell);
* the face: the sub-sectors 0-30 deg (the face that spread through the removed wall x = W),
  30-60 deg (the diagonal, the corner between the two removed walls) and 60-90 deg (the face
  through the removed wall y = W);
* the toe: where the profile falls below half a stone (default) or a whole stone.

``method_table(run_dirs)`` gives one row per heap and method; ``method_summary`` the mean, SD,
SEM and n per method.  Reads run directories only (final_particles.txt, manifest.json).

    python -m postproc.heap_methods runs/heap-* --out heap_methods.csv
      -> heap_methods.csv (a row per heap and method) and heap_methods_summary.csv
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from .readers import read_dump_custom
from .repose import repose_angle
from .run_files import RunFiles

METHODS = {
    "top-to-toe, q0.9, 0-90 (calibration)": {},
    "flank Theil-Sen, q0.9, 0-90": {"_flank": True},
    "top-to-toe, q0.5, 0-90": {"quantile": 0.5},
    "top-to-toe, q1.0, 0-90": {"quantile": 1.0},
    "top-to-toe, face 0-30 (x side)": {"sector_deg": (0.0, 30.0)},
    "top-to-toe, diagonal 30-60": {"sector_deg": (30.0, 60.0)},
    "top-to-toe, face 60-90 (y side)": {"sector_deg": (60.0, 90.0)},
    "top-to-toe, toe at one stone": {"_toe_factor": 2.0},
}


def _spheres(run_dir: Path) -> np.ndarray:
    df = read_dump_custom(RunFiles(run_dir).final_particles)
    return df[["x", "y", "z", "radius"]].to_numpy()


def method_table(run_dirs) -> pd.DataFrame:
    rows = []
    for d in run_dirs:
        d = Path(d)
        m = RunFiles(d).read_manifest()
        s = _spheres(d)
        toe = float(m["median_d_eq_m"])
        for name, kw in METHODS.items():
            kw = dict(kw)
            flank = kw.pop("_flank", False)
            toe_h = toe * kw.pop("_toe_factor", 1.0)
            kw.setdefault("sector_deg", (0.0, 90.0))
            try:
                fit = repose_angle(s, axis_xy=(0.0, 0.0), base_z=0.0, toe_height_m=toe_h, **kw)
                a = fit.flank_angle_deg if flank else fit.angle_deg
            except (ValueError, ArithmeticError):     # no toe / no heap in that sector
                a = math.nan
            rows.append({"run_dir": str(d), "seed": m["parameters"].get("seed"),
                         "method": name, "angle_deg": a})
    return pd.DataFrame(rows)


def method_summary(table: pd.DataFrame) -> pd.DataFrame:
    g = table.groupby("method", sort=False)["angle_deg"]
    out = pd.DataFrame({"mean_deg": g.mean(), "sd_deg": g.std(ddof=1),
                        "n": g.count()})
    out["sem_deg"] = out["sd_deg"] / np.sqrt(out["n"])
    base = out.iloc[0]["mean_deg"]
    out["minus_calibration_deg"] = out["mean_deg"] - base
    return out.reset_index()


def main(argv=None) -> int:
    import argparse

    ap = argparse.ArgumentParser(prog="python -m postproc.heap_methods",
                                 description="a heap's angle by every measuring method")
    ap.add_argument("run_dirs", nargs="+", help="finished heap run directories")
    ap.add_argument("--out", required=True, help="CSV of a row per heap and method; the "
                    "summary goes beside it as <stem>_summary.csv")
    a = ap.parse_args(argv)
    table = method_table(a.run_dirs)
    out = Path(a.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    table.to_csv(out, index=False)
    summary = method_summary(table)
    summary.to_csv(out.with_name(f"{out.stem}_summary.csv"), index=False)
    print(summary.round(2).to_string(index=False))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
