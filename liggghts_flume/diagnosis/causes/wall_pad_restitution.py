"""``wall_pad_restitution``: the restitution input of stones striking the wall pad (atom type 4:
a compliant dielectric under a polymer cover, where the drop tests measured the ebonite sheet).
A lower value damps the rebound from the wall and the second impacts.  Needs new runs."""

from ..plausible import PAD_RESTITUTION
from . import ContactCause, register


@register
class WallPadRestitution(ContactCause):
    name = "wall_pad_restitution"
    meaning = "stone-wall-pad coefficient of restitution (LIGGGHTS input; no-tension)"
    parameter = "stone-wall-pad restitution input (-)"
    lo, hi = 0.06, 0.5        # as ``runout_restitution``
    plausible = PAD_RESTITUTION

    contact_field = "wall_pad_restitution"
    baseline_property = "wall_pad_restitution_input"
