"""Stone sizes with an exact count, an exact mass and Table 1's gradation.

Which diameter is matched
-------------------------
The generator works in **volume-equivalent diameters** ``d_eq`` (the sphere of the stone's volume),
because mass is what the experiments fix: ``sum(rho * pi/6 * d_eq**3)`` equals the Table 1 mass
exactly. All ``d_eq`` lie in Table 1's 3.0-9.0 cm range, and Cu = D60/D10 and Cc = D30^2/(D10*D60)
of the mass-passing curve of ``d_eq`` equal Table 1's values (to 1e-9).

Table 1's *average* diameter (5.1 / 5.3 cm) cannot be a mean ``d_eq``: the mean stone volume caps
it at 4.80 / 4.59 cm and the spread lowers it further (about 4.5 / 4.35 cm here). It is compared,
not matched, as a caliper size of the shaped stones: the plan-view diameter ``(a + b) / 2`` of a
stone lying on its flat face (long axis a, intermediate axis b of its principal-frame bounding box),
which is what one measures on a photograph such as the paper's Fig. 2. For rounded river gravel
(b/a ~ 0.75, c/b ~ 0.7) that is about 1.15-1.35 d_eq (mean 5.6 / 5.4 cm for seed 1). Cu and Cc are ratios, so they are the same for
any size measure proportional to ``d_eq``; :func:`..report.gradation_report` lists the mean of
``d_eq``, of the caliper size and Table 1's value side by side.

Mass-passing curve
------------------
For stones of sizes ``d_i`` (sorted) and masses ``m_i`` the curve passes through
``(d_i, (M_<i + m_i / 2) / M)`` (mid-step plotting position) and is interpolated linearly in
``log d``; ``D_p`` is read from it (clamped at the smallest and largest stone).

Method
------
1. A target curve, piecewise linear in log d through D10, D30, D60 from (Cu, Cc), is extended
   linearly to 0 % and 100 %; its number density (mass density / d^3) is sampled by stratified
   quantiles ``(i + U_i)/N`` with seeded jitter ``U_i``.
2. A two-slope transform of log d about the sample's D30 is solved (least squares) so that the
   sample's Cu and Cc are exact; a common scale then makes the mass exact (Cu, Cc are scale-free).
3. A draw that leaves the 3-9 cm range is discarded and the next seeded draw is used.
"""

from __future__ import annotations

import math
import warnings
import zlib

import numpy as np
from scipy.optimize import least_squares

from ..errors import FlumeInputError, check_int
from .spec import ClusterSpec, cluster_spec

CU_CC_TOL = 1e-9     # relative tolerance the fit reaches on Cu and Cc
_MAX_DRAWS = 60


def rng_for(seed: int, *tags) -> np.random.Generator:
    """A generator for one purpose: independent streams from one user seed."""
    key = [int(seed)] + [zlib.crc32(str(t).encode()) for t in tags]
    return np.random.default_rng(key)


def passing_diameter(d, p, counts=None, masses=None):
    """D_p of the mass-passing curve of stones ``d`` (repeated ``counts`` times).

    Each entry weighs ``counts * d**3`` unless ``masses`` (total mass per entry) is given, e.g.
    when ``d`` is a caliper size rather than d_eq.
    """
    d = np.asarray(d, dtype=float).ravel()
    c = np.ones_like(d) if counts is None else np.asarray(counts, dtype=float).ravel()
    m = c * d ** 3 if masses is None else np.asarray(masses, dtype=float).ravel()
    order = np.argsort(d, kind="stable")
    d, m = d[order], m[order]
    f = (np.cumsum(m) - m / 2.0) / m.sum()
    return np.exp(np.interp(p, f, np.log(d)))


def gradation_coefficients(d, counts=None, masses=None) -> tuple[float, float]:
    """(Cu, Cc) = (D60/D10, D30^2/(D10*D60)) of the mass-passing curve."""
    d10, d30, d60 = passing_diameter(d, [0.1, 0.3, 0.6], counts, masses)
    return float(d60 / d10), float(d30 ** 2 / (d10 * d60))


def _log_spans(cu: float, cc: float) -> tuple[float, float]:
    """(ln D30/D10, ln D60/D30) implied by Cu and Cc."""
    return (math.log(cu) + math.log(cc)) / 2.0, (math.log(cu) - math.log(cc)) / 2.0


