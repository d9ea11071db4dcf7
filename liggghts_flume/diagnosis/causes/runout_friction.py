"""``runout_friction``: sliding friction between the stones and the run-out floor (the base
beyond the toe and the landing pads on it), a material of its own (atom type 3).  The paper
lines only the chute with ebonite; the landing area is covered by tactile pads whose polymer
cover grips a stone more than the sheet does.  A higher value stops stones between the toe and
a set-back wall.  Needs new runs."""

from dataclasses import replace

from ..plausible import Plausible
from . import ContactCause, register


@register
class RunoutFriction(ContactCause):
    name = "runout_friction"
    meaning = "stone-run-out-floor sliding friction (base and landing pads; chute unchanged)"
    parameter = "stone-run-out friction coefficient (-)"
    # 0.1 (wet glass) to 1.5 (rubber on rock); the chute's calibrated value is 0.38
    lo, hi = 0.1, 1.5
    plausible = Plausible(0.35, 1.2, "the run-out floor (plywood, 0.35-0.7) with its landing "
                          "pads' covers (to 1.2)", ("handbook_friction",))

    contact_field = "runout_friction"
    baseline_property = "runout_friction_input"

    def apply_run(self, scenario, value):
        # the floor and its landing pads together, as before the pads had a material of
        # their own (the committed runs of this cause changed both)
        v = float(self.check(value))
        c = replace(scenario.contact_model, runout_friction=v, landing_pads_friction=v)
        return scenario.replace(contact=c)
