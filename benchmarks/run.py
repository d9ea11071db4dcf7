"""Benchmarks: where the time goes, measured side by side (``make bench``).

Writes benchmarks/results.json and benchmarks/results.md.  Every ratio is measured within
this one invocation, A and B alternated, min/median over repeats; absolute seconds are only
quoted next to them.  ``--quick`` runs the harness on tiny cases (the smoke test).

Whole-process timings of LIGGGHTS come from the runner's own wall-clock (``time.perf_counter``
around the subprocess); nothing here is asserted as a test.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace
from pathlib import Path

import numpy as np
from scipy import stats

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from liggghts_flume.contact import ContactModel  # noqa: E402
from liggghts_flume.errors import SolverFailed  # noqa: E402
from liggghts_flume.experiments.flume import run_flume, write_flume_inputs  # noqa: E402
from liggghts_flume.geometry import Flume  # noqa: E402
from liggghts_flume.runner import Profile, liggghts_version  # noqa: E402
from liggghts_flume.rocks.spec import cluster_spec  # noqa: E402
from liggghts_flume.runstore import RunStore  # noqa: E402
from liggghts_flume.scenario import RunControl, Scenario  # noqa: E402


def short_control(settle_s: float, flow_s: float) -> RunControl:
    """Fixed-length runs: no early stop (rest speed ~0), a negligible final phase."""
    return RunControl(settle_time_s=settle_s, max_time_s=flow_s, min_time_s=flow_s,
                      rest_speed_m_s=1e-9, check_interval_s=min(0.05, flow_s),
                      quench_time_s=1e-4)


def timed_flume(scenario: Scenario, root: Path) -> tuple[float, Path, dict]:
    """Run one scenario in a fresh store; return (LIGGGHTS-inclusive wall s, dir, manifest)."""
    store = RunStore(root / f"s{time.monotonic_ns()}")
    t0 = time.perf_counter()
    rec = run_flume(scenario, store=store, progress=False)
    return time.perf_counter() - t0, rec.path, rec.manifest


def liggghts_seconds(run_dir: Path, deck: str, extra: list[str]) -> float:
    exe = Profile().resolve()
    t0 = time.perf_counter()
    out = subprocess.run([exe, "-in", deck, "-log", "none", *extra], cwd=run_dir,
                         capture_output=True, text=True, errors="replace")
    dt = time.perf_counter() - t0
    if out.returncode != 0 or "ERROR" in out.stdout:
        raise SolverFailed(f"{deck} failed", run_dir, log_tail=out.stdout[-600:])
    return dt


def steps_in(manifest: dict, scenario: Scenario) -> int:
    c = scenario.control
    return int(round((c.settle_time_s + c.max_time_s) / manifest["timestep_s"]))


# --- the measurements ---------------------------------------------------------------------

def bench_deck_vs_handwritten(base: Scenario, work: Path, repeats: int) -> dict:
    """Sphere-steps/s of the generated deck against benchmarks/handwritten.in."""
    run_dir = work / "handwritten"
    run_dir.mkdir(parents=True, exist_ok=True)
    facts = write_flume_inputs(base, run_dir)
    # ours is two decks, the settling (settle.in, writes settled.restart here) and the release
    # from it (in.liggghts, whose default restart is that file); the hand-written deck does both
    # in one process and includes the same meshes and stones verbatim.
    release = (run_dir / "in.liggghts").read_text()
    settle = (run_dir / "settle.in").read_text()
    deck = settle + release
    mesh_lines = [l for l in release.splitlines()
                  if re.match(r"fix\s+\S+ all mesh/surface", l) or l.startswith("fix             walls")]
    (run_dir / "meshes.in").write_text("\n".join(mesh_lines) + "\n")
    material_lines = [l for l in settle.splitlines()
                      if re.match(r"(fix\s+m\d+ all property/global|pair_style|pair_coeff)", l)]
    (run_dir / "materials.in").write_text("\n".join(material_lines) + "\n")
    stone_lines = [l for l in settle.splitlines()
                   if re.match(r"fix\s+(pts|pdd|ms|ins|integrate)", l) or re.match(r"(run\s+1$|unfix\s+ins)", l)]
    (run_dir / "stones.in").write_text("\n".join(stone_lines) + "\n")
    shutil.copy(ROOT / "benchmarks" / "handwritten.in", run_dir / "handwritten.in")
    c, contact = base.control, base.contact_model
    dt = facts["timestep_s"]
    var = lambda m: re.search(m, deck).group(1)  # noqa: E731
    extra = ["-var", "dt", repr(dt), "-var", "settle", str(int(round(c.settle_time_s / dt))),
             "-var", "flow", str(int(round(c.max_time_s / dt))),
             "-var", "gamma", var(r"all viscous (\S+)"), "-var", "domain", var(r"block (.+) units box"),
             "-var", "skin", var(r"neighbor\s+(\S+) bin"),
             "-var", "E", repr(contact.youngs_modulus_pa), "-var", "e", repr(contact.restitution_input),
             "-var", "mu", repr(contact.friction),
             "-var", "hinge", var(r"rotate/variable origin (\S+ \S+ \S+) axis"),
             "-var", "axis", var(r"axis (\S+ \S+ \S+) omega"),
             "-var", "omega", var(r"omega_door equal .*\*(\S+)\n")]
    ours, hand = [], []
    for _ in range(repeats):
        ours.append(liggghts_seconds(run_dir, "settle.in", [])
                    + liggghts_seconds(run_dir, "in.liggghts", []))
        hand.append(liggghts_seconds(run_dir, "handwritten.in", extra))
    n = facts["n_spheres_expected"] * int(round((c.settle_time_s + c.max_time_s) / dt))
    ratio = [h / o for o, h in zip(ours, hand)]   # throughput ours / hand = t_hand / t_ours
    return {"deck_vs_handwritten_throughput_ratio": statistics.median(ratio),
            "deck_vs_handwritten": {"ours_s": ours, "handwritten_s": hand, "ratio_per_pair": ratio,
                                    "sphere_steps": n,
                                    "ours_sphere_steps_per_s": n / min(ours),
                                    "handwritten_sphere_steps_per_s": n / min(hand)}}


def _one(args):
    scenario, root = args
    t, _, m = timed_flume(scenario, Path(root))
    return t


def bench_two_workers(cases: list[Scenario], work: Path, repeats: int) -> dict:
    """The same runs on one worker, then on two, ``repeats`` pairs alternated."""
    serial, pooled, per_run = [], [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        per_run.append([_one((s, work / "w1")) for s in cases])
        serial.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        with ProcessPoolExecutor(max_workers=2) as pool:
            list(pool.map(_one, [(s, work / "w2") for s in cases]))
        pooled.append(time.perf_counter() - t0)
    ratio = [a / b for a, b in zip(serial, pooled)]
    return {"two_worker_speedup": statistics.median(ratio),
            "two_workers": {"runs": len(cases), "one_worker_s": serial, "two_workers_s": pooled,
                            "ratio_per_pair": ratio, "per_run_s": per_run}}


def bench_bed(base: Scenario, work: Path, repeats: int) -> dict:
    smooth = base.replace(flume=replace(base.flume, bed="smooth"))
    perf, smo = [], []
    for _ in range(repeats):
        perf.append(timed_flume(base, work)[0])
        smo.append(timed_flume(smooth, work)[0])
    ratio = [p / s for p, s in zip(perf, smo)]
    return {"perforated_vs_smooth_cost_ratio": statistics.median(ratio),
            "bed": {"perforated_s": perf, "smooth_s": smo, "ratio_per_pair": ratio}}


def bench_scaling(base: Scenario, work: Path, stones: list[int], spheres: list[int]) -> dict:
    out = {"stones": [], "spheres_per_clump": []}
    roomy = replace(base.flume, box_length_m=min(0.8, base.flume.slope_length_m / 2))
    c1 = cluster_spec(base.cluster)
    for n in stones:
        # n stones of the cluster's gradation and mean mass (a Scenario's n_stones only
        # reduces a cluster)
        spec = replace(c1, name=f"{c1.name}x{n}", n_stones=n, mass_kg=c1.mass_kg * n / c1.n_stones)
        s = base.replace(flume=roomy, cluster=spec)
        t, d, m = timed_flume(s, work)
        out["stones"].append({"n_stones": n, "spheres": m["n_spheres_expected"], "wall_s": t,
                              "steps": steps_in(m, s), "timestep_s": m["timestep_s"]})
    for k in spheres:
        s = base.replace(spheres_per_clump=k) if k > 1 else base.replace(shape="spheres")
        t, d, m = timed_flume(s, work)
        out["spheres_per_clump"].append({"spheres_per_clump": k, "spheres": m["n_spheres_expected"],
                                         "wall_s": t, "steps": steps_in(m, s),
                                         "timestep_s": m["timestep_s"]})
    for key, col in (("stones", "n_stones"), ("spheres_per_clump", "spheres_per_clump")):
        rows = out[key]
        x = np.log([r[col] for r in rows])
        y = np.log([r["wall_s"] / r["steps"] for r in rows])   # cost per step
        fit = stats.linregress(x, y)
        out[f"{key}_exponent"] = float(fit.slope)
    return out


def bench_timestep_margin(base: Scenario, work: Path, safeties: list[float]) -> dict:
    """The chosen dt (ContactModel.timestep_safety steps a contact) against the largest
    that still runs sanely."""
    rows = []
    for sf in safeties:
        s = base.replace(contact=replace(base.contact_model, timestep_safety=sf))
        try:
            t, d, m = timed_flume(s, work)
            vmax = float(re.search(r"FLUME_END .*vmax_m_s=([\d.eE+-]+)",
                                   (d / "screen.txt").read_text()).group(1))
            ok = vmax < 20.0
            rows.append({"safety": sf, "timestep_s": m["timestep_s"], "ok": ok, "vmax_end": vmax})
        except SolverFailed as err:  # a blown-up run is the answer here, recorded as such
            rows.append({"safety": sf, "ok": False, "error": str(err).splitlines()[0][:200]})
    stable = [r for r in rows if r["ok"]]
    chosen = base.contact_model.timestep_safety
    largest = min(r["safety"] for r in stable) if stable else None
    return {"timestep": {"rows": rows, "chosen_safety": chosen, "smallest_stable_safety": largest,
                         "dt_margin": (chosen / largest) if largest else None}}


def directory_mb(path: Path) -> float:
    return sum(p.stat().st_size for p in path.rglob("*") if p.is_file()) / 1e6


def bench_default(work: Path, quick: bool, repeats: int) -> dict:
    """The default run (C2, 99 clumps, 45 deg, wall at the toe) and the pipeline's own cost,
    ``repeats`` times; the figures are the medians, the lists keep every repeat."""
    from postproc.report import flume_report
    from liggghts_flume.rocks import cluster as cluster_mod

    scenario = Scenario(cluster="C2") if not quick else quick_scenario()
    # cold Python side: cluster packing cache cleared
    if hasattr(cluster_mod, "_PACKING_CACHE"):
        cluster_mod._PACKING_CACHE.clear()
    prep_dir = work / "prep"
    t0 = time.perf_counter()
    write_flume_inputs(scenario, prep_dir)
    prep_cold = time.perf_counter() - t0
    shutil.rmtree(prep_dir)
    wall, prep, post, fraction = [], [], [], []
    post_first = first = None
    for k in range(repeats):
        t0 = time.perf_counter()
        write_flume_inputs(scenario, work / f"prep{k}")
        prep.append(time.perf_counter() - t0)
        _, run_dir, manifest = timed_flume(scenario, work)
        if first is None:
            # The first report of a process also imports pyvista and opens the EGL context (once
            # a process: a campaign worker pays it once for all its runs); the per-run cost is
            # the later reports', the same way the warm prepare is taken (packing cache filled).
            t0 = time.perf_counter()
            flume_report(run_dir, work / "report-first")
            post_first = time.perf_counter() - t0
            first = (manifest, run_dir)
        t0 = time.perf_counter()
        flume_report(run_dir, work / f"report{k}")
        post.append(time.perf_counter() - t0)
        wall.append(manifest["wallclock_s"])
        fraction.append((prep[-1] + post[-1]) / (manifest["wallclock_s"] - prep[-1]))
    manifest, run_dir = first
    t0 = time.perf_counter()
    flume_report(run_dir, work / "report-norender", render=False)
    post_norender = time.perf_counter() - t0
    liggghts_s = [w - p for w, p in zip(wall, prep)]
    return {"default_run_wallclock_s": statistics.median(wall),
            "pipeline_overhead_fraction": statistics.median(fraction),
            "pipeline_overhead_fraction_first_run": (prep_cold + post_first) / liggghts_s[0],
            "output_mb_per_run": directory_mb(run_dir),
            "default_run": {"scenario": scenario.label, "spheres": manifest["n_spheres_expected"],
                            "simulated_s": manifest["end_time_s"], "timestep_s": manifest["timestep_s"],
                            "wallclock_s": wall, "overhead_fraction": fraction,
                            "prepare_cold_s": prep_cold, "prepare_warm_s": prep,
                            "postprocess_first_s": post_first, "postprocess_s": post,
                            "postprocess_without_render_s": post_norender,
                            "liggghts_s": liggghts_s,
                            "files_mb": {k: round((run_dir / k).stat().st_size / 1e6, 2)
                                         for k in ("forces.txt", "contacts.txt", "bodies.txt",
                                                   "particles.txt")}}}


def campaign_projection(default_run_s: float, speedup: float) -> dict:
    """The 144-run campaign's wall-clock on 2 workers, projected two ways.

    From the campaign's own run times (results/campaign/runs.csv: every scenario's simulated
    length and cost), rescaled by this benchmark's default run against the campaign's runs of
    the same scenario (C2 clumps 45 deg at the toe): that carries the machine's load then and
    any code change since.  Without runs.csv: 144 default runs, half of them spheres at 1/3.
    """
    out = {"campaign_projection_simple_h": 144 * default_run_s * (0.5 + 0.5 / 3) / speedup / 3600}
    runs_csv = ROOT / "results" / "campaign" / "runs.csv"
    if runs_csv.exists():
        import pandas as pd

        runs = pd.read_csv(runs_csv)
        same = runs[(runs["cluster"] == "C2") & (runs["shape"] == "clumps")
                    & (runs["angle_deg"] == 45) & (runs["offset_m"] == 0)]
        if len(same):
            scale = default_run_s / float(same["wallclock_s"].mean())
            out["campaign_projection_h"] = float(runs["wallclock_s"].sum()) * scale / speedup / 3600
            out["campaign_projection_basis"] = {
                "runs": int(len(runs)), "campaign_liggghts_h": float(runs["wallclock_s"].sum()) / 3600,
                "campaign_default_case_s": float(same["wallclock_s"].mean()), "scale": scale}
    out.setdefault("campaign_projection_h", out["campaign_projection_simple_h"])
    return out


def quick_scenario() -> Scenario:
    return Scenario(flume=Flume(slope_angle_deg=45.0, wall_offset_m=0.0, slope_length_m=1.0,
                                box_length_m=0.3),
                    n_stones=4, control=short_control(0.05, 0.05))


def cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def machine() -> dict:
    return {"python": platform.python_version(), "platform": platform.platform(),
            "cpus": os.cpu_count(), "processor": platform.processor() or platform.machine(),
            "cpu_model": cpu_model(), "liggghts": liggghts_version()}


# each headline figure and where its per-repeat values are kept in results.json
REPEATS = {"pipeline_overhead_fraction": ("default_run", "overhead_fraction"),
           "deck_vs_handwritten_throughput_ratio": ("deck_vs_handwritten", "ratio_per_pair"),
           "two_worker_speedup": ("two_workers", "ratio_per_pair"),
           "perforated_vs_smooth_cost_ratio": ("bed", "ratio_per_pair"),
           "default_run_wallclock_s": ("default_run", "wallclock_s")}


def repeats_of(res: dict, key: str) -> list[float]:
    group, field = REPEATS.get(key, (None, None))
    values = res.get(group, {}).get(field) if group else None
    return list(values) if isinstance(values, list) else [res[key]]


def write_markdown(res: dict, path: Path) -> None:
    targets = {"pipeline_overhead_fraction": ("<=", 0.03),
               "deck_vs_handwritten_throughput_ratio": (">=", 0.9),
               "two_worker_speedup": (">=", 1.8), "perforated_vs_smooth_cost_ratio": ("<=", 1.5),
               "output_mb_per_run": ("<=", 30.0), "default_run_wallclock_s": ("<=", 90.0)}
    lines = ["# Benchmarks", "", f"Machine: {res['machine']}", "",
             "Median of the repeats (each ratio taken pair by pair, A and B alternated), with the "
             "minimum and maximum.", "",
             "| figure | median | min | max | repeats | target | met |", "|---|---|---|---|---|---|---|"]
    for k, (op, v) in targets.items():
        if k in res:
            m, reps = res[k], repeats_of(res, k)
            ok = m <= v if op == "<=" else m >= v
            lines.append(f"| `{k}` | {m:.3g} | {min(reps):.3g} | {max(reps):.3g} | {len(reps)} "
                         f"| {op} {v:g} | {'yes' if ok else 'no'} |")
    if "pipeline_overhead_fraction_first_run" in res:
        d = res["default_run"]
        lines += ["", f"Overhead of the first run in a fresh process (pyvista import, EGL context, "
                      f"cold packing cache): {res['pipeline_overhead_fraction_first_run']:.4f} "
                      f"(post-processing {d['postprocess_first_s']:.2f} s against "
                      f"{statistics.median(np.atleast_1d(d['postprocess_s'])):.2f} s a run after it)."]
    if "scaling" in res:
        s = res["scaling"]
        lines += ["", f"Cost per step against stones: exponent {s['stones_exponent']:.2f}; "
                      f"against spheres per clump: {s['spheres_per_clump_exponent']:.2f}."]
    if "timestep" in res and res["timestep"]["dt_margin"]:
        lines.append(f"Time step margin: the chosen dt is {res['timestep']['dt_margin']:.1f}× below "
                     "the largest that ran sanely.")
    if "campaign_projection_h" in res:
        lines.append(f"Projected 144-run campaign on this machine, 2 workers: "
                     f"{res['campaign_projection_h']:.1f} h (from the campaign's own run times; "
                     f"{res.get('campaign_projection_simple_h', float('nan')):.1f} h as 144 default-like runs).")
    if "campaign_wallclock_s" in res:
        from campaign import stage_lines      # benchmarks/campaign.py, beside this file
        lines += ["", "## The paper's campaign (`benchmarks/campaign.py`, details in campaign.md)",
                  ""] + stage_lines(res)
    lines += ["", "Raw numbers: `benchmarks/results.json`."]
    path.write_text("\n".join(lines) + "\n")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true", help="tiny cases: checks the harness only")
    ap.add_argument("--out", default=str(ROOT / "benchmarks"))
    ap.add_argument("--only", nargs="*", default=None,
                    help="subset: default deck workers bed scaling timestep")
    a = ap.parse_args(argv)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    work = Path(tempfile.mkdtemp(prefix="flume-bench-"))
    only = set(a.only or ["default", "deck", "workers", "bed", "scaling", "timestep"])
    results_path = out / "results.json"
    res: dict = {}
    if results_path.exists() and not a.quick:
        kept = json.loads(results_path.read_text())
        # --only re-measures some and keeps the rest; a full run keeps the measured campaign
        # (benchmarks/campaign.py: 45 minutes of its own, not re-run by make bench)
        res = kept if a.only else {k: v for k, v in kept.items() if k.startswith("campaign")}
    res.update({"machine": machine(), "quick": a.quick})
    base = quick_scenario() if a.quick else Scenario(control=short_control(0.3, 0.7))
    reps = 1 if a.quick else 3

    def save():   # after every stage: a failure later loses nothing measured before it
        results_path.write_text(json.dumps(res, indent=2, default=float))

    if "workers" in only:   # first: the figure most sensitive to other load on the machine
        cases = [base.replace(seed=k) for k in range(1, 3 if a.quick else 5)]
        _one((cases[0].replace(seed=99), work / "warm"))   # warm caches outside the timing
        res.update(bench_two_workers(cases, work, reps))
        save()
    if "default" in only:
        res.update(bench_default(work, a.quick, reps))
        save()
    if "deck" in only:
        res.update(bench_deck_vs_handwritten(base, work, reps))
        save()
    if "bed" in only:
        res.update(bench_bed(base, work, reps))
        save()
    if "scaling" in only:
        st = [2, 4] if a.quick else [53, 99, 200, 400]
        sp = [1, 6] if a.quick else [1, 6, 12, 24]
        scale_base = base if a.quick else base.replace(control=short_control(0.2, 0.3))
        res["scaling"] = bench_scaling(scale_base, work, st, sp)
        save()
    if "timestep" in only:
        # ContactModel refuses a safety below 5 (fewer than 5 steps per contact)
        sf = [30.0, 10.0] if a.quick else [30.0, 20.0, 10.0, 8.0, 6.0, 5.0]
        res.update(bench_timestep_margin(base, work, sf))
        save()
    if ("default_run_wallclock_s" in res and "two_worker_speedup" in res
            and "campaign_wallclock_s" not in res):     # a projection only until it is measured
        res.update(campaign_projection(res["default_run_wallclock_s"], res["two_worker_speedup"]))
    save()
    write_markdown(res, out / "results.md")
    shutil.rmtree(work, ignore_errors=True)
    print((out / "results.md").read_text())
    return 0


if __name__ == "__main__":
    sys.exit(main())
