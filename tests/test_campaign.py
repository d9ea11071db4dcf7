"""The campaign: grid, results tables against Tables 2-3, and a tiny real campaign that is
killed, resumed, and run again through Dask."""

import json
import os
import shutil
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from liggghts_flume.campaign import (KEYS, PAPER_PFC3D_C1_CLUMPS_WALL, DaskExecutor, LocalPool,
                                     campaign_metrics, grid, paper_grid, run_campaign, run_path,
                                     small_grid, summarize)
from liggghts_flume.campaign.results import RUN_COLUMNS, headline_table, write_csv_atomic
from liggghts_flume.runstore import RunStore
from liggghts_flume.scenario import RunControl, Scenario
from postproc.measured import read_impact_forces, read_printed_stats
from postproc.run import FlumeRunResult

from .flume_cases import reduced_scenario

REPO = Path(__file__).resolve().parent.parent
needs_liggghts = [pytest.mark.liggghts,
                  pytest.mark.skipif(shutil.which("liggghts") is None,
                                     reason="LIGGGHTS not installed (make system-deps)")]


# where, when and how long, not what: a run's settling time depends on which run of its
# settled state came first
VOLATILE = ["run_dir", "created_utc", "wallclock_s", "settle_wallclock_s"]


def tiny_grid():
    """2 configurations (clumps, spheres at 60 deg, wall at 0.25 m) x 2 seeds, 4 stones,
    0.2 s of settling and 0.6 s of flow (the first stone reaches the wall at ~0.5 s)."""
    base = reduced_scenario(n_stones=4, control=RunControl(
        settle_time_s=0.2, max_time_s=0.6, min_time_s=0.6, quench_time_s=0.05))
    return grid(clusters=("C1",), angles_deg=(60.0,), offsets_m=(0.25,),
                shapes=("clumps", "spheres"), seeds=(3, 4), base=base)


# --- grid ---------------------------------------------------------------------------------

def test_paper_grid_is_144_distinct_runs_with_the_default_contact():
    g = paper_grid()
    assert len(g) == 144
    keys = {(s.cluster, s.flume.slope_angle_deg, s.flume.wall_offset_m, s.shape, s.seed) for s in g}
    assert len(keys) == 144
    assert {k[1] for k in keys} == {30.0, 45.0, 60.0}
    assert {k[2] for k in keys} == {0.0, 0.25, 0.40, 0.60}
    assert {k[4] for k in keys} == {1, 2, 3}
    for shape in ("spheres", "clumps"):
        default = Scenario(shape=shape).contact_model
        assert all(s.contact_model == default for s in g if s.shape == shape)
    assert len({s.to_params().__repr__() for s in g}) == 144


def test_campaign_order_settles_each_group_first_and_ends_on_the_cheapest_runs():
    from liggghts_flume.campaign.grid import relative_cost, settle_group, spread_settle_groups

    scenarios = paper_grid()
    order = spread_settle_groups(scenarios)
    assert sorted(order) == list(range(144))
    # the k-th offset of every settle group starts before any group's (k+1)-th
    seen, ranks = {}, []
    for i in order:
        g = settle_group(scenarios[i])
        ranks.append(seen.get(g, 0))
        seen[g] = ranks[-1] + 1
    assert ranks == sorted(ranks) and len(seen) == 36 and set(seen.values()) == {4}
    # longest first within a rank: C2 clumps open it, C1 spheres close it
    costs = [relative_cost(scenarios[i]) for i in order]
    for r in range(4):
        block = [c for c, k in zip(costs, ranks) if k == r]
        assert block == sorted(block, reverse=True)
    first, last = scenarios[order[0]], scenarios[order[-1]]
    assert (first.cluster, first.shape) == ("C2", "clumps")
    assert (last.cluster, last.shape) == ("C1", "spheres")


