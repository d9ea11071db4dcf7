"""The paper's campaign, measured, and scaled on paper (issue 14, items 3 and 5).

    python benchmarks/campaign.py                  # run it: 144 runs from an empty run store
    python benchmarks/campaign.py --record DIR --wallclock-s S   # record a finished campaign

Running: ``flume campaign`` (the command ``make campaign`` runs) with an empty run store and an
empty packing cache in a temporary directory, timed from outside, start to finish.  Recording:
a campaign that was run as ``make campaign`` from an empty store, its wall-clock measured
outside (``/usr/bin/time``).  Either way the figures go into ``benchmarks/results.json``
(``campaign_wallclock_s``, ``campaign``) and ``benchmarks/campaign.md``:

* the per-stage split from the campaign's ``timing.json`` (serial set-up and results; the
  workers' seconds settling, releasing, post-processing and idle) and its ``runs.csv``;
* the wall-clock on 1, 2, 16 and 128 workers of the paper's campaign and of a design sweep 10
  times larger, from the measured per-run costs: a list schedule of the measured tasks in the
  campaign's order (a release whose settled state another worker is making waits for it, as
  the store's lock makes it), plus the measured serial part (Amdahl; set-up and results taken
  to grow with the number of runs, as they do: one store look-up and one table row a run);
* what limits it first at many workers: the longest task chain, the run store's write rate,
  the client's runs.csv rewrites.
"""

from __future__ import annotations

import argparse
import heapq
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
WORKERS = (1, 2, 16, 128)


def run_campaign_measured(work: Path) -> float:
    """``flume campaign`` into ``work``/out from an empty store (``work``/runs) and packing
    cache; its wall-clock (s)."""
    env = dict(os.environ, XDG_CACHE_HOME=str(work / "cache"))
    cmd = [str(Path(sys.executable).parent / "flume"), "campaign", "--out", str(work / "out"),
           "--store", str(work / "runs")]
    start = time.monotonic()
    subprocess.run(cmd, cwd=ROOT, env=env, check=True)
    return time.monotonic() - start


def tasks_of(runs: pd.DataFrame) -> pd.DataFrame:
    """One row a computed run: its settle group, settling and release seconds."""
    t = runs.copy()
    t["settle_s"] = t["settle_wallclock_s"].fillna(0.0)
    t["release_s"] = t["wallclock_s"] - t["settle_s"]
    # a group's settling cost, whichever of its runs paid it
    t["group_settle_s"] = t.groupby("settled_from")["settle_s"].transform("max")
    return t


def schedule(tasks: pd.DataFrame, workers: int, post_s: float) -> float:
    """Makespan (s) of the tasks on ``workers`` in their order: each worker takes the next
    task when free; the first task of a settle group settles it (its settle_s), a later one
    waits until its group's state exists (then only releases)."""
    free = [(0.0, w) for w in range(workers)]
    heapq.heapify(free)
    ready: dict[str, float] = {}
    end = 0.0
    for group, settle_s, release_s in tasks[["settled_from", "group_settle_s", "release_s"]].itertuples(index=False):
        t0, w = heapq.heappop(free)
        if group in ready:
            start = max(t0, ready[group])
        else:
            ready[group] = t0 + settle_s
            start = ready[group]
        done = start + release_s + post_s
        end = max(end, done)
        heapq.heappush(free, (done, w))
    return end


def spread(tasks: pd.DataFrame, longest_first: bool = True) -> pd.DataFrame:
    """The campaign's order (campaign.grid.spread_settle_groups): every group's first run,
    then every group's second, ...; within a rank the costlier runs first (or, with
    ``longest_first=False``, the grid's order, as before 2026-12-21)."""
    from liggghts_flume.campaign.grid import cell_scenario, relative_cost
    from liggghts_flume.scenario import Scenario

    base = Scenario()
    cost = [relative_cost(cell_scenario(base, r.cluster, r.angle_deg, r.offset_m, r.shape, r.seed))
            if longest_first else 0.0 for r in tasks.itertuples(index=False)]
    rank = tasks.groupby("settled_from").cumcount()
    return (tasks.assign(_rank=rank, _cost=[-c for c in cost])
            .sort_values(["_rank", "_cost"], kind="stable").drop(columns=["_rank", "_cost"]))


def scaled(tasks: pd.DataFrame, factor: int) -> pd.DataFrame:
    """A sweep ``factor`` times larger: each group repeated with its own settled state."""
    parts = [tasks.assign(settled_from=tasks["settled_from"] + f"#{k}") for k in range(factor)]
    return spread(pd.concat(parts, ignore_index=True))


