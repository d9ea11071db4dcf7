"""What each cause's value may physically be: the *plausible* range, with its source.

Every cause has two ranges.  The *searched* range (on the cause: ``Cause.lo/hi`` or the
joint grid's nodes) is wide so that a fit can close inside it.  The *plausible* range here
is what the instrument or the material can be, from a cited source.  An estimate outside it
is flagged ``implausible``: the fit is absorbing another error, not measuring the property
(``flume adopt`` refuses such a model unless told ``--allow-implausible``).

This module holds the ranges' sources (``REFERENCES``) and the ranges several causes share;
each cause declares its own range where it is defined (``causes/<cause>.py``, the one
catalogue).  A cause is *physical* (contact law, a surface's friction, restitution or
stiffness, the stones' shape, the rolling model) or an *instrument* assumption (a ``pad``
cause: the pads' frame, lag and capacity); the criticism's second selection path uses the
physical ones only.

Restitution causes are LIGGGHTS *inputs* under ``limitForce on``, which rebound higher than
the input (input 0.165 -> 0.30 measured, LIGGGHTS-NOTES); the plausible ranges below are of
the physical coefficient, so an input at a range's top is if anything too high.

Several values come from handbooks and reviews rather than from a measurement of these
exact pairs (stone on ebonite, on a pad's cover); the ``basis`` says which.  The paper names
the materials (Section 2: ebonite sheet, plexiglass side walls and box, steel frame,
TactArray pads by Pressure Profile Systems) but not the pads' frame rate or cover.
"""

from __future__ import annotations

import math
from dataclasses import dataclass



@dataclass(frozen=True)
class Plausible:
    lo: float | None                 # None: a category (every choice plausible, see note)
    hi: float | None
    basis: str                       # what the range stands on, with the reference keys
    refs: tuple[str, ...] = ()

    def judge(self, value) -> str:
        """``plausible``, ``implausible`` or ``a choice`` (categorical causes)."""
        if self.lo is None or isinstance(value, str) or value is None:
            return "a choice"
        v = float(value)
        return "plausible" if self.lo * (1 - 1e-9) <= v <= self.hi * (1 + 1e-9) else "implausible"

    def describe(self) -> dict:
        return {"range": None if self.lo is None else [self.lo, self.hi], "basis": self.basis,
                "sources": [REFERENCES[r] for r in self.refs]}


REFERENCES = {
    "meguid2017": "Meguid, M.A. et al. (2017) Modeling the impact of a falling rock cluster on "
                  "rigid structures. Int. J. Geomech., doi:10.1061/(ASCE)GM.1943-5622.0001045, "
                  "Section 2 (materials, TactArray pads and their capacities)",
    "zvyagin2022": "Zvyagin, P. (2022) Tactile pressure sensors calibration with the use of high "
                   "pressure zones. Sensors 22(19):7290 (Tekscan I-Scan up to 1000 Hz, 8-bit cells)",
    "gillis2013": "Gillis, K.M. (2013) Tactile pressure sensor calibration methods and data "
                  "analysis for geotechnical centrifuge modeling. MS thesis, Univ. Colorado "
                  "Boulder (high-speed tactile systems to 20,000 samples/s)",
    "pps": "Pressure Profile Systems, TactArray / Conformable TactArray product literature "
           "(capacitive 256-element pads; scan rates of tens to hundreds of frames/s; not "
           "verified against a data sheet here)",
    "dahiya2010": "Dahiya, R.S., Metta, G., Valle, M., Sandini, G. (2010) Tactile sensing - from "
                  "humans to humanoids. IEEE Trans. Robotics 26(1):1-20 (capacitive tactile "
                  "sensors: response of ms to tens of ms, hysteresis)",
    "gao2013": "Gao, Y., Wang, Y.H. (2013) Calibration of tactile pressure sensors for measuring "
               "stress in soils. Geotech. Test. J. 36(4) (creep, pressure dependence)",
    "barton1977": "Barton, N., Choubey, V. (1977) The shear strength of rock joints in theory "
                  "and practice. Rock Mech. 10:1-54 (basic friction angles 25-38 deg)",
    "jang2018": "Jang, H.-S. et al. (2018) Determination of the basic friction angle of rock "
                "surfaces by tilt tests. Rock Mech. Rock Eng. (granite 0.56)",
    "bruce1989": "Bruce, I.G., Cruden, D.M., Eaton, T.M. (1989) Use of a tilting table to "
                 "determine the basic friction angle of hard rock samples. Can. Geotech. J. "
                 "26(3):474-479 (polished plates 0.21-0.29)",
    "grima2011": "Grima, A.P., Wypych, P.W. (2011) Development and validation of calibration "
                 "methods for discrete element modelling. Granular Matter 13:127-132 "
                 "(particle-wall friction on steel and polymers)",
    "handbook_friction": "Engineering handbook compilations of dry sliding friction (rubber on "
                         "rough mineral surfaces 0.6-0.85; stone on wood 0.3-0.6; PMMA 0.3-0.6)",
    "chau2002": "Chau, K.T., Wong, R.H.C., Wu, J.J. (2002) Coefficient of restitution and "
                "rotational motions of rockfall impacts. Int. J. Rock Mech. Min. Sci. 39:69-77",
    "asteriou2018": "Asteriou, P., Tsiambaos, G. (2018) Effect of impact velocity, block mass "
                    "and hardness on the coefficients of restitution for rockfall analysis. "
                    "Int. J. Rock Mech. Min. Sci. 106:41-50",
    "imre2008": "Imre, B., Raebsamen, S., Springman, S.M. (2008) A coefficient of restitution "
                "of rock materials. Computers & Geosciences 34:339-350",
    "durda2011": "Durda, D.D. et al. (2011) Experimental determination of the coefficient of "
                 "restitution for meter-scale granite spheres. Icarus 211:849-855 (0.83 +- 0.06)",
    "wood_handbook": "USDA Forest Products Laboratory (2010) Wood Handbook, FPL-GTR-190 "
                     "(plywood moduli in and across the plies)",
    "pmma": "PMMA data sheets (Young's modulus 2.4-3.3 GPa)",
    "ebonite": "Ebonite (hard rubber): Young's modulus 2-3 GPa (Great Soviet Encyclopedia, "
               "'Ebonites')",
    "johnson1985": "Johnson, K.L. (1985) Contact Mechanics. Cambridge Univ. Press (Hertz "
                   "effective modulus of two bodies)",
    "ai2011": "Ai, J., Chen, J.-F., Rotter, J.M., Ooi, J.Y. (2011) Assessment of rolling "
              "resistance models in discrete element simulations. Powder Technol. 206:269-282",
    "wensrich2012": "Wensrich, C.M., Katterfeld, A. (2012) Rolling friction as a technique for "
                    "modelling particle shape in DEM. Powder Technol. 217:409-417",
}

