"""Joint fits and the forward selection on features tables whose answer is known (no solver).

The synthetic features have a sensed peak that falls with the frame window and the
dielectric's lag and saturates at the capacity, each cell with its own sensitivity; the
"measured" cells are that model at planted values (drawn afresh each run from a range, the
seed printed) with the lab's scatter.  The selection must find the planted causes, and no
cause when nothing is planted.
"""

import math
import random
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from liggghts_flume.diagnosis import features as F
from liggghts_flume.diagnosis import joint
from liggghts_flume.diagnosis.round2 import measured_cells
from liggghts_flume.errors import FlumeInputError

from .seeds import fresh_seed

CONFIGS = [(c, a, o) for c in ("C1", "C2") for a in (30.0, 45.0, 60.0)
           for o in (0.0, 0.25, 0.40, 0.60)]


def _truth(rng, n_cells):
    return {"level": rng.uniform(np.log(5), np.log(800), n_cells),
            "beta": rng.uniform(0.2, 0.9, n_cells),        # window sensitivity
            "headroom": rng.uniform(0.5, 4.5, n_cells)}     # log capacity margin at 345 kPa


def _log_peak(t, i, window, tau, cap_kpa, shape_shift=0.0):
    w = max(window, tau, F.BASE_WINDOW_S)
    lp = t["level"][i] + shape_shift - t["beta"][i] * math.log(w / F.BASE_WINDOW_S)
    # a cell saturates when its load density exceeds the capacity: at 15-60 kPa about half
    # of the cells do, so both the window (unsaturated cells) and the capacity show
    cap = math.log(cap_kpa / 345.0) + t["level"][i] + t["headroom"][i]
    return min(lp, cap)


def _tables(t, cells, planted, rng, noise=0.15):
    rows, meas = [], []
    specs = F.frame_specs()
    for i, r in cells.iterrows():
        cl, ang, off, loc = r["cluster"], r["angle_deg"], r["offset_m"], r["location"]
        for shape, shift in (("spheres", 0.0), ("clumps", -0.6)):
            for seed in (1, 2, 3):
                key = f"flume-{shape}-{i}-{seed}"
                eps = rng.normal(0, noise)
                for frame, rate, window in specs:
                    w = window if frame == "integrate" else 1.0 / rate
                    for tau in F.RESPONSE_TIMES_S:
                        for cap in F.CAPACITIES_KPA:
                            rows.append((key, cl, ang, off, shape, seed, loc, frame, rate,
                                         window, tau, cap,
                                         math.exp(_log_peak(t, i, w, tau, cap, shift) + eps)))
        true = _log_peak(t, i, planted.get("sensor_window", F.BASE_WINDOW_S), 0.0,
                         planted.get("sensor_capacity", 345.0))
        for test in (1, 2, 3):
            meas.append((r["cluster"], r["angle_deg"], r["offset_m"], r["location"], test,
                         math.exp(true + rng.normal(0, 0.3))))
    cols = ["run_key", "cluster", "angle_deg", "offset_m", "shape", "seed", "location", "frame",
            "rate_hz", "window_s", "response_time_s", "wall_capacity_kpa", "peak_N"]
    f = pd.DataFrame(rows, columns=cols)
    for c in F.RUN_CAUSE_COLUMNS:
        f[c] = 0.38
    f["bed"] = "perforated"
    m = pd.DataFrame(meas, columns=["cluster", "angle_deg", "offset_m", "location", "test",
                                    "force_N"])
    return f, m


def _cells():
    return pd.DataFrame([(c, a, o, loc) for c, a, o in CONFIGS
                         for loc in (("wall", "base") if o > 0 else ("wall",))],
                        columns=["cluster", "angle_deg", "offset_m", "location"])


def _data(planted, seed, tmp_path):
    rng = np.random.default_rng(seed)
    cells = _cells()
    t = _truth(rng, len(cells))
    feats, meas = _tables(t, cells, planted, rng)
    path = tmp_path / "measured.csv"
    meas.to_csv(path, index=False)
    mc, s2, _ = measured_cells(path)
    return joint.build(mc, feats, s2_lab=s2)


LAB_TESTS, LAB_LOG_SD = 3, 0.3          # _tables' "measured" cells: 3 tests, 0.3 in log


