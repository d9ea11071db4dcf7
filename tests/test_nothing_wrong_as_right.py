"""Issue 29, the faults a hostile trial found that the bad-input matrix cannot hold as one
command line: an edited manifest, two processes making one run, a full disk, a name that
would leave inputs/models, a sweep whose runs fail, and the bounds that must keep the
criticism's searched values and the paper's cases valid.  No LIGGGHTS here (fast tier)."""

from __future__ import annotations

import errno
import json
import multiprocessing
import os
import pathlib
import signal
import threading
import time
from pathlib import Path

import pytest

from liggghts_flume.cli import main
from liggghts_flume.errors import FlumeInputError
from liggghts_flume.runstore import (CONTENT_SHA256, MANIFEST, RunStore, inspect_run,
                                     read_record)

REPORT = Path(__file__).resolve().parent.parent / "results" / "diagnosis" / "report.json"


def _produce(d: Path) -> dict:
    (d / "forces.txt").write_text("# t wall\n0.0 1.0\n0.1 94.8\n")
    return {"n_stones_inserted": 53}


def _edit_manifest(run: Path, change) -> None:
    m = json.loads((run / MANIFEST).read_text())
    change(m)
    (run / MANIFEST).write_text(json.dumps(m, indent=2))       # valid JSON, other content


# --- the manifest's content ------------------------------------------------------------

def test_a_manifest_edited_as_valid_json_is_damaged_in_reuse_check_and_plot(tmp_path, capsys):
    store = RunStore(tmp_path / "runs")
    params = {"flume": {"slope_angle_deg": 45.0}, "seed": 1}
    rec = store.run("flume", params, _produce)

    def to_30(m):
        m["parameters"]["flume"]["slope_angle_deg"] = 30.0
        m.pop(CONTENT_SHA256)          # as a run from before issue 29: the key check alone
    _edit_manifest(rec.path, to_30)
    problem, _ = inspect_run(rec.path)
    assert problem.startswith("damaged: manifest.json's kind and parameters do not hash")
    assert store.find("flume", params) is None
    assert main(["store", "check", "--store", str(store.root)]) == 1
    assert f"damaged    {rec.path.name}" in capsys.readouterr().out
    assert main(["plot", str(rec.path)]) == 2
    assert "do not hash to the run's key" in capsys.readouterr().err
    # reuse sets it aside and makes the run again, with the parameters of its key
    again = store.run("flume", params, _produce)
    assert again.params["flume"]["slope_angle_deg"] == 45.0
    assert len(list(store.root.glob(".broken-*"))) == 1


def test_any_other_edit_of_a_manifest_fails_its_own_hash(tmp_path):
    store = RunStore(tmp_path / "runs")
    rec = store.run("flume", {"seed": 2}, _produce)
    assert rec.manifest[CONTENT_SHA256]
    _edit_manifest(rec.path, lambda m: m.update(n_stones_inserted=52))
    problem, _ = inspect_run(rec.path)
    assert problem == "damaged: manifest.json differs from its own manifest_sha256 (edited after the run)"


def test_a_manifest_from_before_its_hash_is_still_reused(tmp_path):
    # the existing stores' runs have no manifest_sha256: their key is checked, nothing else
    store = RunStore(tmp_path / "runs")
    rec = store.run("flume", {"seed": 3}, _produce)
    _edit_manifest(rec.path, lambda m: m.pop(CONTENT_SHA256))
    assert inspect_run(rec.path)[0] is None
    assert store.run("flume", {"seed": 3}, lambda d: pytest.fail("recomputed")).path == rec.path


def test_run_file_passes_verify_to_the_store(tmp_path, monkeypatch):
    # the path `flume run FILE --verify` takes (its real effect on a run: test_sweep_run)
    import liggghts_flume.sweep.run_file as rf

    seen = []

    def fake(sf, store, **kw):
        seen.append(store.verify)
        raise FlumeInputError("stop", 1, "here")
    monkeypatch.setattr(rf, "run_scenario", fake)
    f = tmp_path / "s.toml"
    f.write_text("")
    assert main(["run", str(f), "--store", str(tmp_path / "s"), "--verify"]) == 2
    assert main(["run", str(f), "--store", str(tmp_path / "s")]) == 2
    assert seen == [True, False]


# --- one run key, one computation ------------------------------------------------------

def test_two_concurrent_requests_for_one_run_compute_it_once(tmp_path):
    root = tmp_path / "runs"
    calls, started = [], threading.Event()

    def slow(d):
        calls.append(threading.current_thread().name)
        started.set()
        time.sleep(0.5)
        return _produce(d)

    out = {}

    def ask(name):
        if name == "second":
            started.wait(5)
        out[name] = RunStore(root).run("flume", {"seed": 4}, slow).path
    threads = [threading.Thread(target=ask, args=(n,), name=n) for n in ("first", "second")]
    for t in threads:
        t.start()
    for t in threads:
        t.join(10)
    assert calls == ["first"]
    assert out["first"] == out["second"]
    assert sorted(p.name for p in root.iterdir()) == [out["first"].name]   # no lock file left


