"""A user's own diagnosis scenario (``flume diagnose --scenario FILE``): a scenario file's
sections for the baseline case and a [diagnosis] table; bad files are refused by name."""

import pytest

from liggghts_flume import cli
from liggghts_flume.diagnosis.scenarios import get_scenario, load_diagnosis_file
from liggghts_flume.errors import FlumeInputError
from liggghts_flume.paths import data_path

# the small scenario written as a file (shipped as an example): it must plan the same runs
SMALL = data_path("diagnosis/small.toml").read_text()


def test_a_file_that_describes_the_small_scenario_plans_the_same_runs(tmp_path):
    path = tmp_path / "mine.toml"
    path.write_text(SMALL)
    mine, small = get_scenario(str(path)), get_scenario("small")
    assert mine.name == "mine" and mine.fold_by == small.fold_by
    assert mine.configurations == small.configurations and mine.seeds == small.seeds
    assert mine.sensors == small.sensors
    for cfg in small.configurations:
        for seed in small.seeds:
            assert mine.scenario(*cfg, seed).to_params() == small.scenario(*cfg, seed).to_params()


def test_grid_points_of_a_run_cause_are_read_and_checked(tmp_path):
    path = tmp_path / "g.toml"
    path.write_text(SMALL.replace("# [diagnosis.grid_points]", "[diagnosis.grid_points]")
                    .replace("# rolling_friction", "rolling_friction"))
    sc = load_diagnosis_file(path)
    assert sc.grid_points == {"rolling_friction": (0.3, 0.5)}


@pytest.mark.parametrize("change, match", [
    (lambda t: t.replace("\n[diagnosis]\n", "\n[diagnosys]\n"), r"section.*diagnosys"),
    (lambda t: t.split("\n[diagnosis]\n")[0], r"\[diagnosis\].*configurations"),
    (lambda t: t.replace('fold_by = "offset_m"', 'fold_by = "colour"'), r"fold_by.*colour"),
    (lambda t: t.replace('fold_by = "offset_m"', 'fold_by = "cluster"'),
     r"fold_by.*differ between configurations"),
    (lambda t: t.replace("seeds = [1, 2, 3]", "seeds = [1, 1]"), r"seeds.*distinct"),
    (lambda t: t.replace('["C1", 30, 0.0],', '["C1", 30],'), r"configurations.*cluster"),
    (lambda t: t.replace('["C1", 30, 0.0],', '["C1", 95, 0.0],'),
     r"configuration \['C1', 95.0, 0.0\].*slope_angle_deg"),
    (lambda t: t + "[diagnosis.grid_points]\nsensor_window = [0.02]\n",
     r"grid_points.*sensor_window.*a run cause"),
    (lambda t: t + "[diagnosis.grid_points]\nrolling_friction = [9.0]\n",
     r"grid_points.*rolling_friction.*9"),
    (lambda t: t + "[diagnosis.grid_points]\nno_such = [1.0]\n", r"grid_points.*no_such"),
    (lambda t: t.replace("\n[diagnosis]\n", "\n[diagnosis]\nworkers = 2\n"),
     r"\[diagnosis\] key.*workers"),
])
def test_a_bad_diagnosis_file_is_refused_naming_the_file_and_the_key(tmp_path, change, match):
    path = tmp_path / "bad.toml"
    path.write_text(change(SMALL))
    with pytest.raises(FlumeInputError, match=match) as err:
        load_diagnosis_file(path)
    assert str(path) in str(err.value)


def test_the_cli_refuses_a_bad_diagnosis_file_before_any_run(tmp_path, capsys):
    path = tmp_path / "bad.toml"
    path.write_text(SMALL.replace('fold_by = "offset_m"', 'fold_by = "colour"'))
    code = cli.main(["synthesize", "--scenario", str(path), "--out", str(tmp_path / "m.csv"),
                     "--store", str(tmp_path / "store")])
    assert code == 2
    assert "fold_by" in capsys.readouterr().err
    assert not (tmp_path / "store").exists() or not any((tmp_path / "store").iterdir())


def test_a_diagnosis_scenario_criticises_the_calibrated_baseline(tmp_path):
    """A run's default model (the shape's best validated) is not the criticism's baseline: a
    diagnosis file that names no model runs the calibrated contact it criticises."""
    from liggghts_flume.models import default_model
    from liggghts_flume.scenario import Scenario

    calibrated = {s: Scenario(shape=s).contact_model for s in ("spheres", "clumps")}
    for shape in ("spheres", "clumps"):
        path = tmp_path / f"{shape}.toml"
        path.write_text(SMALL.replace('shape = "spheres"', f'shape = "{shape}"'))
        run = get_scenario(str(path)).scenario("C1", 30, 0.25, 1)
        assert default_model(shape).changes_runs          # the default would change the runs
        assert run.contact_model == calibrated[shape]
