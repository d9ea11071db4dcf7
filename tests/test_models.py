"""Named models: the baseline, adopted extensions, their validation and provenance."""

import math

import pytest

from liggghts_flume.errors import FlumeInputError, ReadError
from liggghts_flume.models import FlumeModel, PadSettings, load_model, model_toml
from liggghts_flume.recalibrated_scenarios import apply_model
from liggghts_flume.scenario import Scenario

REPORT = {"measured": "Tables 2-3", "held_out": "folds by cluster",
          "selection_path": [{"heldout_log_rmse": 1.7}, {"heldout_log_rmse": 0.9}],
          "selected": [{"cause": "runout_friction", "estimate": 0.91, "ci": [0.8, 1.05],
                        "search": "closed"},
                       {"cause": "sensor_window", "estimate": 0.05, "ci": [0.03, 0.08],
                        "search": "closed"},
                       {"cause": "sensor_capacity", "estimate": 500.0, "ci": [400, 600],
                        "search": "closed"}]}


def test_baseline_changes_nothing():
    m = load_model("baseline")
    s = Scenario()
    assert apply_model(m, s) == s and m.pad == PadSettings()


def test_an_adopted_model_reads_back_with_its_values_and_provenance(tmp_path):
    path = tmp_path / "ext.toml"
    from liggghts_flume.diagnosis.causes import model_entry

    path.write_text(model_toml("ext", 2, REPORT, "results/diagnosis/report.json",
                               entry_of=model_entry))
    m = load_model(path)
    assert m.name == "ext" and m.version == 2
    # the run-out friction cause is the floor and its landing pads together
    assert m.contact == {"runout_friction": 0.91, "landing_pads_friction": 0.91}
    assert m.pad.frame == "integrate" and m.pad.window_s == 0.05
    assert m.pad.wall_capacity_pa == 500e3 and m.pad.base_capacity_pa == pytest.approx(200e3)
    assert m.provenance["report"] == "results/diagnosis/report.json"
    assert m.provenance["runout_friction"]["ci"] == [0.8, 1.05]
    s = apply_model(m, Scenario(shape="spheres"))
    assert s.contact.runout_friction_input == 0.91
    assert s.contact.surface_friction("landing_pads") == 0.91
    assert s.contact.friction == Scenario(shape="spheres").contact_model.friction   # chute unchanged
    assert "integrating 50 ms" in m.pad.describe()


@pytest.mark.parametrize("text, words", [
    ("[sensor]\nx = 1\n", "section"),
    ("[contact]\nchute_friction = 0.5\n", "[contact] key"),
    ("[contact]\nrunout_friction = -0.5\n", "runout_friction"),
    ("[contact]\nrunout_friction = \"high\"\n", "a number"),
    ("[pad]\nframe = \"average\"\n", "frame"),
    ("[pad]\nwindow_s = 0\n", "window_s"),
    ("[model]\nshape = \"cubes\"\n", "shape"),
    ("[recalibrated]\nnormal_law = \"hertz\"\n", "[recalibrated] key"),
    ("[recalibrated]\ncontact_law = \"jkr\"\n", "contact_law"),
    ("[recalibrated]\nclump_resolution = 36\n", "clump_resolution"),
    ("[recalibrated]\ncontact_law = \"hertz\"\nrolling_model = \"cdt\"\n", "at most one"),
])
def test_bad_model_files_name_the_file_the_key_and_what_is_allowed(tmp_path, text, words):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(FlumeInputError) as err:
        load_model(path)
    assert str(path) in str(err.value) and words in str(err.value)


def test_unknown_model_names_list_the_known_ones_and_broken_files_are_read_errors(tmp_path):
    with pytest.raises(FlumeInputError, match="baseline"):
        load_model("no-such-model")
    path = tmp_path / "broken.toml"
    path.write_text("[contact\n")
    with pytest.raises(ReadError, match="not a model file"):
        load_model(path)