def _effects(t, n_cells, planted):
    """What each planted cause does to the cells' log peaks, the other cause planted too:
    the RMS change (the window against the 10 ms window, the capacity against 345 kPa),
    and its spread over the cells about their mean change (the part a uniform offset,
    such as the clumps' -0.6 in these tables, cannot mimic)."""
    w, c = planted["sensor_window"], planted["sensor_capacity"]
    both = np.array([_log_peak(t, i, w, 0.0, c) for i in range(n_cells)])
    out = {}
    for name, other in (("sensor_window", [_log_peak(t, i, F.BASE_WINDOW_S, 0.0, c)
                                           for i in range(n_cells)]),
                        ("sensor_capacity", [_log_peak(t, i, w, 0.0, 345.0)
                                             for i in range(n_cells)])):
        d = both - np.array(other)
        out[name] = float(np.sqrt(np.mean(d ** 2)))
        out[name + "_spread"] = float(np.std(d))
    return out


def _detectable_pair(seed):
    """Planted values drawn from their ranges until each cause moves the cells by at least
    twice the lab's standard error of a cell mean (SE = 0.3 / 3**0.5 in log) in RMS, and by
    three SE in its spread about a uniform offset.  A cause the lab's three tests a cell
    cannot tell from scatter, or from another candidate's uniform shift, is no test of the
    selection: a short window lowers every cell by much the same amount, as the shape's
    candidate (clumps, -0.6) does.  With the RMS bar alone 58 of 60 draws passed; the two
    that failed (seeds 1010 and 1038: window 0.033 and 0.025 s, RMS 0.47 and 0.35, spread
    0.38 and 0.27) selected the shape and the capacity.  The spread bar was then checked
    on 60 new seeds (docs/criticism.md).  Some truths (cells of near-equal window
    sensitivity) admit no such pair: the truth is then drawn again.  Returns the planted
    values, their effects and the data seed (the truth's, for _data)."""
    rng = random.Random(seed)
    cells = _cells()
    se = LAB_LOG_SD / math.sqrt(LAB_TESTS)
    bar = {"sensor_window": 2 * se, "sensor_capacity": 2 * se,
           "sensor_window_spread": 3 * se, "sensor_capacity_spread": 3 * se}
    for attempt in range(100):
        data_seed = seed * 100 + attempt
        t = _truth(np.random.default_rng(data_seed), len(cells))
        for _ in range(20):
            # a longer window lowers the frames below any capacity in this synthetic pad,
            # and a higher capacity saturates too few cells to be seen
            planted = {"sensor_window": math.exp(rng.uniform(math.log(0.02), math.log(0.15))),
                       "sensor_capacity": math.exp(rng.uniform(math.log(8.0), math.log(25.0)))}
            effects = _effects(t, len(cells), planted)
            if all(effects[k] >= b for k, b in bar.items()):
                return planted, effects, data_seed
    raise AssertionError(f"seed {seed}: no detectable pair in 2000 draws")


def test_a_planted_window_and_capacity_are_both_selected_with_intervals_that_hold_them(tmp_path):
    seed = fresh_seed()
    planted, effects, data_seed = _detectable_pair(seed)
    print(f"replay: seed {seed} (data seed {data_seed}), planted {planted}, effects in log "
          f"{effects}")
    data = _data(planted, data_seed, tmp_path)
    sel = joint.forward_selection(data, ["sensor_window", "sensor_capacity", "shape"],
                                  seed=seed)
    chosen = {s["cause"]: s for s in sel["selected"]}
    assert set(chosen) == {"sensor_window", "sensor_capacity"}, sel["steps"]
    for name, value in planted.items():
        est = chosen[name]["estimate"]
        assert abs(math.log(est / value)) < 0.35, (name, est, value, seed)
    # each kept step lowered the held-out error by more than its interval's width from 0
    assert all(s["gain_ci"][0] > 0 for s in sel["steps"] if s["kept"])
    _assert_kept_causes_are_told_from_their_baseline(data, sel)


def test_nothing_is_selected_when_the_baseline_is_right(tmp_path):
    seed = fresh_seed()
    print(f"replay: seed {seed}")
    data = _data({}, seed, tmp_path)
    sel = joint.forward_selection(data, ["sensor_window", "sensor_capacity"], seed=seed)
    assert sel["selected"] == [], sel["steps"]


def test_two_frame_formations_cannot_be_combined(tmp_path):
    with pytest.raises(FlumeInputError, match="frame formation"):
        joint.Model(("sensor_window", "sensor_scan_rate"))


def test_two_recalibrated_choices_cannot_be_combined():
    with pytest.raises(FlumeInputError, match="one re-calibrated model choice at a time"):
        joint.Model(("contact_law", "rolling_model"), shape="clumps")


def _cell_of_rows(rows):
    """Each features row's cell index in _cells() order."""
    key = ["cluster", "angle_deg", "offset_m", "location"]
    cells = _cells().reset_index().rename(columns={"index": "cell"})
    return rows[key].merge(cells, on=key, how="left")["cell"].to_numpy()