def _sample(n: int, cu: float, cc: float, rng: np.random.Generator) -> np.ndarray:
    lo, hi = _log_spans(cu, cc)
    if lo <= 0 or hi <= 0:
        raise FlumeInputError("cc", cc, f"Cc in (1/Cu, Cu) = ({1 / cu:.3g}, {cu:.3g}) so that D10 < D30 < D60")
    fx = np.array([0.0, 0.1, 0.3, 0.6, 1.0])
    lx = np.array([-1.5 * lo, -lo, 0.0, hi, hi * (1.0 + 4.0 / 3.0)])
    xs = np.linspace(lx[0], lx[-1], 4001)
    dens = np.gradient(np.interp(xs, lx, fx), xs) * np.exp(-3.0 * xs)
    cdf = np.concatenate([[0.0], np.cumsum(0.5 * (dens[1:] + dens[:-1]) * np.diff(xs))])
    u = (np.arange(n) + rng.uniform(size=n)) / n
    return np.exp(np.interp(u, cdf / cdf[-1], xs))


def fit_gradation(d, counts, cu: float, cc: float, mass_kg: float, density: float) -> np.ndarray | None:
    """Sizes close to ``d`` with exactly (Cu, Cc) and the total mass; None if the fit fails."""
    d = np.asarray(d, dtype=float)
    counts = np.asarray(counts, dtype=float)
    x0 = np.log(d)
    lo, hi = _log_spans(cu, cc)
    pivot = math.log(passing_diameter(d, 0.3, counts))

    def transform(p):
        return np.where(x0 < pivot, pivot + (x0 - pivot) * p[0], pivot + (x0 - pivot) * p[1])

    def residual(p):
        d10, d30, d60 = passing_diameter(np.exp(transform(p)), [0.1, 0.3, 0.6], counts)
        return [math.log(d30 / d10) - lo, math.log(d60 / d30) - hi]

    sol = least_squares(residual, [1.0, 1.0], bounds=([0.05, 0.05], [20.0, 20.0]),
                        xtol=1e-15, ftol=1e-15, gtol=1e-15)
    out = np.exp(transform(sol.x))
    out *= (mass_kg / (density * math.pi / 6.0 * np.sum(counts * out ** 3))) ** (1.0 / 3.0)
    got_cu, got_cc = gradation_coefficients(out, counts)
    if abs(got_cu / cu - 1) > CU_CC_TOL or abs(got_cc / cc - 1) > CU_CC_TOL:
        return None
    return out


def generate_stone_sizes(spec: ClusterSpec | str, seed: int = 1) -> np.ndarray:
    """Volume-equivalent diameters (m, ascending) of the cluster's stones.

    Exact count, exact mass at ``spec.density_kg_m3``, all in [d_min, d_max], Cu and Cc of the
    mass-passing curve equal to the spec's (see the module docstring for the diameter choice).
    Reduced clusters of fewer than 3 stones cannot carry a gradation: they get the seeded sample
    scaled to the mass (1 stone: the mean-volume sphere); so does, with a warning, a spec whose
    gradation no draw could fit.
    """
    spec = cluster_spec(spec)
    seed = check_int("seed", seed, 0)
    if spec.stone_diameters_m is not None:      # the stones were given, not generated
        return np.sort(np.asarray(spec.stone_diameters_m, dtype=float))
    rng = rng_for(seed, "gradation", spec.name)
    first = None
    for _ in range(_MAX_DRAWS if spec.n_stones >= 3 else 0):
        d = _sample(spec.n_stones, spec.cu, spec.cc, rng)
        first = d if first is None else first
        d = fit_gradation(d, np.ones(spec.n_stones), spec.cu, spec.cc, spec.mass_kg, spec.density_kg_m3)
        if d is not None and d.min() >= spec.d_min_m and d.max() <= spec.d_max_m:
            return np.sort(d)
    if first is None:
        first = _sample(spec.n_stones, spec.cu, spec.cc, rng)
    d = np.sort(first) * (spec.mass_kg / (spec.density_kg_m3 * math.pi / 6.0 * np.sum(first ** 3))) ** (1 / 3)
    if d.min() < spec.d_min_m or d.max() > spec.d_max_m:
        raise FlumeInputError(
            "spec", spec.name,
            f"a gradation reachable with {spec.n_stones} stones of {spec.mass_kg:g} kg, Cu {spec.cu:g}, "
            f"Cc {spec.cc:g} inside [{spec.d_min_m:g}, {spec.d_max_m:g}] m")
    if spec.n_stones >= 3:
        warnings.warn(f"{spec.name}: no draw matched Cu {spec.cu:g} and Cc {spec.cc:g}; sizes only match "
                      f"count and mass", stacklevel=2)
    return d
