"""Scenario files and sweep files: validation, defaults, round trips (no LIGGGHTS)."""

import json
import math
from pathlib import Path

import pytest

from liggghts_flume.cli import main
from liggghts_flume.design_formulas import hydrodynamic_force_N, hydrodynamic_force_from_flux_N
from liggghts_flume.errors import FlumeInputError
from liggghts_flume.experiments.flume import run_key, stones_for
from liggghts_flume.models import PadSettings, default_model, load_model
from liggghts_flume.recalibrated_scenarios import apply_model
from liggghts_flume.rocks import gradation_coefficients
from liggghts_flume.rocks.spec import ClusterSpec
from liggghts_flume.runstore import params_hash
from liggghts_flume.scenario import Scenario
from liggghts_flume.scenario_file import (canonical_toml, default_file_text, load_scenario_file)
from liggghts_flume.sweep.plan import load_sweep
from postproc.design_chart import REPORT, validation_band


def key(scenario) -> str:
    return params_hash(run_key(scenario))


def write(tmp_path, text, name="case.toml") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def test_the_init_file_is_the_default_scenario(tmp_path, capsys):
    path = tmp_path / "case.toml"
    assert main(["init", str(path)]) == 0
    assert "flume run" in capsys.readouterr().out
    sf = load_scenario_file(path)
    # the paper's default case under the clumps' default model (the best validated one)
    default = default_model("clumps")
    assert sf.model == default and default.name != "baseline"
    assert key(sf.scenario) == key(apply_model(default, Scenario()))
    assert sf.pad == default.pad
    # an empty file too: every key is optional
    assert key(load_scenario_file(write(tmp_path, "", "empty.toml")).scenario) == key(
        apply_model(default, Scenario()))
    # model = "baseline" is the calibrated baseline, the Scenario's own contact
    base = load_scenario_file(write(tmp_path, '[contact]\nmodel = "baseline"\n', "b.toml"))
    assert key(base.scenario) == key(Scenario()) and base.model.name == "baseline"
    # a file with a contact of its own keeps it: the default is not laid over it
    own = load_scenario_file(write(tmp_path, '[contact]\nfriction = 0.5\n', "own.toml"))
    assert own.model.name == "baseline" and own.scenario.contact_model.friction == 0.5
    # and init refuses to overwrite
    assert main(["init", str(path)]) == 2


def test_the_canonical_file_of_the_default_clumps_gives_back_the_same_run(tmp_path):
    """The rounded-v1 stones have no vertex count; their canonical table leaves it out and
    reads back as the same stones (it once read back as 12 vertices and was refused)."""
    sf = load_scenario_file(write(tmp_path, default_file_text()))
    assert sf.scenario.shape == "clumps"
    again = load_scenario_file(write(tmp_path, canonical_toml(sf), "again.toml"))
    assert again.scenario.stone_shape_spec == sf.scenario.stone_shape_spec
    assert key(again.scenario) == key(sf.scenario) == key(apply_model(default_model("clumps"),
                                                                      Scenario()))
    assert again.model == sf.model          # the canonical file names the model it ran under


def test_canonical_file_gives_back_the_same_run(tmp_path):
    text = default_file_text().replace('table1 = "C1"', 'table1 = "C1"\nname = "mine"\n'
                                       'n_stones = 40\nmass_kg = 6.0') \
        .replace('shape = "clumps"', 'shape = "spheres"') \
        .replace('model = "default"', 'model = "extended-v2"\nfriction = 0.5')
    sf = load_scenario_file(write(tmp_path, text))
    spec = sf.scenario.cluster
    assert isinstance(spec, ClusterSpec) and spec.n_stones == 40 and spec.mass_kg == 6.0
    assert sf.scenario.contact.friction == 0.5
    assert sf.pad == load_model("extended-v2").pad
    again = load_scenario_file(write(tmp_path, canonical_toml(sf), "again.toml"))
    assert key(again.scenario) == key(sf.scenario) != key(Scenario())
    assert again.pad == sf.pad


def test_integer_and_float_spellings_name_the_same_run(tmp_path):
    a = load_scenario_file(write(tmp_path, "[flume]\nslope_angle_deg = 30\n[control]\n"
                                 "max_time_s = 2\n", "a.toml"))
    b = load_scenario_file(write(tmp_path, "[flume]\nslope_angle_deg = 30.0\n[control]\n"
                                 "max_time_s = 2.0\n", "b.toml"))
    assert key(a.scenario) == key(b.scenario)