def _write_measured(true_log, rng, path):
    """Three lab tests a cell at the given true log peaks, with the lab's scatter."""
    meas = [(r["cluster"], r["angle_deg"], r["offset_m"], r["location"], test,
             math.exp(true_log[i] + rng.normal(0, LAB_LOG_SD)))
            for i, r in _cells().iterrows() for test in range(1, LAB_TESTS + 1)]
    pd.DataFrame(meas, columns=["cluster", "angle_deg", "offset_m", "location", "test",
                                "force_N"]).to_csv(path, index=False)


def _with_law_variant(feats, t, meas_path, planted, rng, shape=None, shape_shift=0.0,
                      columns=(("normal_law", "hertz"),)):
    """Add seed-1 runs of a re-calibrated model choice (by default contact_law = hertz: other
    restitution and rolling friction inputs, as its own calibration gives; of one ``shape``
    only when given) whose log peaks differ from the baseline's by a per-cell shift, and
    rewrite the measured cells as that variant (``shape_shift``: its shape's offset)."""
    shift = rng.uniform(-1.5, 1.5, len(_cells()))
    base = feats[feats["seed"] == 1].copy()
    if shape is not None:
        base = base[base["shape"] == shape]
    idx = _cell_of_rows(base)
    var = base.assign(run_key=base["run_key"] + "-variant", **dict(columns),
                      restitution=0.21, rolling_friction=0.25,
                      peak_N=base["peak_N"].to_numpy() * np.exp(shift[idx]))
    _write_measured([_log_peak(t, i, planted["sensor_window"], 0.0, 345.0, shape_shift)
                     + shift[i] for i in range(len(_cells()))], rng, meas_path)
    return pd.concat([feats, var], ignore_index=True)


def _planted_choice(tmp_path, label, **variant):
    """A fresh seed, a planted pad window and the cell data of a re-calibrated choice's
    variant runs (``variant``: ``_with_law_variant``'s options) measured with that window.
    ``FLUME_REPLAY_SEED=<printed seed>`` replays a run."""
    seed = fresh_seed()
    rng = np.random.default_rng(seed)
    planted = {"sensor_window": math.exp(random.Random(seed).uniform(math.log(0.03),
                                                                      math.log(0.3)))}
    print(f"replay: seed {seed}, planted {planted}, {label}")
    cells = _cells()
    t = _truth(rng, len(cells))
    feats, _ = _tables(t, cells, {}, rng)
    path = tmp_path / "measured.csv"
    feats = _with_law_variant(feats, t, path, planted, rng, **variant)
    mc, s2, _ = measured_cells(path)
    return seed, planted, joint.build(mc, feats, s2_lab=s2)


def test_a_recalibrated_choice_and_a_pad_cause_are_selected_together(tmp_path):
    """A discrete run cause (its variant runs differ in their calibrated contact inputs too)
    planted with a pad window: both are selected, the law at its planted category."""
    seed, planted, data = _planted_choice(tmp_path, "contact_law hertz")
    assert data.run_axes["contact_law"]["spheres"] == ("hooke", ["hertz"])
    sel = joint.forward_selection(data, ["sensor_window", "sensor_capacity", "contact_law"],
                                  seed=seed)
    chosen = {s["cause"]: s for s in sel["selected"]}
    assert set(chosen) == {"sensor_window", "contact_law"}, sel["steps"]
    assert chosen["contact_law"]["estimate"] == "hertz"
    assert abs(math.log(chosen["sensor_window"]["estimate"] / planted["sensor_window"])) < 0.35


def test_a_clumps_only_choice_is_selected_by_the_clumps_selection_only(tmp_path):
    """A re-calibrated choice that exists for clumps only (24-sphere clumps), planted in the
    clumps: the spheres' selection cannot try it, the clumps' selection keeps it with the pad
    window.  (The criticism runs both: round2.clumps_selection.)"""
    seed, planted, data = _planted_choice(tmp_path, "clump_resolution 24", shape="clumps",
                                          shape_shift=-0.6, columns=(("spheres_per_clump", 24),))
    assert data.run_axes["clump_resolution"] == {"clumps": (12, [24])}
    names = ["sensor_window", "sensor_capacity", "clump_resolution"]
    spheres = joint.forward_selection(data, names, seed=seed)
    assert "clump_resolution" not in {s["cause"] for s in spheres["selected"]}
    clumps = joint.forward_selection(data, names, seed=seed, shape="clumps")
    chosen = {s["cause"]: s for s in clumps["selected"]}
    assert set(chosen) == {"sensor_window", "clump_resolution"}, clumps["steps"]
    assert chosen["clump_resolution"]["estimate"] == 24
    assert abs(math.log(chosen["sensor_window"]["estimate"] / planted["sensor_window"])) < 0.35