def _hold_forever(root):
    RunStore(root).run("flume", {"seed": 5}, lambda d: time.sleep(600))


def test_a_killed_holder_of_a_run_lock_does_not_block(tmp_path):
    root = tmp_path / "runs"
    child = multiprocessing.get_context("fork").Process(target=_hold_forever, args=(root,))
    child.start()
    deadline = time.monotonic() + 10
    while not list(root.glob(".tmp-*")) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert list(root.glob(".lock-*")), "the child holds the lock"
    os.kill(child.pid, signal.SIGKILL)
    child.join(5)
    done = {}
    t = threading.Thread(target=lambda: done.update(
        rec=RunStore(root).run("flume", {"seed": 5}, _produce)), daemon=True)
    t.start()
    t.join(10)
    assert "rec" in done, "blocked by a dead process's lock"
    assert read_record(done["rec"].path).params == {"seed": 5}


# --- a full disk -----------------------------------------------------------------------

def _enospc(*a, **k):
    raise OSError(errno.ENOSPC, "No space left on device", str(a[0]) if a else None)


def test_a_full_disk_during_a_run_leaves_no_tmp_and_is_one_line(tmp_path, capsys):
    from liggghts_flume.cli import handled

    store = RunStore(tmp_path / "runs")

    def produce(d):
        (d / "in.liggghts").write_text("x" * 3_000_000)      # the 3 MB the issue saw left
        raise OSError(errno.ENOSPC, "No space left on device", str(d / "forces.txt"))
    assert handled(lambda: store.run("flume", {"seed": 6}, produce), "flume run") == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("flume: error: ")
    assert "forces.txt: No space left on device" in err[0]
    assert list(store.root.iterdir()) == []


def test_init_on_a_full_disk_leaves_no_file(tmp_path, monkeypatch, capsys):
    # an empty scenario file is the default case: a 0-byte file must not be left
    target = tmp_path / "case.toml"
    monkeypatch.setattr(pathlib.Path, "write_text", _enospc)
    assert main(["init", str(target)]) == 2
    assert "No space left on device" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


# --- names that become paths -----------------------------------------------------------

@pytest.mark.parametrize("name", ["../../evil", "a/b", "..", ".hidden", "x/../../y"])
def test_adopt_writes_nothing_outside_its_model_directory(name, tmp_path, monkeypatch, capsys):
    import liggghts_flume.models as models

    inner = tmp_path / "pkg" / "inputs" / "models"
    inner.mkdir(parents=True)
    monkeypatch.setattr(models, "MODEL_DIR", inner)
    assert main(["adopt", "--report", str(REPORT), "--name", name, "--allow-implausible"]) == 2
    assert f"--name={name!r} is not allowed: a name of letters" in capsys.readouterr().err
    assert [p for p in tmp_path.rglob("*") if p.is_file()] == []
    # a plain name is written where it belongs
    assert main(["adopt", "--report", str(REPORT), "--name", "mine-v1",
                 "--allow-implausible"]) == 0
    assert [p.relative_to(tmp_path) for p in tmp_path.rglob("*.toml")] == [
        Path("pkg/inputs/models/mine-v1.toml")]


# --- a study whose runs fail -----------------------------------------------------------

