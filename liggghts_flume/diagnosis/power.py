"""What a scenario can see: each cause's largest effect on the measured cells, over the values
it is searched at, in standard errors of a cell's measured mean -- stated before any fit, so
that "nothing selected" is read against what the scenario could have shown.

The effect of a cause at a value is the joint model's prediction with the cause at that value
minus the baseline's (``joint.Model``, from the features table), cell by cell, in log force,
divided by the standard error of the cell's measured mean under the lab's scatter
(sqrt(s_lab^2 / n_tests)); its size is the RMS over the cells the value predicts.  A run cause
(and the stone shape) is predicted from variant runs on packings of their own, whose scatter
adds to the difference; that part (the noise floor, sqrt of the mean of
s_seed^2 (1/n_variant + 1/n_baseline) / SE^2) is reported and taken off in quadrature.  A pad
cause re-reads the baseline's own runs: no floor.

``MIN_VISIBLE_SE``: on the landing scenario, planted restitutions whose effect was 0.66-1.72 SE
were never found, and every one from 1.90 SE up was (benchmarks/landing_power.csv, 8 draws;
docs/criticism.md, Round 7).  Below it the report says the scenario cannot see the cause.
"""

from __future__ import annotations

import math

import numpy as np

from . import joint

MIN_VISIBLE_SE = 2.0


def cause_power(data: joint.CellData, name: str, shape: str = "spheres") -> dict:
    """The largest effect of cause ``name`` over its searched values, the stones as ``shape``
    (dict: ``effect_se``, ``at``, ``noise_floor_se``, ``effect_above_noise_se``,
    ``cells_above_2se``, ``visible``)."""
    se = np.sqrt(data.s2_lab / data.cells["n_tests"].to_numpy(float))
    mu0, n0 = joint.Model((), shape=shape).predict(data, [{}])
    m = joint.Model((name,), shape=shape)
    pts = m.points(data)
    mu, n = m.predict(data, pts)
    base = joint.baseline_x(data, name, shape)
    own_runs = joint.is_run_cause(name) or name == "shape"
    best = {"effect_se": 0.0, "at": None, "noise_floor_se": 0.0, "cells_above_2se": 0}
    best_key = (-1.0, -1.0)
    for k, p in enumerate(pts):
        if base is not None and p[name] == base:
            continue
        ok = np.isfinite(mu[k]) & np.isfinite(mu0[0])
        if not ok.any():
            continue
        z = (mu[k][ok] - mu0[0][ok]) / se[ok]
        rms = float(np.sqrt(np.mean(z ** 2)))
        floor = 0.0
        if own_runs:
            noise = data.s2_seed * (1.0 / np.maximum(n[k][ok], 1.0)
                                    + 1.0 / np.maximum(n0[0][ok], 1.0)) / se[ok] ** 2
            floor = float(np.sqrt(np.mean(noise)))
        clean = math.sqrt(max(rms ** 2 - floor ** 2, 0.0))
        if (clean, rms) > best_key:       # inside the noise everywhere: the largest raw effect
            best_key = (clean, rms)
            v = p[name]
            best = {"effect_se": rms,
                    "at": v if joint.is_discrete(name) else joint.from_x(name, v),
                    "noise_floor_se": floor,
                    "cells_above_2se": int(np.count_nonzero(np.abs(z) > 2.0))}
    best["effect_above_noise_se"] = max(best_key[0], 0.0)
    best["visible"] = bool(best["effect_above_noise_se"] >= MIN_VISIBLE_SE)
    return best


def unseen(power: dict[str, dict]) -> list[str]:
    """The causes a scenario cannot see, in the order given."""
    return [c for c, pw in power.items() if not pw["visible"]]