def test_the_criticism_of_clumps_only_runs_selects_with_clumps(tmp_path):
    """A features table with clump runs only (the ``runout`` scenario's): the criticism's
    baseline and selection take the clumps, and a planted window is found."""
    from liggghts_flume.diagnosis.round2 import criticize

    seed = fresh_seed()
    rng = np.random.default_rng(seed)
    window = math.exp(random.Random(seed).uniform(math.log(0.03), math.log(0.3)))
    print(f"replay: seed {seed}, sensor_window {window}")
    cells = _cells()
    t = _truth(rng, len(cells))
    feats, _ = _tables(t, cells, {}, rng)
    feats = feats[feats["shape"] == "clumps"]
    meas = [(r["cluster"], r["angle_deg"], r["offset_m"], r["location"], test,
             math.exp(_log_peak(t, i, window, 0.0, 345.0, -0.6) + rng.normal(0, 0.3)))
            for i, r in cells.iterrows() for test in (1, 2, 3)]
    path = tmp_path / "measured.csv"
    pd.DataFrame(meas, columns=["cluster", "angle_deg", "offset_m", "location", "test",
                                "force_N"]).to_csv(path, index=False)
    rep = criticize(feats, tmp_path / "report", measured_path=path, n_boot=200,
                    candidates=["sensor_window", "sensor_capacity"], figures=False)
    assert rep["selection_shape"] == "clumps"
    assert "clumps" in rep["baseline"]["model"]
    assert rep["selection_by_shape"] == {}
    assert [s["cause"] for s in rep["selected"]][:1] == ["sensor_window"], rep["steps"]


RUNOUT_FRICTION_RUNS = (0.1, 0.8, 1.5)       # variant runs (seed 1); the baseline's is 0.38


def _runout_world(rng):
    """A continuous run cause: each set-back cell's log peak falls linearly with the run-out
    friction (its own slope: more friction, fewer stones reach the pad or the wall); the
    toe-wall cells, which no run-out cause reaches, do not move."""
    cells = _cells()
    slope = np.where(cells["offset_m"] > 0, rng.uniform(-2.0, -0.2, len(cells)), 0.0)
    return cells, slope


def _runout_effects(t, slope, planted):
    """Each planted cause's change of the cells' log peaks, the other cause planted too, as
    the RMS of the part the other cause cannot mimic: a window lowers cell i by
    beta_i log(w / 10 ms) at any w, the run-out friction by slope_i (mu - 0.38) at any mu, so
    the other's effect is taken out by least squares along its direction."""
    n = len(slope)
    w, mu = planted["sensor_window"], planted["runout_friction"]
    shift = slope * (mu - 0.38)
    both = np.array([_log_peak(t, i, w, 0.0, 345.0) for i in range(n)]) + shift
    d = {"sensor_window": both - shift - [_log_peak(t, i, F.BASE_WINDOW_S, 0.0, 345.0)
                                           for i in range(n)],
         "runout_friction": shift}
    other = {"sensor_window": slope, "runout_friction": t["beta"][:n]}
    out = {}
    for name, e in d.items():
        u = np.asarray(other[name], float)
        rest = e - (e @ u) / (u @ u) * u
        out[name], out[name + "_not_mimicked"] = (float(np.sqrt(np.mean(e ** 2))),
                                                   float(np.sqrt(np.mean(rest ** 2))))
    return out


