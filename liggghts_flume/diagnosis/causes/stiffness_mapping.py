"""``stiffness_mapping``: how the paper's Table 6 stiffness becomes the Young's modulus given
to LIGGGHTS (``contact.STIFFNESS_MAPPINGS``): ``pfc_deformability``, the paper's own model
(``hooke``'s kn equals PFC's ``pi R E*`` for the reference contact), or ``hertz_equivalent``
(E* read as Hertz's effective modulus, about ten times softer).  Raw peaks scale roughly with
sqrt(kn), sensed peaks and impulses much less.  Under the linear law the restitution input,
not the stiffness, sets the damping ratio, so the choice takes no calibration of its own.
Needs new runs."""

from dataclasses import replace

from ...contact import STIFFNESS_MAPPINGS
from ..plausible import choice
from . import Cause, register


@register
class StiffnessMapping(Cause):
    name = "stiffness_mapping"
    features_column = "stiffness_mapping"
    meaning = "the mapping from Table 6's stiffnesses to LIGGGHTS' Young's moduli"
    parameter = "mapping (category)"
    kind = "categorical"
    categories = STIFFNESS_MAPPINGS
    plausible = choice("a modelling choice")

    def baseline(self, scenario, sensors):
        return scenario.contact_model.stiffness_mapping

    def apply_run(self, scenario, value):
        c = replace(scenario.contact_model, stiffness_mapping=self.check(value))
        return scenario.replace(contact=c)

    def model_entry(self, value):
        return "contact", {"stiffness_mapping": self.check(value)}
