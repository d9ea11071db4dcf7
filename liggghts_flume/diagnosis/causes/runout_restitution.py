"""``runout_restitution``: the restitution input of stones landing on the run-out floor (the
base and the landing pads: a compliant dielectric under a polymer cover, not the ebonite of
the drop tests, which the paper did on the sheet to spare the pads).  Needs new runs."""

from dataclasses import replace

from ..plausible import Plausible
from . import ContactCause, register


@register
class RunoutRestitution(ContactCause):
    name = "runout_restitution"
    meaning = "stone-run-out-floor coefficient of restitution (LIGGGHTS input; no-tension)"
    parameter = "stone-run-out restitution input (-)"
    lo, hi = 0.06, 0.5        # as ``restitution``: hooke's floor, lost stones above 0.5
    plausible = Plausible(0.1, 0.6, "plywood and the pads' covers", ("asteriou2018", "chau2002"))

    contact_field = "runout_restitution"
    baseline_property = "runout_restitution_input"

    def apply_run(self, scenario, value):
        # the floor and its landing pads together, as before the pads had a material of
        # their own (the committed runs of this cause changed both)
        v = float(self.check(value))
        c = replace(scenario.contact_model, runout_restitution=v, landing_pads_restitution=v)
        return scenario.replace(contact=c)
