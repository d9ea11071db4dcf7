"""Calibration: the drop test against Eq. 19, the heap test's friction effect, the calibrated
file used by flume runs, the sweep machinery and bad input."""

import dataclasses
import math
import shutil
from pathlib import Path

import numpy as np
import pytest

from liggghts_flume import calibrated
from liggghts_flume import calibration as cal
from liggghts_flume.cli import main
from liggghts_flume.contact import ContactModel, cor_from_damping_ratio, damping_ratio_from_cor
from liggghts_flume.errors import FlumeInputError, ReadError
from liggghts_flume.experiments.drop import DropTest, rebound, run_drop
from liggghts_flume.experiments.flume import write_flume_inputs
from liggghts_flume.experiments.heap import HeapTest, run_heap
from liggghts_flume.runstore import RunStore
from liggghts_flume.scenario import Scenario

from .flume_cases import reduced_scenario

needs_liggghts = [pytest.mark.liggghts,
                  pytest.mark.skipif(shutil.which("liggghts") is None,
                                     reason="LIGGGHTS not installed (make system-deps)")]


# --- with the solver ----------------------------------------------------------------------

@pytest.fixture(scope="module")
def store(tmp_path_factory):
    return RunStore(tmp_path_factory.mktemp("calibration-runs"))


@pytest.mark.liggghts
def test_eq19_against_a_sphere_drop_without_no_tension(store):
    """limitForce off (M_d 0): the 12 C1 sphere sizes rebound at Eq. 19 of the damping ratio.

    At a fine time step (120 steps a contact; at the flume's 30 the mean is ~2 % low: the
    tensile end of the contact is resolved to a step, which the calibration absorbs since it
    drops at the flume's time step)."""
    beta = damping_ratio_from_cor(0.30)
    test = DropTest(shape="spheres", damping_ratio=beta, no_tension=False, n_orientations=1,
                    base_contact=ContactModel(timestep_safety=120.0))
    r = run_drop(test, store=store).manifest["rebound"]
    assert r["n_drops"] == 12 and r["rebounded_fraction"] == 1.0
    assert r["cor_mean"] == pytest.approx(cor_from_damping_ratio(beta), rel=0.02)
    # both forms of Eq. 20 (heights, velocities) agree for a sphere
    assert r["cor_velocity_mean"] == pytest.approx(r["cor_mean"], rel=0.005)
    assert r["h_impact_mean_m"] == pytest.approx(1.0, abs=0.02)          # H = 1.0 m


@pytest.mark.liggghts
def test_a_drop_that_loses_a_stone_is_retried_at_the_flumes_finer_step(store, monkeypatch):
    """The calibration's drop sweep takes the flume's one lost-stone retry: LIGGGHTS'
    failure is stood in for at the default step (the real one, 24-sphere clumps at damping
    0.685, takes a 120-clump drop); the retry at 30 steps a contact is a real drop, and its
    row says the step it ran at."""
    from liggghts_flume.calibration import pool
    from liggghts_flume.errors import StonesLost
    from liggghts_flume.experiments.retry import RETRY_TIMESTEP_SAFETY

    real, calls = pool.run_drop, []

    def losing_at_the_default_step(test, **kw):
        calls.append(test.base_contact.timestep_safety)
        if test.base_contact.timestep_safety < RETRY_TIMESTEP_SAFETY:
            raise StonesLost("LIGGGHTS failed (exit code 1)", None,
                             "ERROR: Lost atoms: original 12 current 11")
        return real(test, **kw)

    monkeypatch.setattr(pool, "run_drop", losing_at_the_default_step)
    test = DropTest(shape="spheres", damping_ratio=0.3, n_orientations=1)
    row = pool.drop_point((test, store.root))
    assert calls == [10.0, RETRY_TIMESTEP_SAFETY]
    assert row["timestep_safety"] == RETRY_TIMESTEP_SAFETY and row["n_drops"] == 12
    assert 0.0 < row["cor"] < 1.0
    calls.clear()                      # a retry that loses a stone too is the sweep's error

    def always_losing(test, **kw):
        calls.append(test.base_contact.timestep_safety)
        raise StonesLost("LIGGGHTS failed (exit code 1)", None, "ERROR: Lost atoms")

    monkeypatch.setattr(pool, "run_drop", always_losing)
    with pytest.raises(StonesLost):
        pool.drop_point((test.replace(damping_ratio=0.31), store.root))
    assert calls == [10.0, RETRY_TIMESTEP_SAFETY]