def scaling_table(tasks: pd.DataFrame, timing: dict) -> list[dict]:
    n = len(tasks)
    post_s = timing["worker_s"]["postprocess"] / max(1, timing["runs"])
    serial_per_run = (timing["serial_s"]["setup"] + timing["serial_s"]["results"]) / n
    rows = []
    for label, factor in (("paper campaign", 1), ("10x design sweep", 10)):
        t = spread(tasks) if factor == 1 else scaled(tasks, factor)
        serial = serial_per_run * len(t)
        work = float((t["release_s"] + post_s).sum() + t.groupby("settled_from")["group_settle_s"].first().sum())
        for w in WORKERS:
            span = schedule(t, w, post_s)
            rows.append({"sweep": label, "runs": len(t), "workers": w,
                         "wallclock_s": round(serial + span, 1),
                         "amdahl_s": round(serial + work / w, 1),
                         "longest_chain_s": round(float((t["group_settle_s"] + t["release_s"]).max() + post_s), 1),
                         "serial_s": round(serial, 1)})
    return rows


def io_rates(runs: pd.DataFrame, store_mb_per_run: float, tasks: pd.DataFrame) -> dict:
    mean_task_s = float(tasks["wallclock_s"].mean())
    return {"store_mb_per_run": store_mb_per_run, "mean_task_s": round(mean_task_s, 1),
            **{f"store_write_mb_s_at_{w}_workers": round(w * store_mb_per_run / mean_task_s, 1)
               for w in WORKERS}}


def runs_csv_rewrite_s(n: int) -> float:
    """Seconds to rewrite runs.csv once with ``n`` rows (the client does it after each run)."""
    from liggghts_flume.campaign.results import RUN_COLUMNS, runs_table, write_csv_atomic

    rows = [{c: 1.0 for c in RUN_COLUMNS} | {"cluster": "C1", "shape": "clumps", "seed": k,
                                             "angle_deg": 45.0, "offset_m": 0.0,
                                             "run_dir": "runs/flume-0123456789abcdef",
                                             "contact_source": "x" * 120,
                                             "settled_from": "settle-0123456789abcdef",
                                             "created_utc": "2026-12-17T00:00:00+00:00"}
            for k in range(n)]
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        for _ in range(5):
            write_csv_atomic(runs_table(rows), Path(tmp) / "runs.csv")
        return (time.perf_counter() - start) / 5


def store_mb(store: Path | None, runs: pd.DataFrame) -> float:
    if store is None:
        return float("nan")
    sizes = [sum(f.stat().st_size for f in (store / Path(d).name).rglob("*") if f.is_file())
             for d in runs["run_dir"] if (store / Path(d).name).is_dir()]
    settles = [sum(f.stat().st_size for f in p.rglob("*") if f.is_file())
               for p in store.glob("settle-*")]
    return (sum(sizes) + sum(settles)) / 1e6 / max(1, len(sizes))


def stage_lines(res: dict) -> list[str]:
    """The wall-clock and its per-stage split (also in results.md)."""
    c = res["campaign"]
    t = c["timing"]
    ws = t["worker_s"]
    total_worker = sum(ws.values())
    lines = [
        f"Measured {c['measured_utc']} on this 2-core machine, {t['workers']} workers, "
        f"{t['runs']} runs ({t['computed']} computed, {t['settled_states_made']} settled states "
        f"made), packing cache empty.", "",
        f"**Wall-clock start to finish: {res['campaign_wallclock_s']:.0f} s** "
        f"(target <= 2700 s); inside the campaign {t['wallclock_s']:.0f} s, the rest is "
        "`make`'s install check and Python's start-up.", "",
        "| stage | seconds | share |", "|---|---|---|",
        f"| serial: set-up (find finished runs, keys) | {t['serial_s']['setup']:.1f} | |",
        f"| serial: results (summary, metrics, figures) | {t['serial_s']['results']:.1f} | |",
    ]
    for k, label in (("settling", "workers: settling"), ("release", "workers: release"),
                     ("postprocess", "workers: post-processing"), ("idle", "workers: idle")):
        lines.append(f"| {label} | {ws[k]:.0f} | {ws[k] / total_worker:.1%} of worker time |")
    return lines