def test_adopt_never_overwrites_an_adopted_model_and_names_the_next_free_one(tmp_path, capsys):
    import json

    from liggghts_flume import cli
    from liggghts_flume.models import next_model_name

    (tmp_path / "extended-v1.toml").write_text("x")
    (tmp_path / "extended-v2.toml").write_text("x")
    assert next_model_name(directory=tmp_path) == "extended-v3"
    report = tmp_path / "report.json"
    report.write_text(json.dumps(REPORT))
    out = tmp_path / "mine.toml"
    assert cli.main(["adopt", "--report", str(report), "--name", "mine-v4",
                     "--out", str(out)]) == 0
    assert load_model(out).version == 4
    first = out.read_text()
    # the same report again writes the same file: allowed, nothing changes
    assert cli.main(["adopt", "--report", str(report), "--name", "mine-v4",
                     "--out", str(out)]) == 0
    other = dict(REPORT, selected=REPORT["selected"][:1])
    report.write_text(json.dumps(other))
    assert cli.main(["adopt", "--report", str(report), "--name", "mine-v4",
                     "--out", str(out)]) == 2
    assert "exists and differs" in capsys.readouterr().err
    assert out.read_text() == first


def test_an_implausible_estimate_is_refused_unless_allowed(tmp_path):
    """A scan rate of 1.4 frames/s is below every tactile array's (10-1000 frames/s,
    diagnosis/plausible.py): flume adopt refuses it, naming the cause, the value and the
    range, unless told --allow-implausible; the file records the judgement."""
    import json

    from liggghts_flume.cli import main

    report = dict(REPORT, selected=[{"cause": "sensor_scan_rate", "estimate": 1.438,
                                     "ci": [1.3, 1.59], "search": "closed"}])
    rp = tmp_path / "report.json"
    rp.write_text(json.dumps(report))
    out = tmp_path / "m.toml"
    assert main(["adopt", "--report", str(rp), "--name", "x-v1", "--out", str(out)]) == 2
    assert not out.exists()
    assert main(["adopt", "--report", str(rp), "--name", "x-v1", "--out", str(out),
                 "--allow-implausible"]) == 0
    assert 'plausibility = "implausible"' in out.read_text()
    assert load_model(out).pad.rate_hz == 1.438


HERTZ_REPORT = dict(REPORT, selected=[
    {"cause": "contact_law", "estimate": "hertz", "search": "choice"},
    {"cause": "runout_friction", "estimate": 0.91, "ci": [0.8, 1.05], "search": "closed"}])


def test_a_recalibrated_choice_is_adopted_and_runs_at_its_own_calibration(tmp_path):
    """The clumps' selection kept the Hertz law (issue 27): adopted, the model names the choice
    and each shape runs at the calibration made for it, the contact changes on top."""
    from liggghts_flume.calibrated import calibrated_contact
    from liggghts_flume.diagnosis.causes import model_entry
    from liggghts_flume.recalibration_files import recalibration

    path = tmp_path / "hertz.toml"
    path.write_text(model_toml("hertz", 3, HERTZ_REPORT, "report.json", entry_of=model_entry))
    m = load_model(path)
    assert m.recalibrated == {"contact_law": "hertz"}
    assert m.provenance["contact_law"]["estimate"] == "hertz"
    hertz = recalibration("contact_law", "hertz")
    for shape in ("spheres", "clumps"):
        s = apply_model(m, Scenario(shape=shape))
        want = calibrated_contact(shape, hertz.path)
        assert s.contact.normal_law == "hertz" == want.normal_law
        assert s.contact.restitution == want.restitution          # its own drop calibration
        assert s.contact.runout_friction_input == 0.91            # the contact change on top
        assert s.to_params() != Scenario(shape=shape).to_params()


def test_a_recalibrated_choice_applies_to_the_shapes_it_was_calibrated_for_only():
    m = FlumeModel(name="cdt", recalibrated={"rolling_model": "cdt"})
    spheres = Scenario(shape="spheres")
    assert apply_model(m, spheres) == spheres                      # calibrated for clumps only
    assert apply_model(m, Scenario(shape="clumps")).contact.rolling_model == "cdt"


