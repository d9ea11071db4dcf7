"""``rolling_friction``: rolling resistance (LIGGGHTS ``epsd2``, coefficient mu_r, -) of every
contact.  A sphere on a slope of angle theta stops rolling when tan(theta) < ~mu_r: the knob
for spheres that roll too far on gentle slopes.  Needs new runs."""

from ..plausible import Plausible
from . import ContactCause, register


@register
class RollingFriction(ContactCause):
    name = "rolling_friction"
    meaning = "rolling resistance of the stones (epsd2), stone-stone and stone-surface"
    parameter = "coefficient of rolling friction mu_r (-)"
    lo, hi = 0.0, 0.6
    grid_points = 6          # the effect has a threshold (tan of the slope): 0.12 apart
    plausible = Plausible(0.0, 0.3, "0.05-0.3 for spheres that stand in for shape; 0-0.1 for "
                          "shaped particles", ("ai2011", "wensrich2012"))

    contact_field = "rolling_friction"
    baseline_property = "rolling_friction"
