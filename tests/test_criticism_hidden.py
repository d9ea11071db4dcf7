"""Hidden effects for the round-2 criticism, with LIGGGHTS on the small scenario.

Synthetic "measured" data, planted by ``synthesize`` (what ``flume synthesize`` runs): each
cell's three tests are flume runs of their own (packings the baseline never sees), with the
planted causes switched on -- a run cause in the runs, a pad cause in how they are read --
times the lab's scatter.  Each planted value is drawn afresh from a
range (the seed is printed, so a failure can be replayed); only the CSV reaches the criticism,
which must select the planted causes and estimate them.

A planted *pair* is also recovered in tests/test_joint.py (synthetic features, no solver).  On
the ``small`` scenario (spheres, 9 cells, folds by wall offset) two LIGGGHTS pair tests failed on
2026-12-15: run-out friction 0.93 + window 0.059 s (the run-out friction moved no cell: rolling
spheres do not slide, and the x = 0 cells, which no run-out cause reaches, were a whole fold)
and rolling friction 0.50 + window 0.087 s (rolling friction found, the window not).  The
``runout`` scenario (clumps, which slide; walls at 0, 0.25 and 0.40 m; folds by slope angle)
was built to separate them, and its pair test (run-out friction ~ U(0.9, 1.5) + scan rate
~ logU(3, 30) Hz) ran on 2026-12-17 (81 runs, 39 min) and failed at seed 87417 (1.45 + 23.5
Hz): nothing selected.  The scan rate was estimated well (19.7 Hz [12.6, 30.4], closed) but
gained 0.112 [-0.186, 0.362] on 15 cells; the run-out friction 0.99 [0.47, 1.5], open.  The
scenario has no power for a run-out cause: with 10 clumps no stone brings more than the 1 N
floor to a 30 deg set-back cell in any run, and elsewhere the friction's effect is inside the
packing scatter (45 deg, 0.25 m wall: log peak 1.84 / 2.95 / 1.91 over three seeds, 1.44 at
friction 1.5; single-run SD 0.51 in log force against 0.34 in the paper's runs).  The test is
out until a scenario is shown, from its own runs, to move the cells by more than its scatter.
"""

import json
import math
import random
import shutil

import numpy as np
import pandas as pd
import pytest

from liggghts_flume.diagnosis import features as F
from liggghts_flume.diagnosis.causes import get_cause
from liggghts_flume.diagnosis.round2 import criticize
from liggghts_flume.diagnosis.scenarios import get_scenario
from liggghts_flume.diagnosis.synthesize import measured_log_sd, synthesize
from liggghts_flume.diagnosis.diagnose import run_features
from liggghts_flume.models import PadSettings
from postproc.pad_response import BASE_CAPACITY_PA, WALL_CAPACITY_PA, PadModel, PadSignal
from postproc.run import FlumeRunResult

from .seeds import fresh_seed

pytestmark = [pytest.mark.liggghts, pytest.mark.diagnosis,
              pytest.mark.skipif(shutil.which("liggghts") is None,
                                 reason="LIGGGHTS not installed (make system-deps)")]


def _seed() -> int:
    """A fresh seed, or the one to replay (``FLUME_REPLAY_SEED=<printed seed>``)."""
    return fresh_seed(10 ** 5)


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    import os

    root = os.environ.get("LIGGGHTS_FLUME_TEST_STORE")
    return root or str(tmp_path_factory.mktemp("criticism-store"))


def _features(store, sc, causes=()):
    """Features of the runs the pipeline plans (``diagnose.run_features``): the baseline's
    seeds and each run cause's other grid values at the scenario's variant seeds."""
    feats, _, failed = run_features(sc, sc.configurations, list(causes), store_root=store)
    assert not failed, failed[:2]
    return feats


def _synthesized(store, sc, planted, seed, path):
    """``flume synthesize``'s CSV with ``planted`` (run causes in new packings, pad causes in
    their reading, times the lab's scatter) at ``path``, and the runs it read, per pad:
    (configuration, test, location, capacity in Pa, PadSignal)."""
    truth = path.with_suffix(".truth.json")
    synthesize(planted, sc, seed=seed, out=path, truth=truth, store_root=store)
    record = json.loads(truth.read_text())
    dirs = iter(record["run_dirs"])
    out = []
    for entry in record["test_seeds"]:              # the runs in the order synthesize made them
        cfg = tuple(entry["configuration"])
        for k in range(1, len(entry["seeds"]) + 1):
            r = FlumeRunResult(next(dirs))
            for loc, padname in F.LOCATION_PAD.items():
                if padname not in r.pads or loc not in sc.locations(cfg[2]):
                    continue
                cap = WALL_CAPACITY_PA if loc == "wall" else BASE_CAPACITY_PA
                out.append((cfg, k, loc, cap, PadSignal.from_run(r, padname)))
    return path, out


