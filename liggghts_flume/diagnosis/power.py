"""What a scenario can see: each cause's largest effect on the measured cells, over the values
it is tried at, in standard errors of a cell's measured mean -- stated before any fit, so that
"no discrepancy" is read against what the scenario could have shown.

The effect of a cause at a value is its prediction minus the baseline's, cell by cell, in log
force, divided by the standard error of the cell's measured mean under the lab's scatter
(sqrt(s_lab^2 / n_tests)); its size is the RMS over the cells.  A run cause is predicted from
variant runs on packings of their own, whose scatter adds to the difference; that part (the
noise floor, sqrt of the mean of s_seed^2 (1/n_variant + 1/n_baseline) / SE^2) is reported and
taken off in quadrature.  A pad cause re-reads the baseline's own runs: no floor.

``MIN_VISIBLE_SE``: on the landing scenario, planted restitutions whose effect was 0.66-1.72 SE
were never found, and every one from 1.90 SE up was (benchmarks/landing_power.csv, 8 draws;
docs/criticism.md, Round 7).  Below it the report says the scenario cannot see the cause.
"""

from __future__ import annotations

import math

import numpy as np

from .stats import Data, Predictions

MIN_VISIBLE_SE = 2.0


def cause_power(p: Predictions, data: Data, *, needs_runs: bool) -> dict:
    """The largest effect of ``p``'s cause over its values (dict: ``effect_se``, ``at``,
    ``noise_floor_se``, ``cells_above_2se``, ``visible``)."""
    se = np.sqrt(data.s2_lab / np.asarray(data.n_tests, float))
    base = p.mu[p.baseline_index]
    n_base = p.n_runs[p.baseline_index]
    best = {"effect_se": 0.0, "at": p.values[p.baseline_index], "noise_floor_se": 0.0,
            "cells_above_2se": 0}
    best_clean = -1.0
    for k, v in enumerate(p.values):
        if k == p.baseline_index:
            continue
        z = (p.mu[k] - base) / se
        rms = float(np.sqrt(np.mean(z ** 2))) if z.size else 0.0
        floor = 0.0
        if needs_runs:
            noise = data.s2_seed * (1.0 / p.n_runs[k] + 1.0 / n_base) / se ** 2
            floor = float(np.sqrt(np.mean(noise))) if z.size else 0.0
        clean = math.sqrt(max(rms ** 2 - floor ** 2, 0.0))
        if clean > best_clean:
            best_clean = clean
            best = {"effect_se": rms, "at": v, "noise_floor_se": floor,
                    "cells_above_2se": int(np.count_nonzero(np.abs(z) > 2.0))}
    best["effect_above_noise_se"] = max(best_clean, 0.0)
    best["visible"] = bool(best["effect_above_noise_se"] >= MIN_VISIBLE_SE)
    return best


def unseen(power: dict[str, dict]) -> list[str]:
    """The causes a scenario cannot see, in the order given."""
    return [c for c, pw in power.items() if not pw["visible"]]
