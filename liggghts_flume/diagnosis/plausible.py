"""What each cause's value may physically be: the *plausible* range, with its source.

Every cause has two ranges.  The *searched* range (on the cause: ``Cause.lo/hi`` or the
joint grid's nodes) is wide so that a fit can close inside it.  The *plausible* range here
is what the instrument or the material can be, from a cited source.  An estimate outside it
is flagged ``implausible``: the fit is absorbing another error, not measuring the property
(``flume adopt`` refuses such a model unless told ``--allow-implausible``).

A cause is *physical* (contact law, a surface's friction, restitution or stiffness, the
stones' shape, the rolling model) or an *instrument* assumption (the pads' frame, lag and
capacity); the criticism's second selection path uses the physical ones only.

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

# The stone-surface effective modulus over the stone-stone one, for a thin layer on its
# backing: the Hertz effective modulus (Johnson 1985) of stone (E ~ 50 GPa) on ebonite or
# PMMA (2-3 GPa) is 0.11-0.12 of stone on stone, on plywood across the plies 0.03; a layer
# thinner than the contact radius behaves partly like its backing, so the range runs to 1.
_LAYER_STIFFNESS = Plausible(0.03, 1.0, "a 1.5 mm ebonite or PMMA layer (E 2-3 GPa) or plywood "
                             "across the plies (0.3-1 GPa) on a stiffer backing: Hertz ratio "
                             "0.03-0.12 of stone on stone, up to 1 where the backing carries",
                             ("ebonite", "pmma", "wood_handbook", "johnson1985"))
_PAD_STIFFNESS = Plausible(0.001, 1.0, "a pad's polymer cover and dielectric (E 3-50 MPa as a "
                           "half-space: 1e-3 of stone on stone) over a rigid wall, up to the "
                           "backing's stiffness for a cover thinner than the contact",
                           ("dahiya2010", "johnson1985"))
_PAD_FRICTION = Plausible(0.2, 1.2, "the pad's cover is not named by the paper: a smooth polymer "
                          "film (0.2-0.3), a fabric (0.4-0.6) or an elastomer (0.6-1.2) on stone",
                          ("handbook_friction", "grima2011"))
_PAD_RESTITUTION = Plausible(0.1, 0.6, "a compliant cover over a rigid backing (elastomer "
                             "resilience) to a hard polymer", ("asteriou2018", "chau2002"))

PLAUSIBLE: dict[str, Plausible] = {
    # --- the instrument ----------------------------------------------------------------
    "sensor_scan_rate": Plausible(10.0, 1000.0, "capacitive and resistive tactile arrays of the "
                                  "2010s scan 256-element pads at tens to hundreds of frames/s; "
                                  "Tekscan I-Scan to 1000 Hz, high-speed systems to 20 kHz; the "
                                  "paper gives no rate", ("pps", "zvyagin2022", "gillis2013")),
    "sensor_window": Plausible(0.001, 0.1, "a frame integrates at most its own period: 10-1000 "
                               "frames/s is 1-100 ms", ("pps", "zvyagin2022")),
    "sensor_response_time": Plausible(0.0, 0.05, "the compliant dielectric of a capacitive "
                                      "tactile cell responds in ms to tens of ms",
                                      ("dahiya2010", "gao2013")),
    "sensor_capacity": Plausible(345.0, 700.0, "a cell reads linearly to its rated full scale "
                                 "(345 kPa on the wall, 138 kPa on the landing pads) and clips "
                                 "near 1-2 times it", ("meguid2017", "zvyagin2022")),
    # --- the stones and every surface -----------------------------------------------------
    "friction": Plausible(0.3, 0.9, "stone on the flume's materials (ebonite, PMMA, plywood, "
                          "steel): 0.3-0.9", ("handbook_friction", "grima2011", "barton1977")),
    "restitution": Plausible(0.1, 0.85, "rock impacts: apparent 0.3-0.6 in rockfall tests, the "
                             "material's 0.6-0.85", ("chau2002", "asteriou2018", "imre2008",
                                                     "durda2011")),
    "rolling_friction": Plausible(0.0, 0.3, "0.05-0.3 for spheres that stand in for shape; 0-0.1 "
                                  "for shaped particles", ("ai2011", "wensrich2012")),
    "sheet_friction": Plausible(0.45, 0.9, "stone on hard rubber (ebonite), with the perforations' "
                                "edges", ("handbook_friction",)),
    "sheet_restitution": Plausible(0.3, 0.65, "stone on a thin ebonite layer over its backing",
                                   ("asteriou2018", "imre2008")),
    "sheet_stiffness": _LAYER_STIFFNESS,
    "bed_friction": Plausible(0.35, 0.7, "stone on plywood (the chute's floor, assumed: the paper "
                              "does not name it)", ("handbook_friction",)),
    "bed_restitution": Plausible(0.3, 0.6, "stone on plywood", ("asteriou2018",)),
    "bed_stiffness": _LAYER_STIFFNESS,
    "sidewalls_friction": Plausible(0.3, 0.6, "stone on PMMA", ("handbook_friction", "grima2011")),
    "sidewalls_restitution": Plausible(0.45, 0.8, "stone on a PMMA sheet", ("asteriou2018",)),
    "sidewalls_stiffness": Plausible(0.1, 1.0, "PMMA (2.4-3.3 GPa): Hertz ratio 0.12, to 1 on its "
                                     "frame", ("pmma", "johnson1985")),
    "box_friction": Plausible(0.3, 0.6, "stone on PMMA", ("handbook_friction", "grima2011")),
    "box_restitution": Plausible(0.45, 0.8, "stone on a PMMA sheet", ("asteriou2018",)),
    "box_stiffness": Plausible(0.1, 1.0, "PMMA", ("pmma", "johnson1985")),
    "runout_friction": Plausible(0.35, 1.2, "the run-out floor (plywood, 0.35-0.7) with its "
                                 "landing pads' covers (to 1.2)", ("handbook_friction",)),
    "runout_restitution": Plausible(0.1, 0.6, "plywood and the pads' covers",
                                    ("asteriou2018", "chau2002")),
    "runout_stiffness": _LAYER_STIFFNESS,
    "landing_pads_friction": _PAD_FRICTION,
    "landing_pads_restitution": _PAD_RESTITUTION,
    "landing_pads_stiffness": _PAD_STIFFNESS,
    "wall_pad_friction": _PAD_FRICTION,
    "wall_pad_restitution": _PAD_RESTITUTION,
    "wall_pad_stiffness": _PAD_STIFFNESS,
    "frame_friction": Plausible(0.3, 0.6, "stone on steel", ("grima2011", "handbook_friction")),
    "frame_restitution": Plausible(0.5, 0.85, "stone on steel", ("asteriou2018", "imre2008")),
    "frame_stiffness": Plausible(0.5, 1.0, "steel is stiffer than rock (Hertz ratio 1.6); the "
                                 "ratio is capped at the stones' own 1", ("johnson1985",)),
    # --- model choices ------------------------------------------------------------------
    "shape": Plausible(None, None, "a modelling choice: spheres or clumps", ()),
    "bed": Plausible(None, None, "a modelling choice: the perforated sheet or a smooth bed", ()),
    "contact_law": Plausible(None, None, "a modelling choice: linear (the paper's) or Hertz, "
                             "each at its own calibration", ()),
    "rolling_model": Plausible(None, None, "a modelling choice, each at its own calibration",
                               ("ai2011",)),
    "clump_resolution": Plausible(None, None, "a modelling choice: spheres per clump", ()),
    "stiffness_mapping": Plausible(None, None, "a modelling choice", ()),
    "stone_shape": Plausible(None, None, "a modelling choice: the clumps' generated stones "
                             "(rounded-v1, or the heap-calibrated faceted-v1), each at its own "
                             "calibration", ()),
}

INSTRUMENT_CAUSES = frozenset({"sensor_scan_rate", "sensor_window", "sensor_response_time",
                               "sensor_capacity"})


def plausible(cause: str) -> Plausible:
    """The plausible range of ``cause`` (every registered cause has one: a test checks)."""
    if cause not in PLAUSIBLE:
        from ..errors import FlumeInputError

        raise FlumeInputError("cause", cause, f"one of {', '.join(PLAUSIBLE)}")
    return PLAUSIBLE[cause]


def is_physical(cause: str) -> bool:
    """A property of the stones, the surfaces or the contact model, not of the pads."""
    return cause not in INSTRUMENT_CAUSES


def judge(cause: str, value) -> str:
    """``plausible`` / ``implausible`` / ``a choice`` for an estimate of ``cause``.  The pad
    capacity's estimate is in kPa (the joint grid's unit)."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "a choice"
    return plausible(cause).judge(value)