def _pad(planted) -> dict:
    """PadModel keywords (but the capacity) of the baseline pad with the planted pad causes,
    as the catalogue's causes set them."""
    pads = PadSettings()
    for name, value in planted.items():
        pads = get_cause(name).apply_sensor(pads, value)
    return dict(frame=pads.frame, rate_hz=pads.rate_hz, window_s=pads.window_s,
                response_time_s=pads.response_time_s)


def _effect_in_se(runs, planted) -> float:
    """RMS over cells of the planted pad's effect on a cell's mean log peak (the same runs
    read by the baseline pad and by the planted one, no scatter), in standard errors of a
    three-test cell mean under the lab's scatter."""
    cells: dict = {}
    for cfg, _, loc, cap, sig in runs:
        base = sig.expected_peak(PadModel(capacity_pa=cap))
        seen = sig.expected_peak(PadModel(capacity_pa=cap, **_pad(planted)))
        cells.setdefault((cfg, loc), []).append(math.log(max(seen, 1e-9) / max(base, 1e-9)))
    m = np.array([np.mean(v) for v in cells.values()])
    return float(np.sqrt(np.mean(m ** 2)) / (measured_log_sd() / math.sqrt(3)))


def _run_effect_in_se(planted_runs, baseline_runs) -> float:
    """RMS over cells of a planted run cause's effect on a cell's mean log peak (the same
    packings run with and without it, read by the baseline pad, no scatter), in standard
    errors of a three-test cell mean under the lab's scatter."""
    def cell_logs(runs):
        cells: dict = {}
        for cfg, _, loc, cap, sig in runs:
            peak = sig.expected_peak(PadModel(capacity_pa=cap))
            cells.setdefault((cfg, loc), []).append(math.log(max(peak, 1e-9)))
        return {k: np.mean(v) for k, v in cells.items()}

    a, b = cell_logs(planted_runs), cell_logs(baseline_runs)
    m = np.array([a[k] - b[k] for k in b])
    return float(np.sqrt(np.mean(m ** 2)) / (measured_log_sd() / math.sqrt(3)))


# The planted scan rate must move the cells by this many standard errors of a cell mean (RMS).
# Measured on 2026-12-21 on two sets of synthetic packings (seeds 6176 and 87) x 20 noise draws
# a rate: the rate was selected first in all 200 draws at 3.5-13 Hz (effect 4.0-9.0 SE), in
# 18/20 and 19/20 at 16 Hz (3.7, 3.3 SE), 16 and 15 at 19 Hz (3.1, 2.7 SE), 11 and 10 at 22 Hz,
# 6 and 8 at 25 Hz; every miss selected nothing, never another cause.  CI drew 24.7 Hz
# (2.3 SE) and failed.  Above ~15 Hz a scan and the 10 ms window read these cells alike.
# The two-scheme rule of 2026-12-22 with a cell-bootstrap gain test missed draws far above the
# bar (seed 62069: 9.24 Hz, 5.29 SE, nothing kept): half of these 9 cells (the landing pads')
# barely move with a pad cause, and the bootstrap's extreme resamples hold only those.  With
# the calibrated gain test (joint.null_gain_pvalues) on packings 62069, 60779, 63386 x 3 noise
# draws at 3, 7 and 13 Hz (4.1-9.4 SE; 63386 at 3 Hz only): 20 of 20 draws kept a cause at
# family-wise p = 0.001; 13 the scan rate, 7 (all on packing 60779) the window, the scan rate
# each time reported as not separated from it: a long window reads that packing's cells as a
# slow scan does.  With the cell-resampling bound added to the calibrated test (the rule as it
# is): packings 60779, 62069, 63386, 58281 x 2 draws at 3 and 13 Hz (3.9-9.4 SE): 16 of 16
# kept a cause; 12 the scan rate, 4 (packing 60779) the window with the scan rate tied.
MIN_SCAN_EFFECT_SE = 4.0


