"""Every surface's own contact: the stone-surface friction, restitution and stiffness of each
surface in ``contact.SURFACES`` (the perforated sheet, the chute's floor in its holes, the
plexiglass side walls, the release box and door, the run-out floor, the landing pads, the
wall pad, the barrier's frame) as a cause each: ``<surface>_friction``,
``<surface>_restitution`` and ``<surface>_stiffness`` (the stone-surface effective modulus
over the stone-stone one).  The paper gives every surface the stones' own Table 6 values; a
surface of another material (ebonite, PMMA, a pad's polymer cover, steel) has other ones.
Each needs new runs.  The causes registered elsewhere with their own history
(``runout_friction`` and ``runout_restitution``, which set the floor and its landing pads
together; ``wall_pad_restitution``; ``wall_pad_stiffness``) are not made again here."""

from __future__ import annotations

from ...contact import SURFACE_MEANING, SURFACES
from ..plausible import (LAYER_STIFFNESS, PAD_FRICTION, PAD_RESTITUTION, PAD_STIFFNESS,
                         Plausible)
from . import REGISTRY, ContactCause, register

# The searched ranges: wide enough that a fit closes inside them (the plausible ranges, with
# their sources, are in PLAUSIBLE below).  Friction: 0.05 (a lubricated polymer) to
# 1.5 (rubber on rough rock); restitution: hooke's floor 0.06 (below it the no-tension
# dashpot loses stones) to 0.6; stiffness: LIGGGHTS' 5 MPa floor on a Young's modulus
# (contact.MODULUS_RATIO_MIN) to the stones' own modulus.
SEARCHED = {"friction": (0.05, 1.5, False), "restitution": (0.06, 0.6, False),
            "stiffness": (0.001, 1.0, True)}
FIELD = {"friction": "friction", "restitution": "restitution", "stiffness": "modulus_ratio"}
# What each surface's property may physically be, with its sources (the causes registered in
# their own modules declare theirs there)
PLAUSIBLE = {
    "sheet_friction": Plausible(0.45, 0.9, "stone on hard rubber (ebonite), with the "
                                "perforations' edges", ("handbook_friction",)),
    "sheet_restitution": Plausible(0.3, 0.65, "stone on a thin ebonite layer over its backing",
                                   ("asteriou2018", "imre2008")),
    "sheet_stiffness": LAYER_STIFFNESS,
    "bed_friction": Plausible(0.35, 0.7, "stone on plywood (the chute's floor, assumed: the "
                              "paper does not name it)", ("handbook_friction",)),
    "bed_restitution": Plausible(0.3, 0.6, "stone on plywood", ("asteriou2018",)),
    "bed_stiffness": LAYER_STIFFNESS,
    "sidewalls_friction": Plausible(0.3, 0.6, "stone on PMMA", ("handbook_friction",
                                                                 "grima2011")),
    "sidewalls_restitution": Plausible(0.45, 0.8, "stone on a PMMA sheet", ("asteriou2018",)),
    "sidewalls_stiffness": Plausible(0.1, 1.0, "PMMA (2.4-3.3 GPa): Hertz ratio 0.12, to 1 on "
                                     "its frame", ("pmma", "johnson1985")),
    "box_friction": Plausible(0.3, 0.6, "stone on PMMA", ("handbook_friction", "grima2011")),
    "box_restitution": Plausible(0.45, 0.8, "stone on a PMMA sheet", ("asteriou2018",)),
    "box_stiffness": Plausible(0.1, 1.0, "PMMA", ("pmma", "johnson1985")),
    "runout_stiffness": LAYER_STIFFNESS,
    "landing_pads_friction": PAD_FRICTION,
    "landing_pads_restitution": PAD_RESTITUTION,
    "landing_pads_stiffness": PAD_STIFFNESS,
    "wall_pad_friction": PAD_FRICTION,
    "frame_friction": Plausible(0.3, 0.6, "stone on steel", ("grima2011", "handbook_friction")),
    "frame_restitution": Plausible(0.5, 0.85, "stone on steel", ("asteriou2018", "imre2008")),
    "frame_stiffness": Plausible(0.5, 1.0, "steel is stiffer than rock (Hertz ratio 1.6); the "
                                 "ratio is capped at the stones' own 1", ("johnson1985",)),
}
UNIT = {"friction": "friction coefficient (-)", "restitution": "restitution input (-)",
        "stiffness": "modulus ratio (-)"}


def _make(surface: str, prop: str) -> type:
    lo, hi, log_scale = SEARCHED[prop]
    field = f"{surface}_{FIELD[prop]}"
    baseline = {"friction": "surface_friction", "restitution": "surface_restitution",
                "stiffness": "surface_modulus_ratio"}[prop]

    class SurfaceCause(ContactCause):
        def baseline(self, scenario, sensors):
            return float(getattr(scenario.contact_model, baseline)(surface))

    SurfaceCause.__name__ = f"{surface.title().replace('_', '')}{prop.title()}"
    SurfaceCause.name = f"{surface}_{prop}"
    SurfaceCause.meaning = f"stone-surface {prop} of {SURFACE_MEANING[surface]}"
    SurfaceCause.parameter = f"stone-{surface} {UNIT[prop]}"
    SurfaceCause.lo, SurfaceCause.hi, SurfaceCause.log_scale = lo, hi, log_scale
    SurfaceCause.contact_field = field
    SurfaceCause.baseline_property = ""
    SurfaceCause.surface, SurfaceCause.property = surface, prop
    SurfaceCause.plausible = PLAUSIBLE[SurfaceCause.name]
    return SurfaceCause


for _s in SURFACES:
    for _p in SEARCHED:
        if f"{_s}_{_p}" not in REGISTRY:
            register(_make(_s, _p))