def test_a_planted_run_cause_and_a_pad_window_are_both_selected(tmp_path):
    """A continuous run cause (run-out friction, variant runs at three values) planted with a
    pad window, each drawn from its range until the part of its effect that the other cannot
    mimic moves the cells by 3 SE of a cell mean in RMS: both are selected first, each
    estimate near its planted value.  Measured 2026-12-21: with a 2 SE bar on the whole
    effect 1 of 36 draws failed (seed 54104, friction 0.73: RMS 0.44, of which the window
    mimicked most; window 0.127 s for 0.068, friction gain 0.044 [-0.006, 0.091]); with a
    2 SE bar on the part not mimicked 1 of 40 (seed 160953: 0.364 against 0.346, the friction
    estimated 0.76 [0.66, 0.92] for 0.89 but its gain 0.051 [-0.040, 0.136]).  ``FLUME_REPLAY_SEED=<printed seed>`` replays a run."""
    seed = fresh_seed()
    draw, rng = random.Random(seed), np.random.default_rng(seed)
    se = LAB_LOG_SD / math.sqrt(LAB_TESTS)
    t = _truth(rng, len(_cells()))
    cells, slope = _runout_world(rng)
    for _ in range(200):
        planted = {"sensor_window": math.exp(draw.uniform(math.log(0.02), math.log(0.15))),
                   "runout_friction": draw.uniform(0.1, 1.5)}
        effects = _runout_effects(t, slope, planted)
        if all(effects[k + "_not_mimicked"] >= 3 * se for k in ("sensor_window",
                                                               "runout_friction")):
            break
    else:
        raise AssertionError(f"seed {seed}: no detectable pair in 200 draws")
    print(f"replay: seed {seed}, planted {planted}, effects in log {effects}")
    feats, _ = _tables(t, cells, {}, rng)
    base = feats[feats["seed"] == 1]
    idx = _cell_of_rows(base)
    variants = [base.assign(run_key=base["run_key"] + f"-runout{v}", runout_friction=v,
                            peak_N=base["peak_N"].to_numpy() * np.exp(slope[idx] * (v - 0.38)))
                for v in RUNOUT_FRICTION_RUNS]
    path = tmp_path / "measured.csv"
    _write_measured([_log_peak(t, i, planted["sensor_window"], 0.0, 345.0)
                     + slope[i] * (planted["runout_friction"] - 0.38)
                     for i in range(len(cells))], rng, path)
    mc, s2, _ = measured_cells(path)
    data = joint.build(mc, pd.concat([feats, *variants], ignore_index=True), s2_lab=s2)
    assert data.run_axes["runout_friction"]["spheres"][1] == sorted(RUNOUT_FRICTION_RUNS)
    sel = joint.forward_selection(data, ["sensor_window", "sensor_capacity", "runout_friction"],
                                  seed=seed)
    # the planted pair comes first; a third cause may follow: in 1 of 42 draws (2026-12-21,
    # seed 197480) the capacity was kept third with a gain of 0.012 [0.003, 0.020] and an
    # interval over its whole range [100, 3000] kPa (docs/criticism.md)
    first_two = [c for s in sel["steps"] if s["kept"]
                 for c in s.get("added_causes", [s["added"]])][:2]
    assert set(first_two) == {"sensor_window", "runout_friction"}, sel["steps"]
    # estimates of the final joint fit, as reported
    chosen = {s["cause"]: s for s in sel["selected"]}
    assert abs(chosen["runout_friction"]["estimate"] - planted["runout_friction"]) < 0.2, (
        chosen["runout_friction"], planted)
    assert abs(math.log(chosen["sensor_window"]["estimate"] / planted["sensor_window"])) < 0.35
    _assert_kept_causes_are_told_from_their_baseline(data, sel)


def _assert_kept_causes_are_told_from_their_baseline(data, sel):
    """Every kept cause's profile chi^2 at its baseline value, in the final joint fit, is
    3.84 or more above the minimum; a cause passed over as not located is never kept."""
    final = joint.fit(data, joint.Model(tuple(sel["final_model"]), shape=sel["shape"]))
    for s in sel["selected"]:
        prof = final.profiles[s["cause"]]
        b = joint.baseline_x(data, s["cause"], sel["shape"])
        if b is None:
            continue
        at = prof[min(prof, key=lambda x: abs(x - b))] if not isinstance(b, str) else prof[b]
        assert at - min(prof.values()) >= joint.CHI2_95, (s, at, min(prof.values()))
    passed_over = {c for st in sel["steps"] for c in st.get("not_located", [])}
    assert not passed_over & {s["cause"] for s in sel["selected"]}, sel["steps"]


def _fit_with_profile(cause, profile, closed="closed"):
    return joint.JointFit(joint.Model((cause,)), {cause: None}, {}, min(profile.values()),
                          {cause: closed}, {}, {cause: profile})


