"""A re-calibrated choice applied to a Scenario (its calibrated contact, clump resolution and
stones), and a model file applied to a Scenario: its re-calibrated choice, then its contact
changes.  The one path from a :class:`models.FlumeModel` to the runs it makes."""

from __future__ import annotations

import dataclasses

from .calibrated import (DEFAULT_STONE_SHAPE, calibrated_contact, calibration_model,
                         read_calibrated, resolve_stone_shape)
from .errors import FlumeInputError
from .models import DEFAULT_MODEL, FlumeModel, default_model, load_model, model_heldout
from .recalibration_files import Recalibration
from .scenario import Scenario


def recalibrated_scenario(scenario: Scenario, rec: Recalibration) -> Scenario:
    """``scenario`` with ``rec``'s calibrated contact and clump resolution (spheres keep
    the default resolution: it does not describe a sphere)."""
    if scenario.shape not in rec.shapes:
        raise FlumeInputError(rec.cause, rec.value,
                              f"a variant calibrated for {', '.join(rec.shapes)}, "
                              f"not {scenario.shape}")
    if not calibrated(rec):
        raise FlumeInputError(rec.cause, rec.value,
                              f"a calibrated variant: {rec.file} lacks its drop and heap "
                              "calibration (python -m liggghts_flume.diagnosis.recalibrated "
                              f"{rec.name} --calibrate-only makes it)")
    m = calibration_model(rec.path)
    changes = {"contact": calibrated_contact(scenario.shape, rec.path)}
    if scenario.shape == "clumps":
        changes["spheres_per_clump"] = int(m["spheres_per_clump"])
        # the stones the variant was calibrated with (files before issue 26: rounded-v1)
        changes["stone_shape"] = m.get("stone_shape", "rounded-v1")
    return scenario.replace(**changes)


def calibrated(rec: Recalibration) -> bool:
    """Both tests of every shape of ``rec`` are in its file (the final drop included)."""
    data = read_calibrated(rec.path)
    return all("drop" in data.get(s, {}) and "heap" in data.get(s, {})
               and data[s]["drop"].get("rolling_friction") == data[s]["heap"]["rolling_friction"]
               for s in rec.shapes)


def with_recalibration(model, scenario: Scenario) -> Scenario:
    """``scenario`` at ``model``'s re-calibrated choice for its shape (unchanged without one).
    The choice brings its own calibration, so a scenario given a contact of its own is refused
    rather than silently re-calibrated; a model of one shape's own selection refuses the other
    shape, which that selection never judged."""
    if model.selected_for not in (None, scenario.shape):
        raise FlumeInputError("model", model.name,
                              f"a model for the {scenario.shape}: {model.name} is the "
                              f"{model.selected_for}' own selection (flume adopt --shape)")
    rec = model.recalibration_for(scenario.shape)
    if rec is None:
        return scenario
    if scenario.contact is not None:
        raise FlumeInputError("model", model.name,
                              f"a scenario with its shape's calibrated contact: the model's "
                              f"{rec.name} brings its own calibration ({rec.file}), not "
                              f"together with another contact ({scenario.contact.source})")
    out = recalibrated_scenario(scenario, rec)
    if scenario.shape == "clumps":     # the stones and resolution the calibration was made with
        stones = resolve_stone_shape
        for name, given, wanted, default in (
                ("spheres_per_clump", scenario.spheres_per_clump, out.spheres_per_clump, None),
                ("stone_shape", stones(scenario.stone_shape), stones(out.stone_shape),
                 stones(DEFAULT_STONE_SHAPE))):
            if given != default and given != wanted:
                raise FlumeInputError("model", model.name,
                                      f"a scenario at {rec.name}'s own {name} ({wanted}): "
                                      f"{rec.file} was calibrated with it, not with {given}")
    return out


def apply_model(model, scenario: Scenario) -> Scenario:
    """``scenario`` under ``model`` (a :class:`models.FlumeModel`): its re-calibrated choice
    for the scenario's shape, then its contact changes on top."""
    scenario = with_recalibration(model, scenario)
    if not model.contact:
        return scenario
    return scenario.replace(contact=dataclasses.replace(scenario.contact_model, **model.contact))


def resolve_model(ref, shape: str, *, own_contact: bool = False,
                  scenario=None) -> tuple[FlumeModel, str]:
    """(model, why) for a model reference of a run: ``default`` (or None) is the shape's best
    validated model, unless the run brings its own contact (a calibration file, Table 6, or
    contact values; ``scenario.contact`` set) or stones its calibration was not made with,
    which the default does not override: then the baseline, and ``why`` says so.  Any other
    reference is ``load_model``'s (and ``why`` is empty)."""
    if ref not in (None, DEFAULT_MODEL):
        return load_model(ref), ""
    if own_contact or (scenario is not None and scenario.contact is not None):
        return FlumeModel(), ("baseline: the run sets its own contact, which the default model "
                              "would change (--model NAME applies one anyway)")
    m = default_model(shape)
    if scenario is not None and m.name != "baseline":
        try:
            with_recalibration(m, scenario)
        except FlumeInputError as e:
            return FlumeModel(), (f"baseline: the default {m.label()} cannot run this case "
                                  f"(it needs {e.allowed})")
    h = model_heldout(m, shape)
    if h is None:
        return m, f"the default for the {shape}"
    base = h.get("baseline_heldout_log_rmse")
    return m, (f"the default for the {shape}: the lowest held-out log-RMSE of the plausible "
               f"adopted models, {h['heldout_log_rmse']:.3f}"
               + (f" (baseline {base:.3f})" if base is not None and m.name != "baseline" else "")
               + "; --model baseline for the calibrated baseline")
