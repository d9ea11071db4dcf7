"""The noise model of a criticism, in log-force (its fits: ``joint``).

Noise model (per measured cell i, natural log of the force in N):

    y_i  = mean over the cell's tests of log F_measured          (n_i tests, usually 3)
    mu_i = mean over the runs of log F_simulated                (n_runs seeds)
    y_i - mu_i(theta) ~ Normal(0, s_lab^2 / n_i + s_seed^2 * f_i(theta))

``s_lab`` is the scatter of a single test, pooled over every cell of the measured data (each
cell has only 2 degrees of freedom); ``s_seed`` is the scatter of a single run between seeds
(random packings), pooled over the baseline's cells; ``f_i`` is 1/n_runs, the fewest runs of
the grid values a prediction is interpolated between.

The joint fits (``joint``) use it for every cell: the discrepancy test (chi^2 of the
baseline's standardized residuals against chi^2(n cells)), the fits, the held-out scores.
"""

from __future__ import annotations

import math

import numpy as np

from ..scoring import FORCE_FLOOR_N, log_force, rms  # noqa: F401  (one home: scoring.py)


def pooled_variance(groups) -> tuple[float, int]:
    """Pooled sample variance of several groups (each an array) and its degrees of freedom."""
    ss, dof = 0.0, 0
    for g in groups:
        g = np.asarray(g, float)
        g = g[np.isfinite(g)]
        if g.size > 1:
            ss += float(((g - g.mean()) ** 2).sum())
            dof += g.size - 1
    return (ss / dof if dof else math.nan), dof