def test_a_cause_is_located_only_when_its_baseline_is_excluded_and_its_search_not_open():
    """The likelihood-ratio rule of the forward selection on hand-made profiles: the
    baseline's profile chi^2 must be 3.84 above the minimum (the 95 % bound that closes a
    search); a search open at both ends never locates; a cause with no baseline on its axis
    (an instantaneous scan) is judged by its search alone."""
    x = [math.log(v) for v in (3.0, 30.0, 345.0, 3000.0)]
    assert joint.located(_fit_with_profile("sensor_capacity", dict(zip(x, (9.0, 0.0, 5.0, 6.0)))),
                         "sensor_capacity", math.log(345.0))
    assert not joint.located(_fit_with_profile("sensor_capacity",
                                               dict(zip(x, (9.0, 0.0, 3.0, 6.0)))),
                             "sensor_capacity", math.log(345.0))
    assert not joint.located(_fit_with_profile("sensor_capacity", dict(zip(x, (1, 0, 9, 1))),
                                               "open at both ends"), "sensor_capacity", None)
    assert joint.located(_fit_with_profile("sensor_scan_rate", {0.0: 0.0, 1.0: 9.0},
                                           "open at the low end"), "sensor_scan_rate", None)
    law = {"hooke": 10.0, "hertz": 7.0}
    assert not joint.located(_fit_with_profile("contact_law", law, "categorical"),
                             "contact_law", "hooke")
    law["hooke"] = 11.0
    assert joint.located(_fit_with_profile("contact_law", law, "categorical"), "contact_law",
                         "hooke")


def test_two_causes_that_mask_each_other_are_kept_as_a_pair(tmp_path, monkeypatch):
    """The CI failure of 2026-12-21 (seed 897826, 24-sphere clumps planted with a 31 ms pad
    window): each cause alone leaves the other's effect in the residuals (the best single,
    clump_resolution, is held out at 0.724 from 0.967); together the two are held out at
    0.255.  Pairs are tried at every step: the pair is kept at the first step, because it
    beats each of its members alone under both held-out schemes (whether or not a single is
    admissible: under the Bonferroni rule of that day none was, under the calibrated test the
    best single is, and the pair must then beat it)."""
    monkeypatch.setenv("FLUME_REPLAY_SEED", "897826")
    seed, planted, data = _planted_choice(tmp_path, "clump_resolution 24", shape="clumps",
                                          shape_shift=-0.6, columns=(("spheres_per_clump", 24),))
    sel = joint.forward_selection(data, ["sensor_window", "sensor_capacity", "clump_resolution"],
                                  seed=seed, shape="clumps")
    pair = sel["steps"][0]
    assert pair["pair"] and pair["kept"]
    assert set(pair["added_causes"]) == {"sensor_window", "clump_resolution"}
    singles = {o["cause"]: o for o in pair["others"] if " + " not in o["cause"]}
    assert all(p < joint.ALPHA for p in pair["p_family_by_scheme"].values())
    assert min(pair["gain_over_single_ci_low"].values()) > 0
    assert pair["heldout_log_rmse"] < min(o["heldout_log_rmse"] for o in singles.values())
    assert {s["cause"] for s in sel["selected"]} == {"sensor_window", "clump_resolution"}
    _assert_kept_causes_are_told_from_their_baseline(data, sel)


def test_a_cause_that_gains_under_one_held_out_scheme_only_is_not_kept(tmp_path):
    """A pad window planted in the 30 deg cells only (the other angles measured at the
    baseline): fitted on one cluster it predicts the other (both have 30 deg cells), so held
    out by cluster it gains; fitted on two angles it does not predict the third.  A cause is
    kept only if it gains under both schemes, so the window is not kept, and what is kept (on
    most draws nothing) gained under both."""
    seed = fresh_seed()
    rng = np.random.default_rng(seed)
    window = math.exp(random.Random(seed).uniform(math.log(0.08), math.log(0.2)))
    print(f"replay: seed {seed}, window {window} in the 30 deg cells only")
    cells = _cells()
    t = _truth(rng, len(cells))
    feats, _ = _tables(t, cells, {}, rng)
    path = tmp_path / "measured.csv"
    _write_measured([_log_peak(t, i, window if cells.loc[i, "angle_deg"] == 30.0 else 0.01,
                               0.0, 345.0) for i in range(len(cells))], rng, path)
    mc, s2, _ = measured_cells(path)
    data = joint.build(mc, feats, s2_lab=s2)
    assert set(joint.fold_schemes(data)) == {"cluster", "angle_deg"}
    sel = joint.forward_selection(data, ["sensor_window", "sensor_capacity"], seed=seed)
    step = sel["steps"][0]
    window_row = next(o for o in step["others"] if o["cause"] == "sensor_window")
    base = sel["path"][0]["heldout_by_scheme"]
    assert base["cluster"] - window_row["heldout_by_scheme"]["cluster"] > 0, window_row
    # what holds it back is the angle scheme: its gain is within the current model's scatter
    # or does not hold with the cells resampled
    assert (window_row["p_family_by_scheme"]["angle_deg"] >= joint.ALPHA
            or window_row["gain_low_one_sided"]["angle_deg"] <= 0), window_row
    assert not window_row["admissible"]
    assert "sensor_window" not in [s["cause"] for s in sel["selected"]], sel["steps"]
    # The capacity is no part of the truth, but where the 30 deg cells happen to be the
    # strongest a low capacity clips them as the window lowers them, and then it can gain
    # under both schemes (seed 56841: 36 kPa, gains 0.273 by cluster and 0.114 by angle,
    # bounds +0.101 and +0.026; 0 of 30 other draws).  Whatever is kept must have passed
    # both schemes.
    for st in sel["steps"]:
        if st["kept"]:
            assert all(p < joint.ALPHA for p in st["p_family_by_scheme"].values()), st
            assert all(lo > 0 for lo in st["gain_low_one_sided"].values()), st