def test_small_grid_is_a_subset_of_the_paper_grid():
    small = small_grid()
    assert len(small) == 8
    full = {repr(s.to_params()) for s in paper_grid()}
    assert all(repr(s.to_params()) in full for s in small)


# --- tables -------------------------------------------------------------------------------

def _synthetic_runs(n_seeds=2, factor=1.0) -> pd.DataFrame:
    """Runs for every configuration whose forces are the printed means x factor +- 1 N."""
    printed = read_printed_stats()
    rows = []
    for s in paper_grid(seeds=n_seeds):
        k = dict(cluster=s.cluster, angle_deg=s.flume.slope_angle_deg,
                 offset_m=round(s.flume.wall_offset_m, 4), shape=s.shape, seed=s.seed)
        sign = 1.0 if s.seed % 2 else -1.0

        def value(location):
            hit = printed[(printed["cluster"] == k["cluster"])
                          & np.isclose(printed["angle_deg"], k["angle_deg"])
                          & np.isclose(printed["offset_m"], k["offset_m"])
                          & (printed["location"] == location)]
            return float(hit["mean_N"].iloc[0]) * factor + sign if len(hit) else np.nan

        row = {c: np.nan for c in RUN_COLUMNS}
        row.update(k, wall_force_N=value("wall"), base_wall_force_N=value("base"),
                   n_stones_lost=0, contact_source="test", created_utc="", run_dir="")
        if k["offset_m"] == 0:
            row["base_wall_force_N"] = np.nan     # no landing pads with the wall at the toe
        rows.append(row)
    return pd.DataFrame(rows, columns=RUN_COLUMNS)


def test_summary_measured_columns_equal_tables_2_and_3():
    summary = summarize(_synthetic_runs())
    printed = read_printed_stats()
    m = summary.merge(printed, on=["cluster", "angle_deg", "offset_m", "location"], how="left")
    assert len(summary) == 2 * 42          # 24 wall + 18 base cells, per shape
    assert m["mean_N"].notna().all()
    # exactly the mean and sample SD of the three tests of Tables 2 and 3 ...
    tests = read_impact_forces()
    for _, r in summary.iterrows():
        t = tests[(tests["cluster"] == r["cluster"]) & np.isclose(tests["angle_deg"], r["angle_deg"])
                  & np.isclose(tests["offset_m"], r["offset_m"])
                  & (tests["location"] == r["location"])]["force_N"]
        assert len(t) == 3
        assert r["measured_mean_N"] == pytest.approx(t.mean(), abs=1e-9)
        assert r["measured_sd_N"] == pytest.approx(t.std(ddof=1), abs=1e-9)
    # ... and the printed Average / Standard deviation rows to their rounding (the paper's
    # own rounding of C2, 60 deg, base, x = 0.60 m is 0.07 N off its tests' mean)
    assert np.abs(m["measured_mean_N"] - m["mean_N"]).max() <= 0.1
    assert np.abs(m["measured_sd_N"] - m["sd_N"]).max() <= 0.1
    assert set(summary["location"]) == {"wall", "base"}
    assert not ((summary["location"] == "base") & (summary["offset_m"] == 0)).any()


def test_summary_statistics_z_and_log_ratio():
    summary = summarize(_synthetic_runs(factor=2.0))
    r = summary[(summary["cluster"] == "C1") & (summary["angle_deg"] == 45.0)
                & (summary["offset_m"] == 0.0) & (summary["location"] == "wall")
                & (summary["shape"] == "clumps")].iloc[0]
    assert r["n_seeds"] == 2
    assert r["sim_mean_N"] == pytest.approx(2 * 244.4)          # +1 and -1 N around it
    assert r["sim_sd_N"] == pytest.approx(np.sqrt(2.0))
    z = (r["sim_mean_N"] - r["measured_mean_N"]) / np.sqrt(r["measured_sd_N"] ** 2 / 3 + 2.0 / 2)
    assert r["z"] == pytest.approx(z)
    # the diagnosis's residual (scoring.py): mean log of the seeds - mean log of the tests
    sims = np.log([2 * 244.4 - 1.0, 2 * 244.4 + 1.0]).mean()
    tests = np.log([190.4, 259.9, 283.0]).mean()                 # Table 2, C1 45 deg x = 0
    assert r["log_ratio"] == pytest.approx(sims - tests, abs=1e-3)


