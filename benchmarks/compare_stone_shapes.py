"""Issue 26's comparison: the clumps of each stone shape against the spheres, on the cells of
Tables 2-3, from campaigns' runs.csv (re-summarised over the seeds asked for, so that a
one-seed campaign is compared with the same seed of another).

Usage (from the repository root)::

    python benchmarks/compare_stone_shapes.py --seeds 1 --out results/campaign-faceted-v1-seed1/compare \\
        faceted-v1=results/campaign-faceted-v1-seed1 rounded-v1=results/campaign-rounded-v1

Writes OUT.csv/.json (postproc.compare_campaigns: log-RMSE overall, by angle and location; at
30 deg the log-RMSE, mean log ratio and the set-back walls no stone reaches), each
campaign's re-made summary in OUT-<name>/summary.csv, and OUT-cells.csv: every measured cell,
the lab against each campaign's clumps and the first campaign's spheres.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import pandas as pd

from liggghts_flume.campaign.results import summarize
from postproc.compare_campaigns import compare


def cells(dirs: dict[str, Path]) -> pd.DataFrame:
    """The measured cells of Tables 2-3, lab against each campaign's clumps (mean and SD over
    its seeds) and the first campaign's spheres (the sphere runs' keys hold no stone shape)."""
    k = ["cluster", "angle_deg", "offset_m", "location"]
    table = None
    for i, (name, d) in enumerate(dirs.items()):
        s = pd.read_csv(d / "summary.csv")
        c = s[s["shape"] == "clumps"][k + ["measured_mean_N", "sim_mean_N", "sim_sd_N"]].rename(
            columns={"sim_mean_N": f"{name}_clumps_N", "sim_sd_N": f"{name}_clumps_sd_N"})
        if table is None:
            sp = s[s["shape"] == "spheres"][k + ["sim_mean_N", "sim_sd_N"]].rename(
                columns={"sim_mean_N": "spheres_N", "sim_sd_N": "spheres_sd_N"})
            table = c.merge(sp, on=k, how="outer")
        else:
            table = table.merge(c.drop(columns="measured_mean_N"), on=k, how="outer")
    return table.dropna(subset=["measured_mean_N"]).sort_values(k).reset_index(drop=True)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", default=None, help="comma-separated seeds (default all)")
    ap.add_argument("--out", required=True)
    ap.add_argument("campaigns", nargs="+", help="NAME=DIR")
    a = ap.parse_args()
    seeds = None if a.seeds is None else {int(s) for s in a.seeds.split(",")}
    out = Path(a.out)
    dirs = {}
    for item in a.campaigns:
        name, d = item.split("=", 1)
        runs = pd.read_csv(Path(d) / "runs.csv")
        if seeds is not None:
            runs = runs[runs["seed"].isin(seeds)]
        sd = out.parent / f"{out.name}-{name}"
        sd.mkdir(parents=True, exist_ok=True)
        summarize(runs).to_csv(sd / "summary.csv", index=False)
        dirs[name] = sd
    cells(dirs).to_csv(out.parent / f"{out.name}-cells.csv", index=False, float_format="%.4g")
    t = compare(dirs)
    t.insert(2, "seeds", "all" if seeds is None else ",".join(map(str, sorted(seeds))))
    t.to_csv(out.with_suffix(".csv"), index=False, float_format="%.4g")
    out.with_suffix(".json").write_text(json.dumps(t.to_dict(orient="records"), indent=1) + "\n")
    print(t.set_index(["campaign", "shape"]).T.to_string())


if __name__ == "__main__":
    main()