def test_a_cause_s_power_is_its_largest_effect_on_the_cells_in_standard_errors(tmp_path):
    """Before any fit the criticism states what each candidate can move: its largest RMS
    effect on the cells over its searched values, in SE of a measured cell mean, with a run
    cause's packing scatter (its own runs against the baseline's) reported and taken off."""
    from liggghts_flume.diagnosis.power import MIN_VISIBLE_SE, cause_power, unseen

    rng = np.random.default_rng(5)
    cells = _cells()
    t = _truth(rng, len(cells))
    feats, meas = _tables(t, cells, {}, rng)
    # a run cause with no effect at all: seed 1's sphere runs again, rolling friction 0.5
    same = feats[(feats["shape"] == "spheres") & (feats["seed"] == 1)].assign(
        run_key=lambda f: f["run_key"] + "-rf", rolling_friction=0.5)
    feats = pd.concat([feats, same], ignore_index=True)
    path = tmp_path / "measured.csv"
    meas.to_csv(path, index=False)
    mc, s2, _ = measured_cells(path)
    data = joint.build(mc, feats, s2_lab=s2)
    se = np.sqrt(s2 / mc["n_tests"].to_numpy(float))

    # the shape, from the features table directly: clumps minus spheres, baseline pad
    b = feats[(feats["frame"] == "integrate") & np.isclose(feats["window_s"], F.BASE_WINDOW_S)
              & (feats["response_time_s"] == 0)
              & np.isclose(feats["wall_capacity_kpa"], F.BASE_CAPACITY_KPA)
              & ~feats["run_key"].str.endswith("-rf")]
    m = b.assign(logF=np.log(b["peak_N"])).groupby(["shape", *joint.KEY])["logF"].mean()
    key = pd.MultiIndex.from_frame(mc[joint.KEY])
    d = m["clumps"].reindex(key).to_numpy() - m["spheres"].reindex(key).to_numpy()
    shape = cause_power(data, "shape")
    assert shape["at"] == "clumps"
    assert shape["effect_se"] == pytest.approx(float(np.sqrt(np.mean((d / se) ** 2))))
    floor = float(np.sqrt(np.mean(data.s2_seed * (1 / 3 + 1 / 3) / se ** 2)))
    assert shape["noise_floor_se"] == pytest.approx(floor) and floor > 0
    assert shape["effect_above_noise_se"] == pytest.approx(
        math.sqrt(shape["effect_se"] ** 2 - floor ** 2))

    # a pad cause re-reads the same runs: no floor; the longest window moves the most
    window = cause_power(data, "sensor_window")
    assert window["noise_floor_se"] == 0.0 and window["visible"]
    assert window["at"] == pytest.approx(max(F.SENSOR_WINDOWS_S))

    # a run cause that moves nothing: what it shows is one packing against the mean of
    # three, inside its floor
    rolling = cause_power(data, "rolling_friction")
    one = b[(b["shape"] == "spheres") & (b["seed"] == 1)]
    d1 = (one.assign(logF=np.log(one["peak_N"])).groupby(joint.KEY)["logF"].mean()
          .reindex(key).to_numpy() - m["spheres"].reindex(key).to_numpy())
    assert rolling["at"] == 0.5
    assert rolling["effect_se"] == pytest.approx(float(np.sqrt(np.mean((d1 / se) ** 2))))
    assert not rolling["visible"]
    assert rolling["noise_floor_se"] == pytest.approx(
        float(np.sqrt(np.mean(data.s2_seed * (1 + 1 / 3) / se ** 2))))
    assert MIN_VISIBLE_SE == 2.0
    assert unseen({"shape": shape, "sensor_window": window, "rolling_friction": rolling})[-1] \
        == "rolling_friction"


def _evaluated(data, causes):
    """What ``forward_selection`` holds of a model: the model, its grid and its predictions."""
    m = joint.Model(tuple(causes))
    pts = m.points(data)
    return {"model": m, "pts": pts, "pred": m.predict(data, pts)}