def test_a_recalibrated_choice_refuses_a_scenario_it_would_silently_change():
    """Its calibration was made for its contact, stones and resolution: a scenario that brings
    its own is refused, naming the model and the clash, rather than re-calibrated."""
    from liggghts_flume.contact import ContactModel

    m = FlumeModel(name="hertz", recalibrated={"contact_law": "hertz"})
    with pytest.raises(FlumeInputError, match="brings its own calibration"):
        apply_model(m, Scenario(shape="spheres", contact=ContactModel()))
    with pytest.raises(FlumeInputError, match="spheres_per_clump"):
        apply_model(m, Scenario(shape="clumps", spheres_per_clump=24))
    with pytest.raises(FlumeInputError, match="stone_shape"):
        apply_model(m, Scenario(shape="clumps", stone_shape="faceted-v1"))
    faceted = FlumeModel(name="faceted", recalibrated={"stone_shape": "faceted-v1"})
    s = apply_model(faceted, Scenario(shape="clumps", stone_shape="faceted-v1"))
    assert s.stone_shape == "faceted-v1" and s.clump_spheres == 24


def test_adopt_shape_writes_that_shapes_own_selection_for_that_shape_only(tmp_path):
    """The clumps' selection is its own (issue 27): ``flume adopt --shape clumps`` writes it,
    the model runs the clumps at it and refuses the spheres, which the selection did not judge."""
    import json

    from liggghts_flume import cli

    report = dict(REPORT, selection_shape="spheres", selection_by_shape={"clumps": {
        "selected": [{"cause": "contact_law", "estimate": "hertz", "search": "categorical"}],
        "path": []}})
    rp = tmp_path / "report.json"
    rp.write_text(json.dumps(report))
    out = tmp_path / "clumps.toml"
    assert cli.main(["adopt", "--report", str(rp), "--shape", "clumps", "--name", "c-v1",
                     "--out", str(out)]) == 0
    m = load_model(out)
    assert m.selected_for == "clumps" and m.recalibrated == {"contact_law": "hertz"}
    assert m.contact == {} and m.pad == PadSettings()       # the spheres' causes are not in it
    assert apply_model(m, Scenario(shape="clumps")).contact.normal_law == "hertz"
    with pytest.raises(FlumeInputError, match="clumps' own selection"):
        apply_model(m, Scenario(shape="spheres"))
    # the main selection for one shape is the report's own
    out2 = tmp_path / "spheres.toml"
    assert cli.main(["adopt", "--report", str(rp), "--shape", "spheres", "--name", "s-v1",
                     "--out", str(out2)]) == 0
    assert load_model(out2).selected_for == "spheres" and load_model(out2).contact


def test_adopt_physical_writes_the_selection_among_physical_causes(tmp_path, capsys):
    """issue 27: the spheres' full selection is an implausible pad (refused); ``flume adopt
    --physical`` writes the selection among physical causes instead, per shape with
    ``--shape``, and a campaign takes one such model a shape."""
    import json

    from liggghts_flume import cli
    from liggghts_flume.cli.campaign import models_by_shape

    phys = {"selected": [{"cause": "runout_friction", "estimate": 1.027, "ci": [0.99, 1.12],
                          "search": "closed"}], "path": []}
    report = dict(REPORT, selection_shape="spheres", physical_selection=phys,
                  selection_by_shape={"clumps": {
                      "selected": [{"cause": "contact_law", "estimate": "hertz",
                                    "search": "categorical"}], "path": [],
                      "physical_selection": {"selected": [
                          {"cause": "contact_law", "estimate": "hertz",
                           "search": "categorical"}], "path": []}}})
    rp = tmp_path / "report.json"
    rp.write_text(json.dumps(report))
    sph, clu = tmp_path / "s.toml", tmp_path / "c.toml"
    assert cli.main(["adopt", "--report", str(rp), "--physical", "--shape", "spheres",
                     "--name", "s-v3", "--out", str(sph)]) == 0
    assert cli.main(["adopt", "--report", str(rp), "--physical", "--shape", "clumps",
                     "--name", "c-v3", "--out", str(clu)]) == 0
    s, c = load_model(sph), load_model(clu)
    assert s.contact["runout_friction"] == pytest.approx(1.027) and s.pad == PadSettings()
    assert s.selected_for == "spheres" and "physical causes only" in sph.read_text()
    assert c.recalibrated == {"contact_law": "hertz"} and c.selected_for == "clumps"
    assert set(models_by_shape([str(sph)])) == {"spheres"}    # that shape's half of the grid
    assert set(models_by_shape(["baseline"])) == {"spheres", "clumps"}
    by_shape = models_by_shape([str(sph), str(clu)])
    assert by_shape["spheres"].name == "s-v3" and by_shape["clumps"].name == "c-v3"
    assert apply_model(by_shape["spheres"], Scenario(shape="spheres")).contact_model \
        .runout_friction == pytest.approx(1.027)
    with pytest.raises(FlumeInputError, match="each a shape's own selection"):
        models_by_shape([str(sph), str(sph)])
    with pytest.raises(FlumeInputError, match="each a shape's own selection"):
        models_by_shape([str(sph), "baseline"])
    # a report without a physical selection is refused by name
    rp.write_text(json.dumps(dict(REPORT)))
    assert cli.main(["adopt", "--report", str(rp), "--physical", "--name", "x-v1",
                     "--out", str(tmp_path / "x.toml")]) == 2
    assert "--physical=" in capsys.readouterr().err


