"""How a simulated force is scored against a measured one: one home for the force floor and
the log-RMSE, shared by the campaign, the diagnosis and the extended model's validation."""

from __future__ import annotations

import math

import numpy as np

# Forces below this count as this: the log of zero is undefined, and a 16 x 16 tactile pad
# does not resolve less (the paper's smallest test reading is 0.6 N; its smallest cell mean
# 1.6 N).
FORCE_FLOOR_N = 1.0


def log_force(f) -> np.ndarray:
    """Natural log of force (N), floored at FORCE_FLOOR_N."""
    return np.log(np.maximum(np.asarray(f, float), FORCE_FLOOR_N))


def rms(log_ratios) -> float:
    """RMS of the finite values (the log-RMSE of log(simulated / measured) ratios; NaN if
    none is finite)."""
    r = np.asarray(log_ratios, float)
    r = r[np.isfinite(r)]
    return float(np.sqrt(np.mean(r * r))) if r.size else math.nan