def test_a_cause_only_one_cell_locates_is_not_located_without_it(tmp_path):
    """``located_without_one_cell`` on a cause that can move one cell only (every other cell
    has 8 in log of headroom, beyond the grid's 3 kPa) and measured cells at the baseline but
    that cell, saturated: located with every cell, not without that one (named), so the
    capacity is not kept.  A window planted in every cell stays located with any one cell
    left out, and is kept."""
    seed = fresh_seed()
    rng = np.random.default_rng(seed)
    cells = _cells()
    t = _truth(rng, len(cells))
    t["headroom"][:] = 8.0
    k = int(rng.integers(len(cells)))
    t["headroom"][k] = 0.3
    print(f"replay: seed {seed}, the capacity moves cell {k} only")
    feats, _ = _tables(t, cells, {}, rng)
    path = tmp_path / "measured.csv"
    _write_measured([_log_peak(t, i, F.BASE_WINDOW_S, 0.0, 15.0) for i in range(len(cells))],
                    rng, path)
    mc, s2, _ = measured_cells(path)
    data = joint.build(mc, feats, s2_lab=s2)
    cap = _evaluated(data, ["sensor_capacity"])
    base = joint.baseline_x(data, "sensor_capacity")
    assert joint.located(joint.fit(data, cap["model"], pts=cap["pts"], pred=cap["pred"]),
                         "sensor_capacity", base)
    w = joint.located_without_one_cell(data, cap, ("sensor_capacity",), "spheres", joint.CHI2_95)
    # the truth's cell k is row k of _cells(); data.cells are sorted by key
    cell = " ".join(str(cells.iloc[k][c]) for c in joint.KEY)
    assert not w["located"] and w["cell"] == cell and w["margin"] < 0, (w, cell)
    sel = joint.forward_selection(data, ["sensor_capacity", "sensor_window"], seed=seed)
    assert sel["selected"] == [], sel["steps"]

    _write_measured([_log_peak(t, i, 0.05, 0.0, 345.0) for i in range(len(cells))], rng, path)
    mc, s2, _ = measured_cells(path)
    data = joint.build(mc, feats, s2_lab=s2)
    w = joint.located_without_one_cell(data, _evaluated(data, ["sensor_window"]),
                                       ("sensor_window",), "spheres", joint.CHI2_95)
    assert w["located"] and w["margin"] > 0, w
    sel = joint.forward_selection(data, ["sensor_capacity", "sensor_window"], seed=seed)
    assert [s["cause"] for s in sel["selected"]] == ["sensor_window"], sel["steps"]
    assert sel["steps"][0]["without_one_cell"]["located"]


REPLAY_24632 = Path(__file__).parent / "data" / "criticism-seed24632"


def test_a_cause_carried_by_one_cell_is_not_kept(tmp_path):
    """The CI failure of 2026-12-24 (tests/test_criticism_hidden.py, seed 24632), from its
    LIGGGHTS features (the small scenario's 18 baseline runs) and synthetic cells (a 19 Hz
    scan planted, 2.39 SE): the scan rate is kept; after it the pad's capacity passed every
    test then asked (p 0.012 / 0.002, cell-resampled bounds +0.010 / +0.040) on one cell: the
    60 deg wall at the toe, 2.45 SE above the scan's fit, which only a higher capacity moves,
    and its refit let the scan fit the other cells better.  Without that cell the data do
    not tell the capacity from its baseline, so it is not kept and the selection stops at
    the scan."""
    from liggghts_flume.diagnosis.round2 import criticize

    feats = pd.read_csv(REPLAY_24632 / "features.csv.gz")
    rep = criticize(feats, tmp_path / "report", measured_path=REPLAY_24632 / "measured.csv",
                    fold_by="offset_m", figures=False,
                    candidates=["sensor_window", "sensor_scan_rate", "sensor_response_time",
                                "sensor_capacity"])
    assert [s["cause"] for s in rep["selected"]] == ["sensor_scan_rate"], rep["steps"]
    cap = next(o for o in rep["steps"][1]["others"] if o["cause"] == "sensor_capacity")
    assert not cap["admissible"]
    # what holds it back is the cell left out, not the tests before it
    assert cap["located"], cap
    assert all(p < joint.ALPHA for p in cap["p_family_by_scheme"].values()), cap
    assert all(v > 0 for v in cap["gain_low_one_sided"].values()), cap
    w = cap["without_one_cell"]
    assert not w["located"] and w["cell"] == "C1 60.0 0.0 wall", w