def test_stones_from_a_csv_are_the_cluster(tmp_path):
    d = [0.04, 0.05, 0.05, 0.06, 0.07, 0.08]
    (tmp_path / "stones.csv").write_text("d_eq_m\n" + "\n".join(map(str, d)) + "\n")
    sf = load_scenario_file(write(tmp_path, '[cluster]\nname = "quarry"\nsizes_csv = '
                                  '"stones.csv"\n[stones]\nshape = "spheres"\n'))
    spec = sf.scenario.cluster
    assert spec.n_stones == 6
    assert math.isclose(spec.mass_kg, 2600 * math.pi / 6 * sum(x ** 3 for x in d))
    cluster, _ = stones_for(sf.scenario)
    assert sorted(cluster.stone_diameters_m) == d
    assert math.isclose(cluster.total_mass_kg, spec.mass_kg, rel_tol=1e-9)
    assert (spec.cu, spec.cc) == pytest.approx(gradation_coefficients(d))
    # the canonical file carries the sizes, not the path
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    again = load_scenario_file(write(elsewhere, canonical_toml(sf)))
    assert key(again.scenario) == key(sf.scenario)


BAD = [
    ("[flume]\nslope_angle_deg = 80\n",
     "[flume] slope_angle_deg=80.0 is not allowed: a number in [10, 75] deg"),
    ("[flume]\nslope_angle_deg = \"steep\"\n",
     "[flume] slope_angle_deg='steep' is not allowed: a number in [10, 75] deg"),
    ("[wall]\noffset_m = 2.0\n",
     "[wall] offset_m=2.0 is not allowed: a number in [0, 0.78] m"),
    ("[wall]\nwidth_m = 0.4\n",
     "[wall] width_m=0.4 is not allowed: the flume's width (0.6 m): the wall spans the flume "
     "(a narrower wall is not modelled)"),
    ("[bed]\nkind = \"bumpy\"\n",
     "[bed] kind='bumpy' is not allowed: one of 'perforated', 'smooth'"),
    ("[pads]\ncells = 100\n", "[pads] cells=100 is not allowed: an integer in [1, 64]"),
    ("[cluster]\ntable1 = \"C3\"\n",
     "[cluster] table1='C3' is not allowed: one of 'C1', 'C2'"),
    ("[cluster]\nname = \"mine\"\nmass_kg = -1\n",
     "[cluster] mass_kg=-1.0 is not allowed: a number > 0 kg"),
    ("[cluster]\nname = \"C2\"\nmass_kg = 9.0\n",
     "[cluster] name='C2' is not allowed: a name of your own (not C1/C2) for a cluster that "
     "differs from Table 1"),
    ("[cluster]\nseed = -1\n", "[cluster] seed=-1 is not allowed: an integer in [0, 2.14748e+09]"),
    ("[cluster]\nreduced_to = 0\n",
     "[cluster] reduced_to=0 is not allowed: an integer in [1, 53]"),
    ("[cluster]\nsizes_m = [0.05]\n",
     "[cluster] sizes_m=[0.05] is not allowed: at least 3 diameters, each a number in [0.001, 2] m"),
    ("[stones]\nshape = \"cubes\"\n",
     "[stones] shape='cubes' is not allowed: one of 'clumps', 'spheres'"),
    ("[contact]\nbase = \"pfc\"\n",
     "[contact] base='pfc' is not allowed: one of 'calibrated', 'table6'"),
    ("[contact]\nfriction = 20\n",
     "[contact] friction=20.0 is not allowed: a number in (0, 10]"),
    ("[sensor]\nframe = \"video\"\n",
     "[sensor] frame='video' is not allowed: one of 'integrate', 'scan'"),
    ("[control]\nmax_time_s = 100\n",
     "[control] max_time_s=100.0 is not allowed: a number in (0, 60] s"),
    ("[flumes]\n", "section='flumes' is not allowed: [flume], [bed], [release], [wall], [pads], "
     "[cluster], [stones], [contact], [sensor], [control]"),
    ("[wall]\ncolour = \"red\"\n",
     "[wall] key='colour' is not allowed: offset_m, height_m, thickness_m, width_m"),
]