def test_headline_table_bolds_the_shape_nearer_the_measurement():
    runs = _synthetic_runs()
    spheres = runs["shape"] == "spheres"
    runs.loc[spheres, ["wall_force_N", "base_wall_force_N"]] *= 3.0   # clumps nearer everywhere
    lines = headline_table(summarize(runs)).splitlines()
    assert len(lines) == 2 + 42                                  # header + one per measured cell
    first = lines[2].split("|")
    assert first[1].strip() == "C1" and first[2].strip() == "30°" and first[4].strip() == "wall"
    assert first[5].strip() == "85.4 ± 5.9"                      # Table 2: 80.1, 91.7, 84.5
    assert first[6].strip().startswith("**") and not first[7].strip().startswith("**")
    assert all(line.split("|")[6].strip().startswith("**") for line in lines[2:])


@pytest.mark.liggghts
def test_a_run_that_loses_a_stone_is_retried_at_a_finer_step(tmp_path, monkeypatch):
    """The retry's control flow: LIGGGHTS' lost-stone failure is stood in for at the default
    step (a real one takes a 53-clump run); the retry at the finer step is a real run."""
    import liggghts_flume.experiments.flume as flume_mod
    from liggghts_flume.campaign import execute
    from liggghts_flume.errors import StonesLost

    scenario = reduced_scenario(shape="spheres", seed=5)
    assert scenario.contact_model.timestep_safety < execute.RETRY_TIMESTEP_SAFETY
    real, calls = flume_mod.run_flume, []

    def losing_at_the_default_step(sc, **kw):
        calls.append(sc.contact_model.timestep_safety)
        if sc.contact_model.timestep_safety < execute.RETRY_TIMESTEP_SAFETY:
            raise StonesLost("LIGGGHTS failed (exit code 1)", None,
                             "ERROR: Lost atoms: original 4 current 3")
        return real(sc, **kw)

    monkeypatch.setattr(flume_mod, "run_flume", losing_at_the_default_step)
    store = str(tmp_path / "runs")
    row = execute.run_task(scenario, store)
    assert calls == [scenario.contact_model.timestep_safety, execute.RETRY_TIMESTEP_SAFETY]
    assert row["timestep_safety"] == execute.RETRY_TIMESTEP_SAFETY and row["n_stones_lost"] == 0
    calls.clear()                      # resumed: the retry is found, the original not re-run
    assert execute.run_task(scenario, store) == row and calls == []
    assert execute.retry_scenario(execute.retry_scenario(scenario)) is None   # retried once

    # the diagnosis gets its runs the same way: retried, found on resuming
    from liggghts_flume.diagnosis.causes import SensorSettings
    from liggghts_flume.diagnosis.predict import _task

    calls.clear()
    out = _task(scenario, store, (SensorSettings(),))
    assert calls == [] and out["run_dir"] == row["run_dir"] and out["observations"][0]["wall"] > 0
    other = scenario.replace(seed=6)
    out = _task(other, store, (SensorSettings(),))
    assert calls == [other.contact_model.timestep_safety, execute.RETRY_TIMESTEP_SAFETY]
    assert out["run_dir"] != row["run_dir"] and out["observations"][0]["wall"] >= 0


