"""Model choices that take a calibration of their own (``diagnosis/recalibrated.py``): the
normal contact law (``contact_law``), the clump resolution (``clump_resolution``), the
rolling-resistance model (``rolling_model``) and the clumps' generated stones
(``stone_shape``).  Each value other than the baseline's runs with
the drop- and heap-test calibration made for it, so a variant is judged at its best, not at
the baseline's calibration.  Need new runs (and, once, their calibration)."""

from ...recalibrated_scenarios import recalibrated_scenario
from ...recalibration_files import recalibration
from ..plausible import choice
from . import Cause, register


class RecalibratedChoice(Cause):
    kind = "categorical"
    baseline_value: object

    def baseline(self, scenario, sensors):
        return self.baseline_value

    def apply_run(self, scenario, value):
        value = self.check(value)
        if value == self.baseline_value:
            return scenario
        return recalibrated_scenario(scenario, recalibration(self.name, value))

    def model_entry(self, value):
        # a model file names the choice; it runs at the calibration file made for it
        value = self.check(value)
        if value == self.baseline_value:
            return "recalibrated", {}
        return "recalibrated", {self.name: recalibration(self.name, value).value}


@register
class ContactLaw(RecalibratedChoice):
    name = "contact_law"
    features_column = "normal_law"
    meaning = "normal contact law: LIGGGHTS hooke (linear, the paper's) or hertz"
    parameter = "law (category)"
    categories = ("hooke", "hertz")
    baseline_value = "hooke"
    plausible = choice("a modelling choice: linear (the paper's) or Hertz, each at its own "
                       "calibration")


@register
class ClumpResolution(RecalibratedChoice):
    name = "clump_resolution"
    features_column = "spheres_per_clump"
    meaning = "spheres per clump template (the rock meshes' fidelity), clumps only"
    parameter = "spheres per clump (category)"
    categories = (12, 24, 48)
    baseline_value = 12
    plausible = choice("a modelling choice: spheres per clump")


@register
class RollingModel(RecalibratedChoice):
    name = "rolling_model"
    features_column = "rolling_model"
    meaning = "rolling-resistance model with its calibrated coefficient (epsd2, epsd3, cdt)"
    parameter = "model (category)"
    categories = ("epsd2", "epsd3", "cdt")
    baseline_value = "epsd2"
    plausible = choice("a modelling choice, each at its own calibration", ("ai2011",))


@register
class StoneShape(RecalibratedChoice):
    name = "stone_shape"
    features_column = "stone_shape"
    meaning = ("the clumps' generated stones: rounded-v1, or faceted-v1 (angularity calibrated "
               "on the heap, 24 spheres a clump), clumps only")
    parameter = "stones (category)"
    categories = ("rounded-v1", "faceted-v1")
    baseline_value = "rounded-v1"
    plausible = choice("a modelling choice: the clumps' generated stones, each at its own "
                       "calibration")
