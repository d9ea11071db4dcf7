"""Fits of a sweep: the monotone fit of an output against an input and where it crosses a
target."""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import isotonic_regression

from ..errors import NotBracketed


def monotone(y, increasing: bool = True, weights=None):
    """The closest monotone sequence to ``y`` (weighted least squares, ``weights`` e.g. the
    number of heaps behind each mean): scipy's isotonic regression."""
    y = np.asarray(y, float)
    w = None if weights is None else np.asarray(weights, float)
    return isotonic_regression(y, weights=w, increasing=increasing).x


def crossing(x, y, target: float, *, increasing: bool, weights=None) -> float:
    """The x where the monotone fit of y(x) crosses ``target`` (linear between points);
    NaN if the sweep does not bracket it."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    w = np.ones(len(x)) if weights is None else np.asarray(weights, float)
    order = np.argsort(x, kind="stable")
    x, y, w = x[order], y[order], w[order]
    ok = np.isfinite(y)
    x, y, w = x[ok], y[ok], w[ok]
    if len(x) < 2:
        return math.nan
    m = monotone(y, increasing, w)
    s = (m - target) * (1 if increasing else -1)
    for i in range(len(x) - 1):
        if s[i] == 0:
            return float(x[i])
        if s[i] < 0 <= s[i + 1] and m[i + 1] != m[i]:
            return float(x[i] + (target - m[i]) * (x[i + 1] - x[i]) / (m[i + 1] - m[i]))
    return math.nan


def secant(points, target: float, *, increasing: bool, lo: float, hi: float) -> float:
    """Next input from all points so far, (input, output) or (input, output, weight): the
    crossing of their (weighted) monotone fit."""
    pts = sorted(p if len(p) == 3 else (p[0], p[1], 1.0) for p in points)
    xs, ys, ws = zip(*pts)
    x = crossing(xs, ys, target, increasing=increasing, weights=ws)
    if not math.isfinite(x):
        raise NotBracketed(f"the sweep does not bracket the target {target:g}: outputs "
                         f"{[round(v, 4) for v in ys]} at {[round(v, 4) for v in xs]}")
    return float(min(max(x, lo), hi))


def interp(points, x: float) -> float:
    """Linear interpolation of (input, output) points at ``x``; NaN outside them."""
    xs, ys = zip(*sorted(points))
    if not xs[0] <= x <= xs[-1]:
        return math.nan
    return float(np.interp(x, xs, ys))
