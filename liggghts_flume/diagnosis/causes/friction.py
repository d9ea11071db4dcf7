"""``friction``: sliding friction between the stones and the flume surface (the perforated
ebonite, the run-out, the wall), which the heap test (stone on stone and on a plate) does not
pin down.  Needs new runs."""

import dataclasses

from . import Cause, register


@register
class WallFriction(Cause):
    name = "friction"
    meaning = "stone-surface sliding friction coefficient (stone-stone stays calibrated)"
    parameter = "stone-surface friction coefficient (-)"
    lo, hi = 0.1, 1.0

    def baseline(self, scenario, sensors):
        return float(scenario.contact.wall_friction_input)

    def apply_run(self, scenario, value):
        c = dataclasses.replace(scenario.contact, wall_friction=float(self.check(value)))
        return scenario.replace(contact=c)