@pytest.mark.liggghts
def test_no_tension_raises_the_sphere_rebound_above_its_input(store):
    beta = damping_ratio_from_cor(0.30)
    test = DropTest(shape="spheres", damping_ratio=beta, no_tension=True, n_orientations=1,
                    base_contact=ContactModel(timestep_safety=120.0))
    r = run_drop(test, store=store).manifest["rebound"]
    assert 0.37 < r["cor_mean"] < 0.43          # LIGGGHTS-NOTES: input 0.30 -> 0.40


@pytest.mark.liggghts
def test_a_small_heap_is_steeper_at_higher_friction(store):
    """40 spheres with rolling friction (without it spheres spread in one layer), a 0.3 m high
    hopper and a coarse time step: a few seconds a heap."""
    angles = {}
    for mu in (0.1, 0.8):
        test = HeapTest(shape="spheres", friction=mu, rolling_friction=0.3, n_stones=40,
                        hopper_height_m=0.3, fill_time_s=0.4, min_time_s=0.6, max_time_s=1.2,
                        base_contact=ContactModel(timestep_safety=10.0))
        rec = run_heap(test, store=store)
        assert rec.manifest["n_spheres_final"] == rec.manifest["n_spheres_inserted"] == 40
        moved = rec.manifest["moved_wall_reference_points"]
        assert moved["wall_x1"][0] > 1.0 and moved["wall_y1"][1] > 1.0   # the walls went away
        angles[mu] = rec.manifest["repose"]["angle_deg"]
    assert angles[0.8] > angles[0.1] + 10.0


# --- the calibrated file and the flume's default ------------------------------------------

CALIBRATED = """
[clumps.drop]
restitution = 0.123456
damping_ratio = 0.5
no_tension = true
simulated_cor = 0.3
[clumps.heap]
friction = 0.654321
rolling_friction = 0.0
simulated_repose_deg = 26.2
[spheres.drop]
restitution = 0.2
damping_ratio = 0.45
no_tension = true
[spheres.heap]
friction = 0.38
rolling_friction = 0.0765
"""


@pytest.fixture
def calibrated_file(tmp_path, monkeypatch):
    path = tmp_path / "calibrated.toml"
    path.write_text(CALIBRATED)
    monkeypatch.setattr(calibrated, "CALIBRATED_PATH", path)
    return path


def test_the_calibrated_file_is_read_and_used_by_a_flume_run(calibrated_file, tmp_path):
    scenario = reduced_scenario()
    assert scenario.shape == "clumps"
    c = scenario.contact_model
    assert c.restitution_input == 0.123456 and c.friction == 0.654321 and c.no_tension
    assert c.damping_ratio == pytest.approx(damping_ratio_from_cor(0.123456))
    assert c.source.startswith("inputs/calibrated.toml [clumps]")
    assert scenario.to_params()["contact"]["restitution"] == 0.123456      # in the run's hash
    write_flume_inputs(scenario, tmp_path / "run")
    deck = (tmp_path / "run" / "in.liggghts").read_text()
    assert "coefficientRestitution peratomtypepair 9 " + " ".join(["0.123456"] * 81) in deck
    assert "coefficientFriction peratomtypepair 9 " + " ".join(["0.654321"] * 81) in deck
    assert "limitForce on" in deck


def test_spheres_get_their_own_calibration_and_an_explicit_contact_wins(calibrated_file,
                                                                         tmp_path):
    clumps = Scenario()
    spheres = clumps.replace(shape="spheres")
    assert spheres.contact_model.rolling_friction == 0.0765 and spheres.contact_model.restitution == 0.2
    via_dataclasses = dataclasses.replace(clumps, shape="spheres")
    assert via_dataclasses.contact_model == spheres.contact_model
    write_flume_inputs(reduced_scenario(shape="spheres"), tmp_path / "run")
    deck = (tmp_path / "run" / "in.liggghts").read_text()
    assert "coefficientRollingFriction peratomtypepair 9 0.0765" in deck
    assert "rolling_friction epsd2" in deck
    own = Scenario(contact=ContactModel(friction=0.5, restitution=0.25))
    assert own.contact_model.friction == 0.5 and own.contact_model.source == "Table 6 (uncalibrated)"
    assert own.to_params() != clumps.to_params()