# Ranges several surfaces share (each cause module says which is its own).
# The stone-surface effective modulus over the stone-stone one, for a thin layer on its
# backing: the Hertz effective modulus (Johnson 1985) of stone (E ~ 50 GPa) on ebonite or
# PMMA (2-3 GPa) is 0.11-0.12 of stone on stone, on plywood across the plies 0.03; a layer
# thinner than the contact radius behaves partly like its backing, so the range runs to 1.
LAYER_STIFFNESS = Plausible(0.03, 1.0, "a 1.5 mm ebonite or PMMA layer (E 2-3 GPa) or plywood "
                            "across the plies (0.3-1 GPa) on a stiffer backing: Hertz ratio "
                            "0.03-0.12 of stone on stone, up to 1 where the backing carries",
                            ("ebonite", "pmma", "wood_handbook", "johnson1985"))
PAD_STIFFNESS = Plausible(0.001, 1.0, "a pad's polymer cover and dielectric (E 3-50 MPa as a "
                          "half-space: 1e-3 of stone on stone) over a rigid wall, up to the "
                          "backing's stiffness for a cover thinner than the contact",
                          ("dahiya2010", "johnson1985"))
PAD_FRICTION = Plausible(0.2, 1.2, "the pad's cover is not named by the paper: a smooth polymer "
                         "film (0.2-0.3), a fabric (0.4-0.6) or an elastomer (0.6-1.2) on stone",
                         ("handbook_friction", "grima2011"))
PAD_RESTITUTION = Plausible(0.1, 0.6, "a compliant cover over a rigid backing (elastomer "
                            "resilience) to a hard polymer", ("asteriou2018", "chau2002"))


def choice(basis: str, refs: tuple[str, ...] = ()) -> Plausible:
    """The plausible "range" of a model choice: every category is a choice, none a value."""
    return Plausible(None, None, basis, refs)


def plausible(cause: str) -> Plausible:
    """The plausible range of ``cause``, as the cause declares it (``causes.Cause.plausible``:
    every registered cause has one, checked when it registers)."""
    from .causes import get_cause         # the catalogue imports this module's ranges

    return get_cause(cause).plausible


def plausible_table() -> dict[str, Plausible]:
    """{cause: its plausible range} for every registered cause."""
    from .causes import REGISTRY

    return {n: c.plausible for n, c in REGISTRY.items()}


def is_physical(cause: str) -> bool:
    """A property of the stones, the surfaces or the contact model, not of the pads (a cause
    whose role is not ``pad``)."""
    from .causes import REGISTRY

    c = REGISTRY.get(cause)
    return c is None or c.role != "pad"


def judge(cause: str, value) -> str:
    """``plausible`` / ``implausible`` / ``a choice`` for an estimate of ``cause``.  The pad
    capacity's estimate is in kPa (the joint grid's unit)."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "a choice"
    return plausible(cause).judge(value)
