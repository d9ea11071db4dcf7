"""``friction``: sliding friction between the stones and the flume surface (the perforated
ebonite, the run-out, the wall), which the heap test (stone on stone and on a plate) does not
pin down.  Needs new runs."""

from ..plausible import Plausible
from . import ContactCause, register


@register
class WallFriction(ContactCause):
    name = "friction"
    meaning = "stone-surface sliding friction coefficient (stone-stone stays calibrated)"
    parameter = "stone-surface friction coefficient (-)"
    lo, hi = 0.1, 1.0
    plausible = Plausible(0.3, 0.9, "stone on the flume's materials (ebonite, PMMA, plywood, "
                          "steel): 0.3-0.9", ("handbook_friction", "grima2011", "barton1977"))

    contact_field = "wall_friction"
    baseline_property = "wall_friction_input"