def test_without_the_file_a_flume_run_is_an_error_and_table_6_a_choice(tmp_path, monkeypatch):
    # issue 13: an absent calibration no longer falls back to Table 6 silently
    monkeypatch.setattr(calibrated, "CALIBRATED_PATH", tmp_path / "absent.toml")
    with pytest.raises(FlumeInputError, match=r"absent.toml: no calibration of clumps"):
        Scenario(stone_shape="rounded-v1").contact_model      # the clumps of calibrated.toml
    table6 = Scenario(contact=ContactModel())
    assert table6.contact == ContactModel()
    assert table6.replace(shape="spheres").contact == ContactModel()   # a choice, kept


def test_a_malformed_calibrated_file_is_a_clear_error(tmp_path, monkeypatch):
    path = tmp_path / "calibrated.toml"
    path.write_text("[clumps.drop]\nrestitution = 0.3\n")
    monkeypatch.setattr(calibrated, "CALIBRATED_PATH", path)
    with pytest.raises(ReadError, match="damping_ratio"):
        Scenario(stone_shape="rounded-v1").contact_model


def test_the_heap_test_takes_only_the_drop_damping(calibrated_file):
    heap = HeapTest(shape="clumps", friction=0.3, stone_shape="rounded-v1")
    assert heap.base_contact.restitution == 0.123456
    assert heap.base_contact.friction == ContactModel().friction      # not the heap's own
    assert heap.contact.friction == 0.3


def test_the_committed_calibration_is_what_flume_runs_use():
    data = calibrated.read_calibrated()
    faceted = calibrated.read_calibrated(calibrated.data_path("calibrated-faceted-v1.toml"))
    # the files are committed: both sections exist; the default clumps (faceted-v1) read
    # theirs, the rounded-v1 clumps and the spheres inputs/calibrated.toml
    for shape, stones, d in (("clumps", "faceted-v1", faceted), ("clumps", "rounded-v1", data),
                             ("spheres", "faceted-v1", data)):
        assert {"drop", "heap"} <= set(d.get(shape, {})), shape
        c = Scenario(shape=shape, stone_shape=stones).contact_model
        assert c.restitution == d[shape]["drop"]["restitution"]
        assert c.friction == d[shape]["heap"]["friction"]
        assert c.rolling_friction == d[shape]["heap"]["rolling_friction"]


def test_write_and_read_round_trip(tmp_path):
    path = tmp_path / "c.toml"
    calibrated.write_calibrated({"clumps": {"drop": {"restitution": np.float64(0.3), "damping_ratio": 0.36,
                                              "no_tension": True, "skipped": math.nan}}}, path)
    assert path.read_text().startswith("# Calibrated contact parameters")
    data = calibrated.read_calibrated(path)
    assert data["clumps"]["drop"]["restitution"] == 0.3 and "skipped" not in data["clumps"]["drop"]
    assert calibrated.calibrated_contact("clumps", path).restitution == 0.3


# --- the measurement and the sweep machinery, without the solver ---------------------------

def test_rebound_of_an_exact_bouncing_trajectory():
    g, e, dt = 9.81, 0.3, 2e-4
    z_c, v0 = 0.025, 4.43
    t_hit = (0.03 - z_c) / v0                 # falls 5 mm, then bounces instantly with e
    t = np.arange(0, 0.2, dt)
    z = np.where(t < t_hit, 0.03 - v0 * t - 0.5 * g * t ** 2, 0.0)
    vz = np.where(t < t_hit, -v0 - g * t, 0.0)
    v_hit = v0 + g * t_hit
    after = t >= t_hit
    ta = t[after] - t_hit
    z[after] = z_c + e * v_hit * ta - 0.5 * g * ta ** 2
    vz[after] = e * v_hit - g * ta
    r = rebound(t, z, vz, z_c)
    assert r["v_impact_m_s"] == pytest.approx(math.sqrt(v0 ** 2 + 2 * g * 0.005), rel=1e-3)
    assert r["cor"] == pytest.approx(e, rel=2e-3)
    assert r["cor_velocity"] == pytest.approx(e, rel=2e-3)


def test_monotone_fit_and_crossing():
    assert list(cal.monotone([3, 1, 2, 5, 4])) == [2, 2, 2, 4.5, 4.5]
    assert cal.crossing([0, 0.2, 0.4], [1.0, 0.5, 0.1], 0.3, increasing=False) == \
        pytest.approx(0.3)
    assert math.isnan(cal.crossing([0, 1], [10, 12], 26.2, increasing=True))