def test_failed_runs_are_listed_in_the_metrics(tmp_path):
    from liggghts_flume.campaign.execute import failure_record
    from liggghts_flume.campaign.results import write_results
    from liggghts_flume.errors import StonesLost

    runs = _synthetic_runs()
    key = dict(cluster="C1", angle_deg=45.0, offset_m=0.0, shape="clumps", seed=2)
    lost = runs[(runs["cluster"] == "C1") & (runs["angle_deg"] == 45.0) & (runs["offset_m"] == 0)
                & (runs["shape"] == "clumps") & (runs["seed"] == 2)].index
    err = StonesLost("LIGGGHTS failed (exit code 1, 38.0 s)", Path("runs/.tmp-flume-x"),
                     "ERROR: Lost atoms: original 624 current 624 (./src/thermo.cpp:445)")
    write_results(runs.drop(lost), tmp_path, failed=[failure_record(key, err)])
    m = json.loads((tmp_path / "metrics.json").read_text())
    assert m["n_runs_failed"] == 1
    f = m["failed_runs"][0]
    assert f["seed"] == 2 and f["error"].startswith("StonesLost: LIGGGHTS failed")
    assert "Lost atoms" in f["liggghts_error_line"] and f["run_dir"] == "runs/.tmp-flume-x"
    s = pd.read_csv(tmp_path / "summary.csv")
    cell = s[(s["cluster"] == "C1") & (s["angle_deg"] == 45) & (s["offset_m"] == 0)
             & (s["location"] == "wall") & (s["shape"] == "clumps")]
    assert int(cell["n_seeds"].iloc[0]) == 1                 # the seed that finished


def test_metrics_perfect_and_paper_cells():
    perfect = campaign_metrics(summarize(_synthetic_runs(factor=1.0)), _synthetic_runs())
    clumps = perfect["per_shape"]["clumps"]
    assert clumps["n_cells"] == 42
    assert clumps["log_rmse"] < 0.2 and clumps["fraction_within_2sd"] > 0.9
    assert set(clumps["log_rmse_by_angle"]) == {"30", "45", "60"}
    paper = perfect["paper_c1_clump_cells"]
    assert len(paper["cells"]) == 8 == len(PAPER_PFC3D_C1_CLUMPS_WALL)
    # the paper's own error on its 8 cells: e.g. 84 N against 85.4 N at 30 deg, x = 0
    first = paper["cells"][0]
    assert first["paper_log_ratio"] == pytest.approx(
        np.log(84) - np.log([80.1, 91.7, 84.5]).mean(), abs=1e-4)
    assert 0 < paper["paper_log_rmse"] < 1.0
    doubled = campaign_metrics(summarize(_synthetic_runs(factor=2.0)))
    assert doubled["per_shape"]["spheres"]["log_rmse"] == pytest.approx(np.log(2), abs=0.1)
    assert doubled["per_shape"]["spheres"]["fraction_within_2sd"] < 0.2


def test_results_are_written_atomically(tmp_path):
    df = pd.DataFrame({"a": [1, 2]})
    write_csv_atomic(df, tmp_path / "runs.csv")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["runs.csv"]
    assert pd.read_csv(tmp_path / "runs.csv")["a"].tolist() == [1, 2]


def test_a_killed_writers_temporary_is_removed_by_the_next_write(tmp_path):
    """CI on a fresh clone, 2026-12-22: the killed campaign of
    test_a_killed_campaign_loses_no_finished_run died inside the atomic write of
    runs.in-progress.csv and left .runs.in-progress.csv.tmp-<pid>.  The next write of that
    file removes a temporary whose process is gone, and leaves a live writer's alone."""
    import subprocess
    import sys

    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True, check=True).stdout.strip()
    stale = tmp_path / f".runs.csv.tmp-{dead}"
    live = tmp_path / f".runs.csv.tmp-{os.getppid()}"
    stale.write_text("half a table")
    live.write_text("being written")
    write_csv_atomic(pd.DataFrame({"a": [1]}), tmp_path / "runs.csv")
    assert not stale.exists() and live.exists()
    assert pd.read_csv(tmp_path / "runs.csv")["a"].tolist() == [1]


