"""Named models: the baseline, adopted extensions, their validation and provenance."""

import pytest

from liggghts_flume.errors import FlumeInputError, ReadError
from liggghts_flume.models import PadSettings, load_model, model_toml
from liggghts_flume.scenario import Scenario

REPORT = {"measured": "Tables 2-3", "held_out": "folds by cluster",
          "selection_path": [{"heldout_log_rmse": 1.7}, {"heldout_log_rmse": 0.9}],
          "selected": [{"cause": "runout_friction", "estimate": 0.91, "ci": [0.8, 1.05],
                        "search": "closed"},
                       {"cause": "sensor_window", "estimate": 0.05, "ci": [0.03, 0.08],
                        "search": "closed"},
                       {"cause": "sensor_capacity", "estimate": 40.0, "ci": [20, 80],
                        "search": "closed"}]}


def test_baseline_changes_nothing():
    m = load_model("baseline")
    s = Scenario()
    assert m.apply(s) == s and m.pad == PadSettings()


def test_an_adopted_model_reads_back_with_its_values_and_provenance(tmp_path):
    path = tmp_path / "ext.toml"
    path.write_text(model_toml("ext", 2, REPORT, "results/diagnosis/report.json"))
    m = load_model(path)
    assert m.name == "ext" and m.version == 2
    assert m.contact == {"runout_friction": 0.91}
    assert m.pad.frame == "integrate" and m.pad.window_s == 0.05
    assert m.pad.wall_capacity_pa == 40e3 and m.pad.base_capacity_pa == pytest.approx(16e3)
    assert m.provenance["report"] == "results/diagnosis/report.json"
    assert m.provenance["runout_friction"]["ci"] == [0.8, 1.05]
    s = m.apply(Scenario(shape="spheres"))
    assert s.contact.runout_friction_input == 0.91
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