def test_the_pool_keeps_the_order():
    assert cal.run_parallel(math.sqrt, [1.0, 4.0, 9.0], workers=2, desc="test") == [1, 2, 3]


@pytest.mark.parametrize("make,name", [
    (lambda: DropTest(damping_ratio=-0.1), "damping_ratio"),
    (lambda: DropTest(damping_ratio=0.75), "damping_ratio"),     # input COR < 0.05: LIGGGHTS
    (lambda: DropTest(drop_height_m=0.0), "drop_height_m"),
    (lambda: DropTest(drop_height_m=-1.0), "drop_height_m"),
    (lambda: DropTest(n_orientations=0), "n_orientations"),
    (lambda: HeapTest(friction=0.0), "friction"),
    (lambda: HeapTest(friction=-0.2), "friction"),
    (lambda: HeapTest(rolling_friction=-0.1), "rolling_friction"),
    (lambda: cal.HeapPlan(frictions=(0.3, 0.0)), "frictions"),
])
def test_bad_input_names_the_parameter(make, name):
    with pytest.raises(FlumeInputError) as err:
        make()
    assert err.value.parameter == name


def test_calibrate_has_help_and_refuses_an_unknown_test(capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["calibrate", "--help"])
    assert exit_.value.code == 0
    assert "drop" in capsys.readouterr().out
    with pytest.raises(SystemExit):
        main(["calibrate", "wall"])


def test_the_default_contact_is_chosen_in_one_function_not_on_construction(calibrated_file,
                                                                          monkeypatch):
    from liggghts_flume import scenario as scenario_mod

    calls = []
    real = scenario_mod.default_contact
    monkeypatch.setattr(scenario_mod, "default_contact",
                        lambda shape, path=None, **kw: calls.append(shape) or real(shape, path,
                                                                                    **kw))
    s = Scenario(shape="spheres")
    assert s.contact is None and calls == []                 # construction reads no file
    assert s.contact_model.rolling_friction == 0.0765 and calls == ["spheres"]
    assert s.to_params()["contact"]["rolling_friction"] == 0.0765
    # a contact that is the old shape's default follows the shape; another one stays
    written_out = Scenario(contact=real("clumps"))
    assert written_out.replace(shape="spheres").contact_model == real("spheres")
    own = Scenario(contact=ContactModel(friction=0.5))
    assert own.replace(shape="spheres").contact_model.friction == 0.5


@pytest.mark.liggghts
@pytest.mark.slow
def test_a_heap_calibration_end_to_end_writes_its_section(tmp_path, store):
    """``calibrate_heap`` on a tiny plan (spheres, 20 stones, two frictions and one rolling
    friction, one check heap, no refinement): the [spheres.heap] section of its file holds the
    value it chose, the check's heaps and the drop COR at that friction; the table and the
    figures are written."""
    import tomllib

    from liggghts_flume.calibration.plans import HeapPlan
    from liggghts_flume.paths import data_path

    path = tmp_path / "calibrated.toml"
    shutil.copy(data_path("calibrated.toml"), path)
    plan = HeapPlan(frictions=(0.2, 0.8), seeds=(1,), sphere_seeds=(1,), rolling_frictions=(0.3,),
                    verify_seeds=(2,), shapes=("spheres",), n_stones=20, max_refinements=0)
    res = cal.calibrate_heap(plan, store_root=str(store.root), out_dir=tmp_path / "out",
                             path=path)
    sec = tomllib.loads(path.read_text())["spheres"]["heap"]
    written = {k: v for k, v in res["shapes"]["spheres"].items()
               if v is not None and not (isinstance(v, float) and math.isnan(v))}
    assert sec == written
    assert sec["calibrated"] in ("friction", "rolling_friction")
    assert sec["seeds"] == [2] and sec["simulated_repose_n"] == 1
    assert len(sec["sweep"]) >= 1 and sec["sweep_columns"][0] == sec["calibrated"]
    assert 0.0 < sec["simulated_cor_at_this_friction"] < 1.0
    assert res["runs"] == 4 and (tmp_path / "out" / "heap_sweep.csv").exists()
    assert all(Path(f).exists() for f in res["figures"])
