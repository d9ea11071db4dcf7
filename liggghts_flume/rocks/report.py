"""Achieved gradation against Table 1."""

from __future__ import annotations

import numpy as np
import pandas as pd

from .cluster import Cluster, build_cluster
from .gradation import gradation_coefficients


def _column(d, counts, masses, density):
    d = np.asarray(d, dtype=float)
    counts = np.asarray(counts, dtype=float)
    masses = np.asarray(masses, dtype=float)
    cu, cc = gradation_coefficients(d, counts, masses)
    return {"n_stones": counts.sum(), "total_mass_kg": masses.sum(), "d_min_cm": 100 * d.min(),
            "d_max_cm": 100 * d.max(), "d_mean_cm": 100 * np.sum(counts * d) / counts.sum(),
            "Cu": cu, "Cc": cc, "volume_m3": masses.sum() / density}


def gradation_report(cluster, seed: int = 1) -> pd.DataFrame:
    """Table 1 next to what was built (rows: quantities; columns: sources).

    ``cluster``: a :class:`Cluster`, or a cluster name (then the "spheres" build of ``seed``).
    Columns: ``table1``; ``stones_d_eq`` - the generator's stones (volume-equivalent diameters);
    ``templates_d_eq`` - the templated cluster LIGGGHTS simulates; ``templates_caliper`` - the same
    stones sized by their plan-view caliper diameter (a + b)/2 (= d_eq for sphere templates), the
    size that Table 1's average diameter is compared with (see :mod:`.gradation`). Table 1's
    volume is a bulk volume; the others are solid volumes.
    """
    if not isinstance(cluster, Cluster):
        cluster = build_cluster(cluster, "spheres", seed)
    spec = cluster.spec
    rho = spec.density_kg_m3
    d = cluster.stone_diameters_m
    ts = cluster.templates
    counts = [t.count for t in ts]
    masses = [t.count * t.mass_kg for t in ts]
    cols = {
        "table1": {"n_stones": spec.n_stones, "total_mass_kg": spec.mass_kg, "d_min_cm": 100 * spec.d_min_m,
                   "d_max_cm": 100 * spec.d_max_m, "d_mean_cm": 100 * spec.mean_diameter_m, "Cu": spec.cu,
                   "Cc": spec.cc, "volume_m3": spec.table_volume_m3 if spec.table_volume_m3 else np.nan},
        "stones_d_eq": _column(d, np.ones_like(d), rho * np.pi / 6 * d ** 3, rho),
        "templates_d_eq": _column([t.d_eq_m for t in ts], counts, masses, rho),
        "templates_caliper": _column([t.caliper_m for t in ts], counts, masses, rho),
    }
    df = pd.DataFrame(cols)
    df.index.name = f"{cluster.name} ({cluster.representation}, seed {cluster.seed})"
    return df
