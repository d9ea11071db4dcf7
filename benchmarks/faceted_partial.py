"""Issue 26: the faceted campaign so far (python benchmarks/faceted_partial.py RUNS.csv [RUNS.csv ...]):
the finished faceted-v1 clump runs of the given campaign tables (runs.csv or
runs.in-progress.csv of interrupted campaigns), the spheres of
results/campaign-rounded-v1 (the same run keys), the configurations whose three seeds all
finished, against the rounded-v1 clumps -> results/campaign-faceted-v1/*.partial.csv.

On 2026-12-24 it read the interrupted `flume campaign --stone-shape faceted-v1` and its
clumps-only resumption; the 36 sphere runs that campaign made again matched the rounded-v1
campaign's to 0.0 N."""
import sys
from pathlib import Path
import pandas as pd
from liggghts_flume.campaign.results import summarize
from postproc.compare_campaigns import compare

R = Path("results/campaign-faceted-v1")
k = ["cluster", "angle_deg", "offset_m", "shape"]
parts = [pd.read_csv(f) for f in sys.argv[1:]]
fin = pd.concat(parts, ignore_index=True).drop_duplicates(k + ["seed"])
rnd = pd.read_csv("results/campaign-rounded-v1/runs.csv")
sp_f = fin[fin["shape"] == "spheres"].set_index(["cluster", "angle_deg", "offset_m", "seed"])["wall_force_N"]
sp_r = rnd[rnd["shape"] == "spheres"].set_index(["cluster", "angle_deg", "offset_m", "seed"])["wall_force_N"]
j = sp_f.to_frame("f").join(sp_r.to_frame("r"), how="inner")
print("sphere runs re-made", len(j), "max |diff| N", float((j.f - j.r).abs().max()))
clumps = fin[fin["shape"] == "clumps"]
runs = pd.concat([clumps, rnd[rnd["shape"] == "spheres"]], ignore_index=True).sort_values(k + ["seed"])
runs.to_csv(R / "runs.partial.csv", index=False)
n = clumps.groupby(k)["seed"].nunique()
full = n[n == 3].reset_index()[["cluster", "angle_deg", "offset_m"]]
print("faceted clump runs finished", len(clumps), "of 72; configurations with 3 seeds", len(full), "of 24")
s_f = summarize(runs.merge(full, on=["cluster", "angle_deg", "offset_m"]))
s_r = summarize(rnd.merge(full, on=["cluster", "angle_deg", "offset_m"]))
out = R / "partial"
for name, s in (("faceted-v1", s_f), ("rounded-v1", s_r)):
    (out / name).mkdir(parents=True, exist_ok=True)
    s.to_csv(out / name / "summary.csv", index=False)
t = compare({"faceted-v1": out / "faceted-v1", "rounded-v1": out / "rounded-v1"})
t = t[~((t["campaign"] == "rounded-v1") & (t["shape"] == "spheres"))]
t.to_csv(R / "compare.partial.csv", index=False, float_format="%.4g")
print(t.set_index(["campaign", "shape"]).T.to_string())
kk = ["cluster", "angle_deg", "offset_m", "location"]
m = s_f[s_f["shape"] == "clumps"][kk + ["measured_mean_N", "sim_mean_N", "sim_sd_N"]].rename(
    columns={"sim_mean_N": "faceted_v1_clumps_N", "sim_sd_N": "faceted_v1_clumps_sd_N"})
m = m.merge(s_r[s_r["shape"] == "clumps"][kk + ["sim_mean_N"]].rename(columns={"sim_mean_N": "rounded_v1_clumps_N"}), on=kk)
m = m.merge(s_f[s_f["shape"] == "spheres"][kk + ["sim_mean_N"]].rename(columns={"sim_mean_N": "spheres_N"}), on=kk)
m = m.dropna(subset=["measured_mean_N"]).sort_values(kk)
m.to_csv(R / "cells.partial.csv", index=False, float_format="%.4g")
print(m[m.angle_deg == 30].to_string(index=False))
print("wallclock_s by cluster (clumps):", clumps.groupby("cluster")["wallclock_s"].describe()[["count", "mean", "min", "max"]].round(0).to_dict("index"))