def write_markdown(res: dict, path: Path) -> None:
    c = res["campaign"]
    t = c["timing"]
    lines = ["# The paper's campaign, measured (`make campaign` from an empty run store)", ""]
    lines += stage_lines(res)
    lines += ["", "Per run (LIGGGHTS seconds, median [min, max]):", "",
              "| shape | runs | release | settling (runs that settled) |", "|---|---|---|---|"]
    for shape, d in c["per_shape"].items():
        lines.append(f"| {shape} | {d['runs']} | {d['release_s'][1]:.1f} [{d['release_s'][0]:.1f}, "
                     f"{d['release_s'][2]:.1f}] | {d['settle_s'][1]:.1f} [{d['settle_s'][0]:.1f}, "
                     f"{d['settle_s'][2]:.1f}] |")
    if "order_lever_s" in c:
        o = c["order_lever_s"]
        lines += ["", "The order lever, from these measured tasks on the campaign's workers (list "
                      "schedule): " + "; ".join(f"{k} {v:.0f} s" for k, v in o.items()) + "."]
    lines += ["", "## Scaling on paper", "",
              "A list schedule of the measured tasks (the campaign's order; a run waits for its "
              "settled state if another worker is making it) plus the measured serial part, "
              "taken to grow with the number of runs. `amdahl_s` = serial + total work / workers; "
              "the schedule is longer where a few long tasks or settle waits leave workers idle.", "",
              "| sweep | runs | workers | wall-clock (s) | Amdahl bound (s) | longest task chain (s) | serial (s) |",
              "|---|---|---|---|---|---|---|"]
    for r in c["scaling"]:
        lines.append(f"| {r['sweep']} | {r['runs']} | {r['workers']} | {r['wallclock_s']:.0f} | "
                     f"{r['amdahl_s']:.0f} | {r['longest_chain_s']:.0f} | {r['serial_s']:.1f} |")
    io = c["io"]
    lines += ["", "What limits it first:", "",
              f"- The longest task chain (settling + release of the slowest run, "
              f"{c['scaling'][0]['longest_chain_s']:.0f} s): 144 runs on 128 workers cannot "
              "finish faster than it, and most workers idle.",
              f"- Run-store writes: {io['store_mb_per_run']:.1f} MB a run (its settled state's "
              f"share included); at 128 workers {io['store_write_mb_s_at_128_workers']:.0f} MB/s "
              "to the shared store, and the same again read back to hash the files at publish.",
              f"- The client rewrites runs.csv after every finished run: "
              f"{c['runs_csv_rewrite_s'][str(t['runs'])] * 1e3:.0f} ms at {t['runs']} rows, "
              f"{c['runs_csv_rewrite_s']['1440'] * 1e3:.0f} ms at 1440 rows, against a run "
              f"finishing every {io['mean_task_s'] / 128:.2f} s on 128 workers.",
              "- The Dask scheduler handles thousands of tasks a second; 1,440 tasks are not its limit.",
              "", "Raw numbers: `benchmarks/results.json` (`campaign`)."]
    path.write_text("\n".join(lines) + "\n")


def summarize(out: Path, wallclock_s: float, store: Path | None) -> dict:
    runs = pd.read_csv(out / "runs.csv")
    timing = json.loads((out / "timing.json").read_text())
    new = runs[runs["created_utc"] >= timing["started_utc"]]
    tasks = tasks_of(new)
    per_shape = {}
    for shape, d in tasks.groupby("shape"):
        s = d.loc[d["settle_s"] > 0, "settle_s"]
        per_shape[shape] = {"runs": int(len(d)),
                            "release_s": [float(d["release_s"].min()), float(d["release_s"].median()),
                                          float(d["release_s"].max())],
                            "settle_s": [float(s.min()), float(s.median()), float(s.max())]}
    grid_order = tasks.sort_values(["cluster", "angle_deg", "offset_m", "shape", "seed"],
                                   key=lambda c: c.map({"spheres": 0, "clumps": 1}) if c.name == "shape" else c)
    order_s = {label: round(schedule(spread(grid_order, lf), timing["workers"],
                                     timing["worker_s"]["postprocess"] / max(1, timing["runs"])), 1)
               for label, lf in (("grid order within a rank", False), ("longest first", True))}
    return {
        "campaign_wallclock_s": round(wallclock_s, 1),
        "campaign": {
            "measured_utc": timing["started_utc"], "timing": timing, "per_shape": per_shape,
            "simulated_s_mean": float(new["simulated_time_s"].mean()),
            "scaling": scaling_table(tasks, timing),
            "order_lever_s": order_s,     # the workers' span of these tasks in either order
            "io": io_rates(new, store_mb(store, new), tasks),
            "runs_csv_rewrite_s": {str(n): runs_csv_rewrite_s(n) for n in (len(runs), 1440)},
        }}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--record", default=None, help="a finished campaign's output directory")
    ap.add_argument("--wallclock-s", type=float, default=None,
                    help="its wall-clock measured outside (with --record)")
    ap.add_argument("--store", default=None, help="its run store (with --record: for the I/O figures)")
    ap.add_argument("--out", default=str(ROOT / "benchmarks"))
    a = ap.parse_args(argv)
    if a.record:
        if a.wallclock_s is None:
            ap.error("--record needs --wallclock-s")
        out, wall, store = Path(a.record), a.wallclock_s, (Path(a.store) if a.store else None)
    else:
        work = Path(tempfile.mkdtemp(prefix="flume-campaign-bench-"))
        out, store = work / "out", work / "runs"
        wall = run_campaign_measured(work)
    res_path = Path(a.out) / "results.json"
    res = json.loads(res_path.read_text()) if res_path.exists() else {}
    for stale in ("campaign_projection_h", "campaign_projection_simple_h", "campaign_projection_basis"):
        res.pop(stale, None)         # a projection, superseded by the measurement
    res.update(summarize(out, wall, store))
    res_path.write_text(json.dumps(res, indent=2, default=float))
    write_markdown(res, Path(a.out) / "campaign.md")
    print((Path(a.out) / "campaign.md").read_text())
    if not a.record:
        shutil.rmtree(work, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