@pytest.mark.parametrize("text,message", BAD)
def test_a_bad_field_names_file_key_value_and_what_is_allowed(tmp_path, text, message):
    path = write(tmp_path, text)
    with pytest.raises(FlumeInputError) as err:
        load_scenario_file(path)
    assert str(err.value).splitlines()[0] == f"{path}: {message}"


def test_a_model_that_does_not_exist_is_named(tmp_path):
    path = write(tmp_path, '[contact]\nmodel = "extended-v9"\n')
    with pytest.raises(FlumeInputError) as err:
        load_scenario_file(path)
    assert str(err.value).startswith(f"{path}: [contact] model='extended-v9' is not allowed: "
                                     "one of baseline, extended-v1")


def test_the_cli_reports_a_bad_file_with_exit_code_2(tmp_path, capsys):
    path = write(tmp_path, "[wall]\nheight_m = 3.0\n")
    assert main(["run", str(path)]) == 2
    assert (f"{path}: [wall] height_m=3.0 is not allowed: a number in [0.05, 1] m"
            in capsys.readouterr().err)
    assert main(["run", str(path), "--angle", "30"]) == 2
    assert "no scenario flags with a file" in capsys.readouterr().err


def test_a_sweep_makes_every_case_and_seed(tmp_path):
    write(tmp_path, "[flume]\nslope_angle_deg = 40\n[wall]\nheight_m = 1.0\n", "base.toml")
    sweep = write(tmp_path, 'base = "base.toml"\nseeds = [1, 4]\n[vary]\n'
                  '"wall.offset_m" = [0.0, 0.25, 0.5]\n"flume.slope_angle_deg" = [30, 45]\n',
                  "sweep.toml")
    plan = load_sweep(sweep)
    assert len(plan.cases) == 3 * 2 * 2
    keys = {key(c.scenario_file.scenario) for c in plan.cases}
    assert len(keys) == 12
    last = plan.cases[-1].scenario_file.scenario
    assert (last.flume.wall_offset_m, last.flume.slope_angle_deg, last.seed) == (0.5, 45.0, 4)
    assert last.flume.wall_height_m == 1.0
    zipped = write(tmp_path, 'base = "base.toml"\ncombine = "zip"\n[vary]\n'
                   '"wall.offset_m" = [0.0, 0.25]\n"flume.slope_angle_deg" = [30, 45]\n', "z.toml")
    assert [(c.values["wall.offset_m"], c.values["flume.slope_angle_deg"])
            for c in load_sweep(zipped).cases] == [(0.0, 30), (0.25, 45)]


@pytest.mark.parametrize("body,message", [
    ('[vary]\n"wall.colour" = [1]\n',
     "[vary] key='wall.colour' is not allowed: a scenario-file key \"section.key\", e.g. "
     "\"wall.offset_m\""),
    ('[vary]\n"cluster.seed" = [1, 2]\n',
     "[vary] key='cluster.seed' is not allowed: not the seed (use seeds = ...)"),
    ('combine = "zip"\n[vary]\n"wall.offset_m" = [0.0, 0.2]\n"flume.slope_angle_deg" = [30]\n',
     "combine='zip' is not allowed: lists of one length in [vary] (got wall.offset_m: 2, "
     "flume.slope_angle_deg: 1)"),
    ('seeds = 0\n', "seeds=0 is not allowed: an integer in [1, 1000]"),
    ('[vary]\n"wall.offset_m" = [0.5, 5.0]\n',
     "case 2 (wall.offset_m = 5.0) seed 1: [wall] offset_m=5.0 is not allowed: a number in "
     "[0, 0.78] m"),
])
def test_a_bad_sweep_names_the_sweep_file_and_the_case(tmp_path, body, message):
    write(tmp_path, "", "base.toml")
    sweep = write(tmp_path, 'base = "base.toml"\n' + body, "sweep.toml")
    with pytest.raises(FlumeInputError) as err:
        load_sweep(sweep)
    assert str(err.value).splitlines()[0] == f"{sweep}: {message}"


