"""Model choices that take a calibration of their own (``diagnosis/recalibrated.py``): the
normal contact law (``contact_law``), the clump resolution (``clump_resolution``) and the
rolling-resistance model (``rolling_model``).  Each value other than the baseline's runs with
the drop- and heap-test calibration made for it, so a variant is judged at its best, not at
the baseline's calibration.  Need new runs (and, once, their calibration)."""

from . import Cause, register
from ...recalibrated_scenarios import recalibrated_scenario
from ...recalibration_files import recalibration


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


@register
class ContactLaw(RecalibratedChoice):
    name = "contact_law"
    features_column = "normal_law"
    meaning = "normal contact law: LIGGGHTS hooke (linear, the paper's) or hertz"
    parameter = "law (category)"
    categories = ("hooke", "hertz")
    baseline_value = "hooke"


@register
class ClumpResolution(RecalibratedChoice):
    name = "clump_resolution"
    features_column = "spheres_per_clump"
    meaning = "spheres per clump template (the rock meshes' fidelity), clumps only"
    parameter = "spheres per clump (category)"
    categories = (12, 24, 48)
    baseline_value = 12


@register
class RollingModel(RecalibratedChoice):
    name = "rolling_model"
    features_column = "rolling_model"
    meaning = "rolling-resistance model with its calibrated coefficient (epsd2, epsd3, cdt)"
    parameter = "model (category)"
    categories = ("epsd2", "epsd3", "cdt")
    baseline_value = "epsd2"
