"""The statistics of a diagnosis, in log-force.

Noise model (per measured cell i, natural log of the force in N):

    y_i  = mean over the cell's tests of log F_measured          (n_i tests, usually 3)
    mu_i = mean over the runs of log F_simulated                (n_runs seeds)
    y_i - mu_i(theta) ~ Normal(0, s_lab^2 / n_i + s_seed^2 * f_i(theta))

``s_lab`` is the scatter of a single test, pooled over every cell of the measured data (each
cell has only 2 degrees of freedom); ``s_seed`` is the scatter of a single run between seeds
(random packings), pooled over the baseline's cells; ``f_i`` is 1/n_runs at a grid value and
the interpolation's sum of squared weights over n_runs between grid values.

* discrepancy: chi^2 = sum of squared standardized baseline residuals against chi^2(n cells);
* fit: each cause's parameter from the likelihood exp(-chi^2/2) on a fine scan of its
  interpolated predictions (flat prior in the parameter, or its log): the mean and the
  2.5-97.5 % quantiles; AIC = chi^2_min + 2 (one parameter; the baseline has 0);
* held out: the parameter is fitted on one fold of cells and scored on the other (and back);
  the score is the held-out RMS of log residuals;
* gain: held-out RMS of the baseline minus that of the extended model, with a bootstrap
  (cells resampled within folds, the fit repeated) 95 % interval.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy import optimize, stats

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


@dataclass
class Predictions:
    """A cause's predictions at its grid values: ``mu`` (values x cells) of mean log force
    and ``n_runs`` (values x cells)."""

    cause: str
    kind: str                      # continuous | categorical
    values: list
    mu: np.ndarray
    n_runs: np.ndarray
    log_scale: bool = False
    baseline_index: int = 0

    def __post_init__(self):
        self.mu = np.asarray(self.mu, float)
        self.n_runs = np.asarray(self.n_runs, float)
        if self.kind == "continuous":
            order = np.argsort(np.asarray(self.values, float))
            base = self.values[self.baseline_index]
            self.values = [float(self.values[k]) for k in order]
            self.mu, self.n_runs = self.mu[order], self.n_runs[order]
            self.baseline_index = self.values.index(float(base))

    # --- continuous: x is the parameter, or its log ------------------------------------
    def _x(self, v):
        v = np.asarray(v, float)
        return np.log(np.maximum(v, 1e-12)) if self.log_scale else v

    @property
    def bounds(self) -> tuple[float, float]:
        return float(self.values[0]), float(self.values[-1])

    def at(self, value, cells=slice(None)) -> tuple[np.ndarray, np.ndarray]:
        """(mean log force, variance factor f) at ``value`` for ``cells``."""
        if self.kind == "categorical":
            k = self.values.index(value)
            return self.mu[k, cells], 1.0 / self.n_runs[k, cells]
        xs = self._x(self.values)
        x = float(np.clip(self._x(value), xs[0], xs[-1]))
        j = int(np.clip(np.searchsorted(xs, x, side="right") - 1, 0, len(xs) - 2)) \
            if len(xs) > 1 else 0
        if len(xs) == 1:
            return self.mu[0, cells], 1.0 / self.n_runs[0, cells]
        w = (x - xs[j]) / (xs[j + 1] - xs[j])
        mu = (1 - w) * self.mu[j, cells] + w * self.mu[j + 1, cells]
        f = (1 - w) ** 2 / self.n_runs[j, cells] + w ** 2 / self.n_runs[j + 1, cells]
        return mu, f

    def candidates(self, n_scan: int = 241) -> list:
        """Values to scan: the categories, or a fine grid (which includes every grid value)."""
        if self.kind == "categorical":
            return list(self.values)
        xs = self._x(self.values)
        fine = np.unique(np.concatenate([np.linspace(xs[0], xs[-1], n_scan), xs]))
        return list(np.exp(fine) if self.log_scale else fine)


@dataclass
class Data:
    """The measured cells and the two variances of the noise model."""

    y: np.ndarray                   # mean log measured force per cell
    n_tests: np.ndarray
    s2_lab: float                   # pooled single-test variance (log)
    s2_seed: float                  # pooled single-run seed variance (log)
    folds: np.ndarray               # fold label per cell (held-out scoring)

    def var(self, f, cells=slice(None)) -> np.ndarray:
        return self.s2_lab / self.n_tests[cells] + self.s2_seed * np.asarray(f, float)


def chi2(data: Data, p: Predictions, value, cells=slice(None)) -> float:
    mu, f = p.at(value, cells)
    r = data.y[cells] - mu
    return float(np.sum(r * r / data.var(f, cells)))


def rms_residual(data: Data, p: Predictions, value, cells) -> np.ndarray:
    mu, _ = p.at(value, cells)
    return data.y[cells] - mu


@dataclass
class Fit:
    estimate: object
    chi2_min: float
    ci: list | None
    profile: list = field(default_factory=list)       # [(value, chi2), ...]


def fit(data: Data, p: Predictions, cells=slice(None), *, profile: bool = False) -> Fit:
    """Fit one cause's parameter on ``cells``.

    Categorical: the category of least chi^2.  Continuous: the likelihood exp(-chi^2/2) on a
    fine scan of the search coordinate (the parameter, or its log) with a flat prior there;
    the estimate is its mean and the interval its 2.5-97.5 % quantiles.  The mean, not the
    minimum: where the predictions saturate (stones that stop before the wall whatever the
    rolling friction above ~0.45) the likelihood is flat and its minimum lands anywhere on the
    plateau.  ``chi2_min`` is the scan's minimum refined by ``minimize_scalar`` (for AIC).
    """
    cand = p.candidates()
    vals = np.array([chi2(data, p, v, cells) for v in cand])
    k = int(np.argmin(vals))
    best, best_chi2 = cand[k], float(vals[k])
    if p.kind == "categorical":
        return Fit(best, best_chi2, None, list(zip(cand, vals.tolist())) if profile else [])
    if len(cand) > 2:
        lo, hi = cand[max(k - 1, 0)], cand[min(k + 1, len(cand) - 1)]
        if hi > lo:
            to_v = math.exp if p.log_scale else float
            r = optimize.minimize_scalar(
                lambda x: chi2(data, p, to_v(x), cells),
                bounds=((math.log(lo), math.log(hi)) if p.log_scale else (lo, hi)),
                method="bounded", options={"xatol": 1e-5})
            best_chi2 = min(best_chi2, float(r.fun))
    x = p._x(cand)
    w = np.exp(-0.5 * (vals - vals.min()))
    dx = np.gradient(x) if x.size > 1 else np.ones(1)
    mass = w * dx
    mass = mass / mass.sum()
    cdf = np.cumsum(mass)
    mean_x = float(np.sum(mass * x))
    q = [float(x[min(np.searchsorted(cdf, a), x.size - 1)]) for a in (0.025, 0.975)]
    back = (lambda v: float(math.exp(v))) if p.log_scale else float
    return Fit(back(mean_x), best_chi2, [back(q[0]), back(q[1])],
               list(zip(cand, vals.tolist())) if profile else [])


def discrepancy(data: Data, baseline: Predictions) -> dict:
    """Chi^2 test of the baseline against the measured cells."""
    c2 = chi2(data, baseline, baseline.values[baseline.baseline_index])
    n = int(data.y.size)
    return {"statistic": c2, "dof": n, "p_value": float(stats.chi2.sf(c2, n))}


def held_out(data: Data, p: Predictions, folds=None) -> tuple[np.ndarray, list]:
    """Residuals of every cell predicted with the parameter fitted on the other folds."""
    labels = data.folds if folds is None else folds
    res = np.full(data.y.size, np.nan)
    fits = []
    for lab in np.unique(labels):
        test = np.nonzero(labels == lab)[0]
        train = np.nonzero(labels != lab)[0]
        if not train.size:
            continue
        ft = fit(data, p, train)
        res[test] = rms_residual(data, p, ft.estimate, test)
        fits.append({"held_out": lab if not isinstance(lab, np.generic) else lab.item(),
                     "estimate": ft.estimate})
    return res, fits



def bootstrap_gain(data: Data, baseline: Predictions, p: Predictions, *, n_boot: int = 400,
                   seed: int = 0) -> list[float]:
    """95 % interval of held-out RMS(baseline) - RMS(extended), cells resampled in folds."""
    rng = np.random.default_rng(seed)
    b0 = baseline.values[baseline.baseline_index]
    gains = []
    labels = np.unique(data.folds)
    for _ in range(n_boot):
        idx = np.concatenate([rng.choice(np.nonzero(data.folds == lab)[0],
                                         size=int(np.sum(data.folds == lab)))
                              for lab in labels])
        d = Data(data.y[idx], data.n_tests[idx], data.s2_lab, data.s2_seed, data.folds[idx])
        pb = Predictions(p.cause, p.kind, list(p.values), p.mu[:, idx], p.n_runs[:, idx],
                         p.log_scale, p.baseline_index)
        bb = Predictions(baseline.cause, baseline.kind, list(baseline.values),
                         baseline.mu[:, idx], baseline.n_runs[:, idx], baseline.log_scale,
                         baseline.baseline_index)
        before = rms(rms_residual(d, bb, b0, slice(None)))
        after = rms(held_out(d, pb)[0])
        gains.append(before - after)
    lo, hi = np.nanpercentile(gains, [2.5, 97.5])
    return [float(lo), float(hi)]
