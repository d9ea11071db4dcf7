"""The cause catalogue (diagnosis/causes): each cause is declared once, and the joint fits,
synthesize, adopt and the report's cause table are built from that one declaration."""

import math

import pytest

from liggghts_flume.diagnosis import features as F
from liggghts_flume.diagnosis import joint
from liggghts_flume.diagnosis.causes import REGISTRY, model_entry
from liggghts_flume.diagnosis.round2 import cause_table
from liggghts_flume.diagnosis.synthesize import parse_effects
from liggghts_flume.errors import FlumeInputError
from liggghts_flume.models import PadSettings, load_model, model_toml
from liggghts_flume.recalibrated_scenarios import apply_model
from liggghts_flume.scenario import Scenario

# clumps: every re-calibrated choice has a calibration for them (some for them only)
BASE = Scenario(shape="clumps")


def _other_value(cause):
    """A value of ``cause`` that is not the baseline's: another category, or the middle of
    the searched range (in log for a log-scaled cause)."""
    base = cause.baseline(BASE, PadSettings())
    if cause.kind == "categorical":
        return next(v for v in cause.categories if v != base)
    lo, hi = cause.lo, cause.hi
    v = math.sqrt(lo * hi) if cause.log_scale and lo > 0 else (lo + hi) / 2
    return float(f"{v:.4g}")


def _report(cause, value):
    return {"measured": "synthetic", "held_out": "folds by cluster",
            "selected": [{"cause": cause, "estimate": value, "search": "closed"}]}


@pytest.mark.parametrize("name", [n for n, c in REGISTRY.items() if c.can_be_adopted])
def test_a_model_file_holds_a_cause_as_the_cause_itself_applies_it(name, tmp_path):
    """Adopted alone, every cause a model file can hold reads back as the same change the
    cause makes to a run (or to the pads) when the criticism plants or fits it."""
    cause = REGISTRY[name]
    v = _other_value(cause)
    path = tmp_path / "m.toml"
    path.write_text(model_toml("m", 1, _report(name, v), "report.json", entry_of=model_entry))
    m = load_model(path)
    if cause.role == "pad":
        assert m.pad == cause.apply_sensor(PadSettings(), v)
        assert apply_model(m, BASE) == BASE
    elif name == "shape":
        assert m.shape == v and apply_model(m, BASE) == BASE
    else:
        assert m.pad == PadSettings()
        assert apply_model(m, BASE) == cause.apply_run(BASE, v) != BASE


def test_every_pad_and_run_cause_can_be_adopted_and_the_others_are_refused_by_name():
    for name, cause in REGISTRY.items():
        if cause.role in ("pad", "run"):
            assert cause.can_be_adopted, name
        if not cause.can_be_adopted:
            with pytest.raises(FlumeInputError, match=name):
                model_entry(name, _other_value(cause))


def test_the_joint_fits_axes_are_the_catalogue_s():
    pads = [n for n, c in REGISTRY.items() if c.role == "pad"]
    assert list(joint.JOINT_CAUSES)[:len(pads)] == pads
    for name, jc in joint.JOINT_CAUSES.items():
        cause = REGISTRY[name]
        assert jc.nodes == tuple(cause.joint_nodes) and jc.baseline == cause.joint_baseline
        if not jc.categorical:
            # the searched range is the grid the fits scan, so a planted value can be found
            assert (cause.lo, cause.hi) == (min(jc.nodes[1:] if jc.nodes[0] == 0 else jc.nodes),
                                            max(jc.nodes))
    for name, cause in REGISTRY.items():
        if cause.features_column:
            # the features table holds the input its variant runs differ in
            assert cause.features_column in (*F.RUN_CAUSE_COLUMNS, *F.MODEL_COLUMNS), name
            assert joint.RUN_AXIS_CAUSE[cause.features_column] == name
            assert (name in joint.DISCRETE_RUN_CAUSES) == (cause.kind == "categorical")


def test_synthesize_takes_every_registered_cause_at_any_value_it_may_search():
    for name, cause in REGISTRY.items():
        v = _other_value(cause)
        assert parse_effects([f"{name}={v}"]) == {name: cause.check(v)}


def test_the_report_s_cause_table_is_the_catalogue():
    rows = {r["cause"]: r for r in cause_table(available=["sensor_window"])}
    assert set(rows) == set(REGISTRY)
    for name, r in rows.items():
        cause = REGISTRY[name]
        assert r["role"] == cause.role and r["meaning"] == cause.meaning
        assert r["plausible"] == cause.plausible.describe()
        assert r["physical"] == (cause.role != "pad")
    assert rows["sensor_window"]["fitted_here"] and not rows["sensor_capacity"]["fitted_here"]
