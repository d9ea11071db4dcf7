"""``restitution``: the restitution input of stone-surface contacts (LIGGGHTS
``coefficientRestitution`` for the stone-wall type pair): how much of the normal velocity a
stone keeps when it lands on the flume, the run-out or the wall.  Needs new runs."""

from ..plausible import Plausible
from . import ContactCause, register


@register
class WallRestitution(ContactCause):
    name = "restitution"
    meaning = "stone-surface coefficient of restitution (LIGGGHTS input; no-tension mode)"
    parameter = "stone-surface restitution input (-)"
    # LIGGGHTS' hooke needs an input above ~0.05; above 0.5 (drop tests: 0.30) spheres were
    # thrown out of the model's domain (LIGGGHTS "Lost atoms" at 0.7, 2026-12-12)
    lo, hi = 0.06, 0.5
    plausible = Plausible(0.1, 0.85, "rock impacts: apparent 0.3-0.6 in rockfall tests, the "
                          "material's 0.6-0.85", ("chau2002", "asteriou2018", "imre2008",
                                                  "durda2011"))

    contact_field = "wall_restitution"
    baseline_property = "wall_restitution_input"
