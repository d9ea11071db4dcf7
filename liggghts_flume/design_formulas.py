"""A published design formula for the force of a granular flow on a rigid barrier.

The hydrodynamic (momentum-flux) formula used in debris-flow and rock-avalanche barrier
design::

    F = alpha * rho * v**2 * h * w

rho: bulk density of the flow (kg/m^3), v: its speed towards the barrier (m/s), h: flow
depth (m), w: width of the barrier hit (m), alpha: the dynamic pressure coefficient, which
lumps everything a steady, fluid-like flow does not (pile-up, stone impacts, the flow's
turning).  Values used in design:

* alpha = 1.5: Hungr, Morgan and Kellerhals (1984), "Quantitative analysis of debris torrent
  hazards for design of remedial measures", Canadian Geotechnical Journal 21(4), 663-677;
* alpha = 2.5 for a rigid barrier: Kwan (2012), "Supplementary technical guidance on design
  of rigid debris-resisting barriers", GEO Report No. 270, Geotechnical Engineering Office,
  Hong Kong.

(Both coefficients are quoted as those sources are cited in the debris-flow literature; check
the source documents before using them in a design.)  ``alpha = 1`` is the momentum flux of
a flow stopped dead: a lower bound of the mean force, with no impact peaks at all.

The DEM gives the formula its inputs from the simulated flow (:mod:`.sweep.rows`): the
product ``rho * h * w`` is the flow's mass per unit length along the flow, measured as the
stones' mass in a window just upstream of the wall divided by the window's length, and
``v**2`` is the mass-weighted mean square of their velocity towards the wall; the depth h
and the bulk density are reported beside them.
"""

from __future__ import annotations

from .errors import check_positive, check_range

HUNGR_1984_ALPHA = 1.5
KWAN_2012_ALPHA = 2.5
FORMULA_REFERENCES = {
    "hungr1984": ("Hungr, Morgan & Kellerhals (1984), Can. Geotech. J. 21(4) 663-677",
                  HUNGR_1984_ALPHA),
    "kwan2012": ("Kwan (2012), GEO Report No. 270, Hong Kong", KWAN_2012_ALPHA),
}


def hydrodynamic_force_N(alpha: float, bulk_density_kg_m3: float, speed_m_s: float,
                         depth_m: float, width_m: float) -> float:
    """F = alpha rho v^2 h w (N)."""
    check_range("alpha", alpha, 0.0, 10.0, lo_open=True)
    check_positive("bulk_density_kg_m3", bulk_density_kg_m3, "kg/m^3")
    check_range("speed_m_s", speed_m_s, 0.0, 100.0, unit="m/s")
    check_positive("depth_m", depth_m, "m")
    check_positive("width_m", width_m, "m")
    return alpha * bulk_density_kg_m3 * speed_m_s ** 2 * depth_m * width_m


def hydrodynamic_force_from_flux_N(alpha: float, mass_per_length_kg_m: float,
                                   mean_square_speed_m2_s2: float) -> float:
    """The same formula with rho h w = mass per unit length (kg/m) and v^2 its mean square."""
    check_range("alpha", alpha, 0.0, 10.0, lo_open=True)
    check_range("mass_per_length_kg_m", mass_per_length_kg_m, 0.0, None, unit="kg/m")
    check_range("mean_square_speed_m2_s2", mean_square_speed_m2_s2, 0.0, None, unit="m^2/s^2")
    return alpha * mass_per_length_kg_m * mean_square_speed_m2_s2