# --- a real tiny campaign: killed, resumed, and through Dask ------------------------------

KILLED_CAMPAIGN = textwrap.dedent("""
    import sys
    sys.path.insert(0, {repo!r})
    from tests.test_campaign import tiny_grid
    from liggghts_flume.campaign import LocalPool, run_campaign
    run_campaign(tiny_grid(), out={out!r}, store={store!r}, executor=LocalPool(1),
                 progress=False)
""")


def _finished(store: Path) -> dict[str, str]:
    import json

    return {p.parent.name: json.loads(p.read_text())["created_utc"]
            for p in store.glob("flume-*/manifest.json")}


@pytest.fixture(scope="module")
def killed_and_resumed(tmp_path_factory):
    root = tmp_path_factory.mktemp("campaign")
    store, out = root / "runs", root / "out"
    script = KILLED_CAMPAIGN.format(repo=str(REPO), out=str(out), store=str(store))
    proc = subprocess.Popen([sys.executable, "-c", script], cwd=REPO, start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 600
    try:
        while not _finished(store):
            if proc.poll() is not None:
                raise AssertionError(f"the campaign ended before it was killed: {proc.stderr.read()}")
            if time.monotonic() > deadline:
                raise AssertionError("no run finished within 600 s")
            time.sleep(0.2)
        time.sleep(1.0)                       # well into the next run
    finally:
        os.killpg(proc.pid, signal.SIGKILL)   # the campaign, its pool and LIGGGHTS
        proc.wait()
    before = _finished(store)
    leftovers = sorted(p.name for p in store.iterdir() if not (p / "manifest.json").exists())
    resumed = run_campaign(tiny_grid(), out=out, store=store, executor=LocalPool(2),
                           progress=False)
    return store, out, before, leftovers, resumed


@needs_liggghts[0]
@needs_liggghts[1]
def test_a_killed_campaign_loses_no_finished_run(killed_and_resumed):
    store, out, before, leftovers, resumed = killed_and_resumed
    assert 1 <= len(before) < 4
    # the killed run in flight is a .tmp-* directory: never taken as finished; its maker's
    # lock file (.lock-<key>, a plain file whose flock died with the process) may remain
    assert all(name.startswith((".tmp-", ".lock-")) for name in leftovers)
    assert not list(store.glob(".lock-*"))     # the resumed campaign took and removed it
    runs = pd.read_csv(out / "runs.csv")
    assert len(runs) == 4 == len(resumed.runs)
    assert resumed.n_reused == len(before) and resumed.n_computed == 4 - len(before)
    by_dir = {Path(d).name: c for d, c in zip(runs["run_dir"], runs["created_utc"])}
    for name, created in before.items():
        assert by_dir[name] == created                  # reused, not recomputed
    assert not any(Path(d).name.startswith(".tmp-") for d in runs["run_dir"])
    for d in runs["run_dir"]:
        assert (Path(d) / "manifest.json").exists()
    assert (runs["n_stones_lost"] == 0).all() and (runs["n_stones_inserted"] == 4).all()
    assert (runs["wall_raw_peak_N"] > 0).any()
    for s in tiny_grid():
        assert run_path(s, RunStore(store)).name in by_dir  # the key matches run_flume's
    assert {p.name for p in out.iterdir()} >= {"runs.csv", "summary.csv", "metrics.json"}
    assert not [p for p in out.iterdir() if ".tmp-" in p.name]


@pytest.fixture(scope="module")
def dask_cluster():
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        yield cluster


def _comparable(df: pd.DataFrame, *, drop=()) -> pd.DataFrame:
    return df.drop(columns=list(drop)).sort_values(list(KEYS)).reset_index(drop=True)


@needs_liggghts[0]
@needs_liggghts[1]
def test_dask_executor_gives_the_local_results(killed_and_resumed, dask_cluster, tmp_path):
    store, out, _, _, local = killed_and_resumed
    # 1. on the same store every run is reused: the rows equal the local pool's exactly
    via_dask = run_campaign(tiny_grid(), out=tmp_path / "dask", store=store,
                            executor=DaskExecutor(dask_cluster.scheduler_address), progress=False)
    assert via_dask.n_reused == 4
    pd.testing.assert_frame_equal(_comparable(via_dask.runs), _comparable(local.runs))
    # 2. one run computed afresh on a Dask worker: the same seed gives the identical series
    scenario = tiny_grid()[0]
    fresh = run_campaign([scenario], out=tmp_path / "fresh", store=tmp_path / "runs",
                         executor=DaskExecutor(dask_cluster.scheduler_address), progress=False)
    assert fresh.n_computed == 1
    a = FlumeRunResult(run_path(scenario, RunStore(store)))
    b = FlumeRunResult(run_path(scenario, RunStore(tmp_path / "runs")))
    # the same key (one directory name) in two stores, computed a second time on Dask
    assert a.path.name == b.path.name and a.path.parent != b.path.parent
    assert b.manifest["created_utc"] >= a.manifest["created_utc"]
    np.testing.assert_array_equal(a.forces_all.to_numpy(), b.forces_all.to_numpy())
    np.testing.assert_array_equal(a.normal_force("wall_pad"), b.normal_force("wall_pad"))
    mine = _comparable(fresh.runs, drop=VOLATILE)
    theirs = _comparable(local.runs[local.runs["seed"].eq(scenario.seed)
                                    & local.runs["shape"].eq(scenario.shape)],
                         drop=VOLATILE)
    pd.testing.assert_frame_equal(mine, theirs)


@needs_liggghts[0]
@needs_liggghts[1]
@pytest.mark.slow
def test_whole_tiny_campaign_on_dask_matches_the_local_pool(killed_and_resumed, dask_cluster,
                                                            tmp_path):
    store, _, _, _, local = killed_and_resumed
    fresh = run_campaign(tiny_grid(), out=tmp_path / "out", store=tmp_path / "runs",
                         executor=DaskExecutor(dask_cluster.scheduler_address), progress=False)
    assert fresh.n_computed == 4
    drop = VOLATILE
    pd.testing.assert_frame_equal(_comparable(fresh.runs, drop=drop),
                                  _comparable(local.runs, drop=drop))
    for s in tiny_grid():
        a = FlumeRunResult(run_path(s, RunStore(store)))
        b = FlumeRunResult(run_path(s, RunStore(tmp_path / "runs")))
        np.testing.assert_array_equal(a.forces_all.to_numpy(), b.forces_all.to_numpy())


def test_timing_splits_the_workers_seconds_into_settling_release_postprocessing_and_idle(
        tmp_path):
    import json

    from liggghts_flume.campaign.execute import write_timing

    runs = _synthetic_runs().head(4).copy()
    runs["created_utc"] = ["2026-01-01T00:00:00+00:00"] * 3 + ["2025-12-31T00:00:00+00:00"]
    runs["wallclock_s"] = [60.0, 40.0, 45.0, 99.0]          # the last was reused: not counted
    runs["settle_wallclock_s"] = [15.0, 0.0, 0.0, 12.0]
    path = write_timing(tmp_path, runs, started_utc="2026-01-01T00:00:00+00:00", workers=2,
                        setup_s=2.0, runs_s=80.0, results_s=5.0, n_computed=3,
                        postprocess_s=3.5)
    t = json.loads(path.read_text())
    assert t["wallclock_s"] == 87.0 and t["serial_s"] == {"setup": 2.0, "results": 5.0}
    assert t["settled_states_made"] == 1 and t["computed"] == 3 and t["runs"] == 4
    assert t["worker_s"] == {"settling": 15.0, "release": 130.0, "postprocess": 3.5,
                             "idle": 2 * 80.0 - 145.0 - 3.5}