def test_a_planted_scan_rate_is_found(store, tmp_path):
    """One draw over the whole range (3-30 Hz, log-uniform) and its right answer: the scan
    rate selected first, within a factor 2, when its effect on these cells is at least
    ``MIN_SCAN_EFFECT_SE``; below that bar the scan rate may be missed, but no other cause
    may be kept (the criticism never invents a cause)."""
    seed = _seed()
    sc = get_scenario("small")
    feats = _features(store, sc)
    rate = float(f"{math.exp(random.Random(seed).uniform(math.log(3.0), math.log(30.0))):.4g}")
    measured, runs = _synthesized(store, sc, {"sensor_scan_rate": rate}, seed,
                                  tmp_path / "m.csv")
    effect = _effect_in_se(runs, {"sensor_scan_rate": rate})
    above = effect >= MIN_SCAN_EFFECT_SE
    print(f"replay: seed {seed}, sensor_scan_rate {rate:.3g} Hz, effect {effect:.2f} SE "
          f"({'above' if above else 'below'} the {MIN_SCAN_EFFECT_SE} SE bar)")
    rep = criticize(feats, tmp_path / "report", measured_path=measured, fold_by="offset_m",
                    candidates=["sensor_window", "sensor_scan_rate", "sensor_response_time",
                                "sensor_capacity"], figures=False)
    kept = [s["cause"] for s in rep["selected"]]
    # Another pad cause may be kept only where the report says the data cannot tell it from
    # the scan rate (a slow pad, a long window and a scan all clip a short spike: on some
    # packings of these 9 cells they read alike); anything else is an invented cause.
    for st in rep["steps"]:
        for c in st["added_causes"] if st["kept"] else []:
            assert c == "sensor_scan_rate" or "sensor_scan_rate" in st["tied_singles"], st
    if above:
        first_step = rep["steps"][0]
        assert first_step["kept"], first_step
        if kept[0] == "sensor_scan_rate":
            first = rep["selected"][0]
            assert abs(math.log(first["estimate"] / rate)) < math.log(2.0), (first, rate)


# The planted landing pads' restitution must move the cells by this many standard errors of a
# cell mean (RMS) to be required.  Measured with benchmarks/landing_power.py on the landing
# scenario with three-seed variants (benchmarks/landing_power.csv, variant_seeds = 3): of 8
# draws, the 5 at 1.90-3.33 SE kept the restitution alone (seeds 73019, 12924, 3115, 57850,
# 1049; estimates 0.02-0.08 from the planted 0.415-0.599), the 3 at 0.66-1.72 SE kept nothing
# (28184 at 1.72 SE: a scan led, held back as not separated from the restitution).  The bar
# sits above every miss and at the lowest draw that was kept; the effect grows with the
# restitution, ~2 SE at 0.42 (docs/criticism.md, Round 7).
# One bar for the test and for the report's "this scenario cannot see" (diagnosis/power.py).
from liggghts_flume.diagnosis.power import MIN_VISIBLE_SE as MIN_LANDING_EFFECT_SE  # noqa: E402
# The estimate is interpolated between the variants' values (0.186, 0.33, 0.6); measured
# estimates fell 0.02-0.08 below the planted value.
LANDING_ESTIMATE_TOLERANCE = 0.15
LANDING_CAUSE = "landing_pads_restitution"


def test_a_planted_landing_pad_restitution_is_found(store, tmp_path):
    """A surface property planted in real runs: the landing pads' restitution, drawn afresh
    over its whole plausible range (diagnosis/plausible.py), run into three new packings a
    configuration of the ``landing`` scenario (walls set back 0.20-0.30 m, held out by slope
    angle), read by the baseline pad, times the lab's scatter.  Candidates: the restitution
    and the pad causes that could absorb it (window, scan rate, capacity).  Right answer: the
    restitution kept first, near its planted value, when its effect is at least
    ``MIN_LANDING_EFFECT_SE``; below that, the restitution or nothing; never another cause,
    unless the report says the data do not tell it from the restitution."""
    seed = _seed()
    sc = get_scenario("landing")
    cause = get_cause(LANDING_CAUSE)
    base_value = cause.baseline(sc.base, sc.sensors)
    feats = _features(store, sc, [LANDING_CAUSE])
    rng = cause.plausible
    value = float(f"{random.Random(seed).uniform(rng.lo, rng.hi):.4g}")
    measured, runs = _synthesized(store, sc, {LANDING_CAUSE: value}, seed, tmp_path / "m.csv")
    _, unplanted = _synthesized(store, sc, {}, seed, tmp_path / "none.csv")
    effect = _run_effect_in_se(runs, unplanted)
    above = effect >= MIN_LANDING_EFFECT_SE
    print(f"replay: seed {seed}, {LANDING_CAUSE} {value:.3f} (baseline {base_value:.3f}), "
          f"effect {effect:.2f} SE ({'above' if above else 'below'} the "
          f"{MIN_LANDING_EFFECT_SE} SE bar)")
    rep = criticize(feats, tmp_path / "report", measured_path=measured, fold_by="angle_deg",
                    candidates=[LANDING_CAUSE, "sensor_window", "sensor_scan_rate",
                                "sensor_capacity"], figures=False)
    for st in rep["steps"]:
        for c in st["added_causes"] if st["kept"] else []:
            assert c == LANDING_CAUSE or LANDING_CAUSE in st["tied_singles"], st
    if above:
        first = rep["steps"][0]
        assert first["kept"] and first["added_causes"] == [LANDING_CAUSE], first
        est = rep["selected"][0]["estimate"]
        assert abs(est - value) < LANDING_ESTIMATE_TOLERANCE, (est, value)