def test_a_sweep_whose_runs_fail_exits_4_and_writes_the_table(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("LIGGGHTS_BINARY", "no-such-liggghts")
    monkeypatch.setenv("LIGGGHTS_FLUME_CACHE", str(tmp_path / "cache"))
    sweep = tmp_path / "s.toml"
    sweep.write_text('[base.stones]\nshape = "spheres"\n[base.cluster]\nreduced_to = 3\n'
                     '[vary]\n"wall.offset_m" = [0.0]\n')
    out = tmp_path / "out"
    assert main(["sweep", str(sweep), "--out", str(out), "--store", str(tmp_path / "runs"),
                 "--workers", "1"]) == 4
    err = capsys.readouterr().err
    assert "\nflume: incomplete: 1 of 1 runs failed" in err and "SolverNotFound" in err
    assert (out / "runs.csv").exists() and (out / "sweep.json").exists()


# --- bounds: physical, one home, and the searched values stay valid --------------------

def test_pad_bounds_keep_the_criticisms_values_and_the_adopted_models_valid():
    from liggghts_flume.diagnosis import features as F
    from liggghts_flume.models import PadSettings, load_model
    from liggghts_flume.scenario import RunControl

    control = RunControl()
    for rate in F.SCAN_RATES_HZ:
        PadSettings(frame="scan", rate_hz=rate).check_run(control)
    for window in F.SENSOR_WINDOWS_S:
        PadSettings(window_s=window).check_run(control)
    short = RunControl(max_time_s=0.5, min_time_s=0.5)      # the README's short run
    for name in ("extended-v1", "extended-v2"):
        load_model(name).pad.check_run(short)
    with pytest.raises(FlumeInputError, match=r"window_s=1e-09 .*force series"):
        PadSettings(window_s=1e-9).check_run(control)
    with pytest.raises(FlumeInputError, match=r"window_s=10.0 .*shorter than the run"):
        PadSettings(window_s=10.0).check_run(control)
    with pytest.raises(FlumeInputError, match=r"rate_hz=1000000000.0"):
        PadSettings(rate_hz=1e9)
    with pytest.raises(FlumeInputError, match=r"rate_hz=50000.0 .*force-series bin"):
        PadSettings(frame="scan", rate_hz=5e4).check_run(control)


def test_the_release_box_check_passes_the_papers_cases_and_refuses_a_box_too_small():
    from liggghts_flume.diagnosis.scenarios import get_scenario
    from liggghts_flume.geometry import Flume
    from liggghts_flume.scenario import INSERTION_PACKING_FRACTION, Scenario, check_release_box

    for cluster in ("C1", "C2"):
        for angle in (30.0, 45.0, 60.0):
            check_release_box(Flume(slope_angle_deg=angle), cluster)
    for name in ("small", "runout", "paper"):          # the diagnosis' flumes, every cell
        sc = get_scenario(name)
        for c, a, o in sc.configurations:
            sc.scenario(c, a, o, 1)
    # C2 (13 kg at 2600 kg/m^3) needs 0.005 / 0.383 m^3: a box 1 cm shorter than that fails
    need = 13.0 / 2600.0 / INSERTION_PACKING_FRACTION
    length = need / (0.3 * 0.6)
    check_release_box(Flume(box_length_m=round(length + 0.01, 3)), "C2")
    with pytest.raises(FlumeInputError, match=r"box_length_m=.* a release box that holds the cluster"):
        check_release_box(Flume(box_length_m=round(length - 0.01, 3)), "C2")
    with pytest.raises(FlumeInputError, match=r"box_length_m=0.05 "):
        Scenario(flume=Flume(box_length_m=0.05, box_height_m=0.05))
    Scenario(flume=Flume(box_length_m=0.05, box_height_m=0.05), n_stones=3)   # 3 stones fit


def test_one_clump_resolution_bound_in_every_verb():
    from liggghts_flume.calibration.plans import DropPlan
    from liggghts_flume.constants import MAX_SPHERES_PER_CLUMP
    from liggghts_flume.rocks import build_cluster
    from liggghts_flume.scenario import Scenario

    n = MAX_SPHERES_PER_CLUMP + 1
    for call in (lambda: Scenario(spheres_per_clump=n),
                 lambda: build_cluster("C1", "clumps", seed=1, spheres_per_clump=n),
                 lambda: DropPlan(spheres_per_clump=n)):
        with pytest.raises(FlumeInputError, match=rf"spheres_per_clump={n} .*\[1, 200\]"):
            call()


def test_a_pad_with_no_frame_in_the_run_is_drawn_around_the_raw_peak(tmp_path):
    # issue 29: `flume run --shape spheres --max-time 0.5 --model extended-v2` (a 1.438 Hz
    # scan, no frame in 0.5 s) raised "Axis limits cannot be NaN or Inf" in the report
    import numpy as np

    from postproc.figures import plot_force_history
    from postproc.sensor import SensedForce, TactileSensor

    none = np.zeros(0)
    sensed = SensedForce(none, none, none, np.zeros((0, 0), bool), False,
                         TactileSensor(sampling_rate_hz=1.438, frame="scan"))
    assert np.isnan(sensed.peak_time_s)
    t = np.arange(1, 10001) * 5e-5
    raw = np.where(np.abs(t - 0.3) < 0.01, 50.0, 0.0)
    png = plot_force_history(t, raw, sensed, tmp_path / "wall_force.png", title="x")
    assert png.stat().st_size > 10000


def test_a_campaign_whose_runs_fail_exits_4(tmp_path, monkeypatch, capsys):
    # the README's exit code 4, for the campaign as for the sweep above
    monkeypatch.setenv("LIGGGHTS_BINARY", "no-such-liggghts")
    monkeypatch.setenv("LIGGGHTS_FLUME_CACHE", str(tmp_path / "cache"))
    base = tmp_path / "base.toml"
    base.write_text("[cluster]\nreduced_to = 3\n")
    assert main(["campaign", "--small", "--seeds", "1", "--base", str(base), "--workers", "1",
                 "--no-figures", "--out", str(tmp_path / "c"), "--store",
                 str(tmp_path / "runs")]) == 4
    assert "flume: campaign incomplete: 4 run(s) failed" in capsys.readouterr().err