def test_the_error_band_is_the_models_own_held_out_error():
    per = json.loads(REPORT.read_text())["per_shape"]
    v2 = load_model("extended-v2")
    ext = dataclasses_asdict(v2.pad)
    assert (validation_band(v2, ext, "spheres")["heldout_log_rmse"]
            == per["spheres"]["heldout_log_rmse"])
    # extended-v1 (1.449 frames/s) was adopted from the criticism before Round 4: the
    # committed report did not score it, so no error is claimed for it
    v1 = load_model("extended-v1")
    assert validation_band(v1, dataclasses_asdict(v1.pad), "spheres") is None
    base = dataclasses_asdict(PadSettings())
    baseline = load_model("baseline")
    assert (validation_band(baseline, base, "clumps")["heldout_log_rmse"]
            == per["clumps"]["baseline"]["heldout_log_rmse"])
    # the clumps' refit chose another scan rate than extended-v2's: no measured error for it
    assert validation_band(v2, ext, "clumps") is None
    # pads other than the model's own: the error was not measured through them
    assert validation_band(baseline, dataclasses_asdict(PadSettings(rate_hz=50.0)),
                           "spheres") is None
    # a shape's own selection carries its figures in its model file, for that shape only
    v3 = load_model("extended-v3-clumps")
    band = validation_band(v3, base, "clumps")
    assert band["heldout_log_rmse"] == v3.provenance["selected_heldout_log_rmse"]
    assert band["heldout_log_rmse"] < band["baseline_heldout_log_rmse"]
    assert validation_band(v3, base, "spheres") is None
    # a baseline pad on the spheres model: scored; the same model on a pad it was not: not
    v3s = load_model("extended-v3-spheres")
    assert validation_band(v3s, base, "spheres")["source"] == v3s.source
    assert validation_band(v3s, ext, "spheres") is None


def dataclasses_asdict(pad):
    import dataclasses

    return dataclasses.asdict(pad)


def test_hydrodynamic_formula_in_both_spellings():
    # rho h w = 2000 kg/m^3 * 0.1 m * 0.6 m = 120 kg/m; v^2 = 9 m^2/s^2
    assert hydrodynamic_force_N(1.5, 2000.0, 3.0, 0.1, 0.6) == pytest.approx(1620.0)
    assert hydrodynamic_force_from_flux_N(1.5, 120.0, 9.0) == pytest.approx(1620.0)
    with pytest.raises(FlumeInputError):
        hydrodynamic_force_N(0.0, 2000.0, 3.0, 0.1, 0.6)


@pytest.mark.parametrize("verb", ["init", "sweep", "chart"])
def test_the_new_verbs_have_help(verb, capsys):
    with pytest.raises(SystemExit) as exit_:
        main([verb, "--help"])
    assert exit_.value.code == 0
    assert "usage: flume" in capsys.readouterr().out


def test_the_worked_example_files_are_valid():
    plan = load_sweep(Path(__file__).resolve().parent.parent / "docs" / "worked-example"
                      / "sweep.toml")
    assert len(plan.cases) == 12
    s = plan.cases[0].scenario_file.scenario
    assert (s.flume.slope_angle_deg, s.flume.wall_height_m, s.cluster.n_stones,
            s.cluster.mass_kg) == (40.0, 1.0, 200, 50.0)


def test_a_model_with_a_recalibrated_choice_sets_the_files_calibrated_base(tmp_path):
    """[contact] model = a model that holds the Hertz law: the file's contact starts from the
    Hertz calibration, the file's own values and the model's contact changes go on top, and
    the canonical file gives back the same run."""
    from liggghts_flume.calibrated import calibrated_contact
    from liggghts_flume.recalibration_files import recalibration

    model = write(tmp_path, '[model]\nname = "hertz-test"\n[recalibrated]\n'
                  'contact_law = "hertz"\n[contact]\nrunout_friction = 0.91\n', "hertz.toml")
    text = default_file_text().replace('model = "default"', f'model = "{model}"\nfriction = 0.5')
    sf = load_scenario_file(write(tmp_path, text))
    c = sf.scenario.contact
    hertz = calibrated_contact(sf.scenario.shape, recalibration("contact_law", "hertz").path)
    assert c.normal_law == "hertz" and c.restitution == hertz.restitution
    assert c.friction == 0.5 and c.runout_friction_input == 0.91
    again = load_scenario_file(write(tmp_path, canonical_toml(sf), "again.toml"))
    assert key(again.scenario) == key(sf.scenario) != key(Scenario())