# --- the default model: the best validated one ------------------------------------------

def _own_selection(directory, name, shape, heldout, plausibility, friction=0.9):
    (directory / f"{name}.toml").write_text(
        f'[model]\nname = "{name}"\nversion = 3\nselected_for = "{shape}"\n'
        f'[contact]\nrunout_friction = {friction}\n'
        '[provenance]\nselection = "physical causes only"\n'
        f"baseline_heldout_log_rmse = 1.7\nselected_heldout_log_rmse = {heldout}\n"
        f'runout_friction = {{ estimate = {friction}, ci = [0.8, 1.0], search = "closed", '
        f'plausibility = "{plausibility}" }}\n')


def test_the_default_is_the_plausible_model_with_the_lowest_held_out_error(tmp_path):
    from liggghts_flume.models import default_candidates, default_model

    _own_selection(tmp_path, "good", "spheres", 1.2, "plausible")
    _own_selection(tmp_path, "better", "spheres", 1.0, "plausible", friction=0.95)
    # the lowest error of all, but its estimate is outside the cited range: never a default
    _own_selection(tmp_path, "implausible", "spheres", 0.5, "implausible")
    # a clumps' own selection does not hold for the spheres
    _own_selection(tmp_path, "clumps-own", "clumps", 0.3, "plausible")
    names = [r["model"].name for r in default_candidates("spheres", tmp_path)]
    assert names == ["better", "good", "baseline"]     # the baseline: 1.70, the report's
    assert default_model("spheres", tmp_path).name == "better"
    assert default_model("clumps", tmp_path).name == "clumps-own"
    # no adopted model better than nothing: the baseline
    empty = tmp_path / "none"
    empty.mkdir()
    assert default_model("spheres", empty).name == "baseline"


def test_a_run_with_its_own_contact_or_stones_keeps_the_baseline():
    from liggghts_flume.contact import ContactModel
    from liggghts_flume.recalibrated_scenarios import resolve_model

    m, why = resolve_model("default", "clumps", scenario=Scenario())
    assert m.name != "baseline" and "lowest held-out" in why
    m, why = resolve_model("default", "clumps", scenario=Scenario(contact=ContactModel()))
    assert m.name == "baseline" and "its own contact" in why
    # the clumps' default was calibrated with the rounded stones at 12 spheres a clump
    m, why = resolve_model("default", "clumps", scenario=Scenario(spheres_per_clump=24))
    assert m.name == "baseline" and "spheres_per_clump" in why
    # a model named is the model named, whatever the default
    assert resolve_model("baseline", "clumps", scenario=Scenario())[0].name == "baseline"


def test_the_error_band_of_every_committed_default_is_below_the_baseline():
    from liggghts_flume.models import default_model, error_band

    for shape in ("spheres", "clumps"):
        band = error_band(default_model(shape), shape)
        assert band["heldout_log_rmse"] <= band["baseline_heldout_log_rmse"]
        assert band["factor"] == pytest.approx(math.exp(band["heldout_log_rmse"]))


def test_flume_models_lists_each_models_error_and_the_defaults(capsys):
    from liggghts_flume.cli import main
    from liggghts_flume.models import default_model

    assert main(["models"]) == 0
    lines = capsys.readouterr().out.splitlines()
    marked = [ln.split()[:2] for ln in lines if ln.endswith("<- default")]
    assert sorted(marked) == sorted([[default_model("clumps").name, "clumps"],
                                     [default_model("spheres").name, "spheres"]])
    # a shape's own selection is listed for its shape only
    assert not any(ln.startswith("extended-v3-clumps") and " spheres " in ln for ln in lines)
