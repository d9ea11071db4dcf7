"""Several causes at once: joint fits on the features table and a forward selection.

A *model* is the baseline with some causes switched on.  Its prediction for a measured cell is
the mean over seeds of log sensed peak, read from the features table (``features.py``) on
the grid of pad models and interpolated linearly in the log of each continuous parameter; a
categorical cause (the stone shape) picks the runs.  The noise model is ``stats``'s: each
cell's residual has variance s_lab^2/n_tests + s_seed^2/n_runs.

Fits scan the joint grid of the free parameters (each axis refined 4x between its nodes) and
summarize the likelihood exp(-chi^2/2) with a flat prior in each search coordinate: the
estimate of a continuous parameter is its marginal posterior mean, the interval the 2.5-97.5 %
quantiles.  A search *closes* when the profile chi^2 at both ends of the range is at least
3.84 above the minimum (the 95 % likelihood-ratio bound); otherwise the report says which end
is open.

Forward selection (issue 15): from the baseline, add the cause whose joint refit lowers the
held-out log-RMSE most (parameters fitted on one cluster, judged on the other, and back), keep
it if the bootstrap interval of the gain excludes 0, and stop at three causes or at the first
gain whose interval includes 0.  A candidate whose search is open at both ends of its range in
the joint refit, or whose profile chi^2 at its baseline value is within 3.84 of the minimum
(the data do not tell it from the baseline), is passed over at that step and listed as not
located, whatever its held-out gain.  When no single cause is kept, a lookahead tries pairs of
the best single options (``_pair_step``): two causes that mask each other are kept together if
the pair's gain excludes 0 and the pair beats each of them alone.  The bootstrap is paired: the cells are resampled within folds
and both models' held-out residuals are scored on the same resample (the held-out fits are not
repeated per resample: a refit on a resample of 21 cells with up to three parameters swung
the gain's interval below 0 for planted effects the full fit recovers).  A kept cause must
also stay located with any one cell left out (``located_without_one_cell``).  A
candidate whose held-out score is within the bootstrap spread of the winner's is reported as
a tie.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

import numpy as np
import pandas as pd
from scipy.interpolate import RegularGridInterpolator

from ..errors import FlumeInputError
from ..scoring import log_force, rms  # one RMS of log residuals for both rounds
from . import features as F
from .causes import REGISTRY, features_columns

CHI2_95 = 3.841          # chi^2(1) 95 % quantile: where a profile likelihood "closes"
GRID_POINTS = 60000      # a joint scan's size: each axis refined between its nodes to fit it


@dataclass(frozen=True)
class JointCause:
    """A cause the joint fits know: its axis in the features grid, its range and baseline."""

    name: str
    axis: str                       # frame_window | frame_scan | response | capacity | shape
    meaning: str
    unit: str
    nodes: tuple                    # grid values (continuous) or categories
    baseline: object                # value in the baseline model (None: not on this axis)
    physical_bound: str = ""        # why the range stops where it does

    @property
    def categorical(self) -> bool:
        return self.axis == "shape"


# Frame formation is one choice: a window-integrating frame or an instantaneous scan, never both.
EXCLUSIVE = {"frame_window": "frame", "frame_scan": "frame"}


def _joint_causes() -> dict[str, JointCause]:
    """The catalogue's causes with an axis on the features grid: the pad causes, in the
    registry's order, then the shape."""
    withaxis = [c for c in REGISTRY.values() if c.joint_axis]
    withaxis.sort(key=lambda c: c.role != "pad")
    return {c.name: JointCause(c.name, c.joint_axis, c.meaning, c.unit, tuple(c.joint_nodes),
                               c.joint_baseline, c.bound) for c in withaxis}


JOINT_CAUSES: dict[str, JointCause] = _joint_causes()


def _x(v) -> float:
    """Search coordinate of a continuous value: its log (0 maps below the first positive node)."""
    return math.log(max(float(v), 1e-5))


@dataclass
class CellData:
    """The measured cells and the simulated log peaks on the feature grid."""

    cells: pd.DataFrame              # cluster, angle_deg, offset_m, location, y, n_tests, fold
    s2_lab: float
    s2_seed: float
    # (shape, frame, run cause or None, value or None) -> (n_x, n_tau, n_cap, n_cells) mean
    # log peak over the runs' seeds, and the run count per cell
    mu: dict = field(default_factory=dict)
    n_runs: dict = field(default_factory=dict)
    run_axes: dict = field(default_factory=dict)    # run cause -> {shape: (baseline, values)}
    fold_by: str = "cluster"                        # the column the cells' folds are from

    @property
    def y(self) -> np.ndarray:
        return self.cells["y"].to_numpy(float)

    @property
    def folds(self) -> np.ndarray:
        return self.cells["fold"].to_numpy()

    def var(self, n_runs, idx=slice(None)) -> np.ndarray:
        return self.s2_lab / self.cells["n_tests"].to_numpy(float)[idx] + self.s2_seed / n_runs


KEY = ["cluster", "angle_deg", "offset_m", "location"]


def split_runs(features: pd.DataFrame) -> tuple[pd.DataFrame, dict]:
    """The baseline runs of each shape (perforated bed; every run-cause input at the value
    most of that shape's runs have) and the variants that differ in one input:
    {(input, value): runs}.  Runs that differ in more than one are left out."""
    runs = F.with_model_columns(features.drop_duplicates("run_key")).set_index("run_key")
    base_keys, variants = [], {}
    for shape, r in runs.groupby("shape"):
        r = r[r["bed"] == "perforated"]
        model_mode = {c: node(r[c].mode().iloc[0]) for c in F.MODEL_COLUMNS}
        mode = {c: r[c].round(6).mode().iloc[0] for c in F.RUN_CAUSE_COLUMNS}
        for key, row in r.iterrows():
            # a re-calibrated model choice: its contact inputs differ too, by calibration
            mdiff = [c for c in F.MODEL_COLUMNS if node(row[c]) != model_mode[c]]
            for head, members in F.MODEL_GROUPS.items():
                if head in mdiff and set(mdiff) <= {head, *members}:
                    mdiff = [head]
            if len(mdiff) == 1:
                c = mdiff[0]
                variants.setdefault((shape, c, model_mode[c], node(row[c])), []).append(key)
                continue
            if mdiff:
                continue
            diff = _collapse_groups([c for c in F.RUN_CAUSE_COLUMNS
                                     if not math.isclose(float(row[c]), float(mode[c]),
                                                         rel_tol=1e-5)])
            if not diff:
                base_keys.append(key)
            elif len(diff) == 1:
                variants.setdefault((shape, diff[0], mode[diff[0]], float(row[diff[0]])),
                                    []).append(key)
    base = features[features["run_key"].isin(base_keys)]
    return base, {k: features[features["run_key"].isin(v)] for k, v in variants.items()}


def _collapse_groups(diff: list[str]) -> list[str]:
    """A cause that moves several input columns at once (``features.COLUMN_GROUPS``: the
    flume surface's friction moves every surface's that has no value of its own; the
    run-out friction moves the landing pads' too) is one difference, named by its head."""
    for head, members in F.COLUMN_GROUPS.items():
        if head in diff and set(diff) <= {head, *members}:
            return [head]
    return diff


def node(v):
    """A run axis' value as a node: a number as float (6 significant digits), else the str."""
    if isinstance(v, str):
        return v
    return float(f"{float(v):.6g}")


def _arrays(feats: pd.DataFrame, cells: pd.DataFrame) -> dict:
    """frame -> (mean log peak array (n_x, n_tau, n_cap, n_cells), runs per cell)."""
    out = {}
    for frame, xcol, xs in (("integrate", "window_s", F.SENSOR_WINDOWS_S),
                            ("scan", "rate_hz", F.SCAN_RATES_HZ)):
        ff = feats[feats["frame"] == frame]
        g = ff.groupby(KEY + [xcol, "response_time_s", "wall_capacity_kpa"])["logF"]
        mean = g.mean()
        count = ff.groupby(KEY)["run_key"].nunique()
        arr = np.full((len(xs), len(F.RESPONSE_TIMES_S), len(F.CAPACITIES_KPA), len(cells)),
                      np.nan)
        n = np.zeros(len(cells))
        index = pd.MultiIndex.from_product([list(xs), list(F.RESPONSE_TIMES_S),
                                            list(F.CAPACITIES_KPA)])
        for i, row in cells.iterrows():
            ck = (row["cluster"], float(row["angle_deg"]), float(row["offset_m"]),
                  row["location"])
            if ck not in count.index:
                continue
            arr[..., i] = mean.loc[ck].reindex(index).to_numpy().reshape(arr.shape[:3])
            n[i] = count.loc[ck]
        out[frame] = (arr, n)
    return out


def build(measured_cells: pd.DataFrame, features: pd.DataFrame, *, s2_lab: float) -> CellData:
    """Arrange the features by cell: each shape's baseline runs and its one-input variants."""
    feats = features.assign(logF=log_force(features["peak_N"].to_numpy(float)))
    cells = measured_cells.reset_index(drop=True)
    base, variants = split_runs(feats)
    fold_by = next((c for c in ("cluster", "angle_deg", "offset_m")
                    if c in cells and (cells[c].astype(str) == cells["fold"].astype(str)).all()),
                   "fold")
    data = CellData(cells, s2_lab, math.nan, fold_by=fold_by)
    seed_var = []
    for shape, fs in base.groupby("shape"):
        for frame, (arr, n) in _arrays(fs, cells).items():
            data.mu[(shape, frame, None, None)] = arr
            data.n_runs[(shape, frame, None, None)] = n
        b = fs[(fs["frame"] == "integrate") & np.isclose(fs["window_s"], F.BASE_WINDOW_S)
               & (fs["response_time_s"] == 0) & np.isclose(fs["wall_capacity_kpa"],
                                                           F.BASE_CAPACITY_KPA)]
        for _, grp in b.groupby(KEY)["logF"]:
            if grp.size > 1:
                seed_var.append((float(((grp - grp.mean()) ** 2).sum()), grp.size - 1))
    for (shape, col, base_v, v), fs in variants.items():
        for frame, (arr, n) in _arrays(fs, cells).items():
            data.mu[(shape, frame, col, v)] = arr
            data.n_runs[(shape, frame, col, v)] = n
        ax = data.run_axes.setdefault(RUN_AXIS_CAUSE.get(col, col), {})
        bv, vals = ax.get(shape, (node(base_v), []))
        ax[shape] = (bv, sorted(set(vals + [v])))
    ss, dof = sum(s for s, _ in seed_var), sum(d for _, d in seed_var)
    data.s2_seed = ss / dof if dof else 0.0
    return data


# run-cause inputs (features columns) and the causes that vary them, as each cause of the
# catalogue declares (causes.Cause.features_column)
RUN_AXIS_CAUSE = features_columns()
CAUSE_COLUMN = {v: k for k, v in RUN_AXIS_CAUSE.items()}
# run causes whose values are choices (a re-calibrated variant, the stiffness mapping): the
# fits try their values with runs, never a value between two
DISCRETE_RUN_CAUSES = tuple(n for n, c in REGISTRY.items()
                            if c.features_column and c.kind == "categorical")


# --- models --------------------------------------------------------------------------

def is_run_cause(name: str) -> bool:
    return name in CAUSE_COLUMN


def is_discrete(name: str) -> bool:
    """A cause whose values are categories (the shape, a re-calibrated model choice)."""
    if name in DISCRETE_RUN_CAUSES:
        return True
    return not is_run_cause(name) and JOINT_CAUSES[name].categorical


def to_x(cause: str, v) -> float:
    """Search coordinate: the log of a sensor parameter, a run cause's value itself."""
    if cause in DISCRETE_RUN_CAUSES:
        return node(v)
    return float(v) if is_run_cause(cause) else _x(v)


def from_x(cause: str, x: float) -> float:
    if cause in DISCRETE_RUN_CAUSES:
        return x
    if is_run_cause(cause):
        return float(f"{x:.4g}")
    return _natural(cause, x)


def baseline_shapes(data: CellData) -> list[str]:
    """The shapes with baseline runs, the campaign's baseline shape (spheres) first."""
    shapes = sorted({k[0] for k in data.mu if k[2] is None})
    return sorted(shapes, key=lambda s: s != "spheres")


def available_causes(data: CellData) -> list[str]:
    """The joint causes this data can fit: the pad's, the shape if both shapes ran, and each
    run cause with variant runs."""
    shapes = {k[0] for k in data.mu}
    names = [c for c in JOINT_CAUSES if c != "shape" or len(shapes) > 1]
    return names + sorted(data.run_axes)


@dataclass
class Model:
    """A set of causes and, for a fit, the grid of their joint values and predictions.
    Run causes combine additively in log force (exact for one; a surrogate for two)."""

    causes: tuple[str, ...]
    shape: str = "spheres"           # the stones' shape when "shape" is not one of the causes

    def __post_init__(self):
        axes = [c if is_run_cause(c) else EXCLUSIVE.get(JOINT_CAUSES[c].axis,
                                                        JOINT_CAUSES[c].axis)
                for c in self.causes]
        if len(set(axes)) != len(axes):
            raise FlumeInputError("causes", ",".join(self.causes),
                                  "causes on different axes (one frame formation at a time)")
        # each re-calibrated choice's runs sit at its own calibration; two together would
        # need their own calibration and runs, which no additive surrogate stands in for
        if sum(c in DISCRETE_RUN_CAUSES for c in self.causes) > 1:
            raise FlumeInputError("causes", ",".join(self.causes),
                                  "one re-calibrated model choice at a time (a combination "
                                  "has no calibration and no runs of its own)")

    def shapes(self) -> list[str]:
        return list(JOINT_CAUSES["shape"].nodes) if "shape" in self.causes else [self.shape]

    def run_nodes(self, data: CellData, cause: str) -> list[float]:
        """A run cause's values with runs for every shape of the model (baseline included)."""
        ax = data.run_axes.get(cause, {})
        sets = []
        for shape in self.shapes():
            if shape not in ax:
                raise FlumeInputError(cause, shape, "a shape with variant runs of this cause")
            bv, vals = ax[shape]
            sets.append({node(bv)} | {node(v) for v in vals})
        common = set.intersection(*sets)
        if len(common) < 2:
            raise FlumeInputError(cause, sorted(common), "two or more values with runs")
        return sorted(common)

    def points(self, data: CellData) -> list[dict]:
        """Every joint value the fit scans (each axis refined REFINE x between its nodes)."""
        axes = []
        n_cont = sum(1 for c in self.causes if not is_discrete(c))
        # sub-steps between nodes: fine for one or two parameters, coarser for three
        refine = max(4, min(24, int((GRID_POINTS ** (1.0 / max(n_cont, 1))) / 10)))
        for c in self.causes:
            if c in DISCRETE_RUN_CAUSES:
                axes.append([(c, v) for v in self.run_nodes(data, c)])
                continue
            if is_run_cause(c):
                xs = self.run_nodes(data, c)
            elif JOINT_CAUSES[c].categorical:
                axes.append([(c, v) for v in JOINT_CAUSES[c].nodes])
                continue
            else:
                xs = [_x(v) for v in JOINT_CAUSES[c].nodes]
            fine = np.unique(np.concatenate(
                [np.linspace(a, b, refine + 1) for a, b in zip(xs[:-1], xs[1:])]))
            axes.append([(c, float(v)) for v in fine])
        return [dict(p) for p in itertools.product(*axes)] if axes else [{}]

    def _sensor(self, data, key, frame, q) -> np.ndarray:
        if key not in data.mu:
            raise FlumeInputError("runs", str(key), "runs in the features table")
        xs = F.SENSOR_WINDOWS_S if frame == "integrate" else F.SCAN_RATES_HZ
        grid = ([_x(v) for v in xs], [_x(v) for v in F.RESPONSE_TIMES_S],
                [_x(v) for v in F.CAPACITIES_KPA])
        return RegularGridInterpolator(grid, data.mu[key], method="linear")(q)

    def predict(self, data: CellData, pts: list[dict]) -> tuple[np.ndarray, np.ndarray]:
        """(mu, n_runs), each (n_points, n_cells), at scan points (search coordinates)."""
        by_family: dict = {}
        for k, p in enumerate(pts):
            shape = p.get("shape", self.shape)
            frame = "scan" if "sensor_scan_rate" in p else "integrate"
            by_family.setdefault((shape, frame), []).append(k)
        mu = np.full((len(pts), data.y.size), np.nan)
        n = np.zeros((len(pts), data.y.size))
        run_causes = [c for c in self.causes if is_run_cause(c)]
        for (shape, frame), ks in by_family.items():
            q = np.array([[pts[k].get("sensor_window" if frame == "integrate"
                                      else "sensor_scan_rate", _x(F.BASE_WINDOW_S)),
                           pts[k].get("sensor_response_time", _x(F.BASE_RESPONSE_S)),
                           pts[k].get("sensor_capacity", _x(F.BASE_CAPACITY_KPA))] for k in ks])
            base_key = (shape, frame, None, None)
            base = self._sensor(data, base_key, frame, q)
            total = base.copy()
            n_eff = np.broadcast_to(data.n_runs[base_key], base.shape).copy()
            for c in run_causes:
                col = CAUSE_COLUMN[c]
                bv, _ = data.run_axes[c][shape]
                nodes = self.run_nodes(data, c)
                if c in DISCRETE_RUN_CAUSES:
                    chosen = np.array([pts[k][c] for k in ks], dtype=object)
                    for v in nodes:
                        sel = chosen == v
                        if v == bv or not sel.any():
                            continue
                        key = (shape, frame, col, v)
                        total[sel] += self._sensor(data, key, frame, q[sel]) - base[sel]
                        n_eff[sel] = np.minimum(n_eff[sel], data.n_runs[key])
                    continue
                arrs, ns = [], []
                for v in nodes:
                    if math.isclose(v, bv, rel_tol=1e-5):
                        arrs.append(base)
                        ns.append(data.n_runs[base_key])
                    else:
                        key = next(k for k in data.mu if k[:3] == (shape, frame, col)
                                   and math.isclose(k[3], v, rel_tol=1e-5))
                        arrs.append(self._sensor(data, key, frame, q))
                        ns.append(data.n_runs[key])
                xv = np.array([pts[k][c] for k in ks])
                j = np.clip(np.searchsorted(nodes, xv, side="right") - 1, 0, len(nodes) - 2)
                w = ((xv - np.asarray(nodes)[j]) / (np.asarray(nodes)[j + 1]
                                                     - np.asarray(nodes)[j]))[:, None]
                stack = np.stack(arrs)                     # (n_nodes, n_pts, n_cells)
                rows = np.arange(len(ks))
                val = (1 - w) * stack[j, rows] + w * stack[j + 1, rows]
                nstack = np.stack(ns)                      # (n_nodes, n_cells)
                nv = np.minimum(nstack[j], nstack[j + 1])
                total += val - base
                n_eff = np.minimum(n_eff, nv)
            mu[ks] = total
            n[ks] = n_eff
        return mu, n


def chi2_matrix(data: CellData, mu: np.ndarray, n: np.ndarray, idx=slice(None)) -> np.ndarray:
    """Per point and cell: the squared standardized residual (``mu`` and ``n`` hold the
    columns of the cells ``idx``)."""
    r = data.y[idx][None, :] - mu
    return r * r / data.var(np.maximum(n, 1.0), idx)


@dataclass
class JointFit:
    model: Model
    estimate: dict                   # cause -> value (natural units) or category
    ci: dict                         # cause -> [lo, hi] (continuous)
    chi2_min: float
    closed: dict                     # cause -> "closed" | "open below" | "open above" | ...
    best_point: dict
    profiles: dict = field(default_factory=dict)   # cause -> {search coordinate: profile chi^2}


def fit(data: CellData, model: Model, cells=None, *, pts=None, pred=None) -> JointFit:
    """Fit ``model`` on ``cells`` (indices; all by default)."""
    pts = model.points(data) if pts is None else pts
    mu, n = model.predict(data, pts) if pred is None else pred
    idx = np.arange(data.y.size) if cells is None else np.asarray(cells)
    c2 = np.nansum(chi2_matrix(data, mu[:, idx], n[:, idx], idx), axis=1) \
        if idx.size else np.zeros(len(pts))
    return summarize(model, pts, c2)


def summarize(model: Model, pts: list[dict], c2: np.ndarray) -> JointFit:
    k = int(np.argmin(c2))
    w = np.exp(-0.5 * (c2 - c2[k]))
    w = w / w.sum()
    est, ci, closed, profiles = {}, {}, {}, {}
    for c in model.causes:
        categorical = is_discrete(c)
        vals = np.array([p[c] for p in pts], dtype=object if categorical else float)
        if categorical:
            nodes = list(dict.fromkeys(p[c] for p in pts))
            prof = {v: float(np.min(c2[vals == v])) for v in nodes}
            est[c] = min(prof, key=prof.get)
            closed[c] = "categorical"
            profiles[c] = prof
            continue
        u = np.unique(vals)
        marg = np.array([w[vals == x].sum() for x in u])
        prof = np.array([c2[vals == x].min() for x in u])
        profiles[c] = dict(zip(u.tolist(), prof.tolist()))
        mean_x = float(np.sum(marg * u))
        cdf = np.cumsum(marg)
        q = [float(u[min(np.searchsorted(cdf, a), u.size - 1)]) for a in (0.025, 0.975)]
        est[c] = from_x(c, mean_x)
        ci[c] = [from_x(c, q[0]), from_x(c, q[1])]
        lo_open = prof[0] - prof.min() < CHI2_95
        hi_open = prof[-1] - prof.min() < CHI2_95
        closed[c] = ("closed" if not (lo_open or hi_open) else
                     "open at both ends" if lo_open and hi_open else
                     "open at the low end" if lo_open else "open at the high end")
    best = {c: (pts[k][c] if is_discrete(c) else from_x(c, pts[k][c])) for c in model.causes}
    return JointFit(model, est, ci, float(c2[k]), closed, best, profiles)


def _natural(cause: str, x: float) -> float:
    v = math.exp(x)
    if cause == "sensor_response_time" and v <= 1.0001e-5:
        return 0.0
    return float(f"{v:.4g}")


def point_of_best(fitres: JointFit) -> dict:
    """The scan coordinates of a fit's best point (its chi^2 minimum)."""
    return {c: (v if is_discrete(c) else to_x(c, v)) for c, v in fitres.best_point.items()}


def held_out(data: CellData, model: Model, *, pts=None, pred=None, cells=None, folds=None
             ) -> tuple[np.ndarray, list]:
    """Residuals of each cell predicted by the parameters fitted on the other folds
    (``folds``: one label per cell; the cells' ``fold`` column by default)."""
    pts = model.points(data) if pts is None else pts
    mu, n = model.predict(data, pts) if pred is None else pred
    idx = np.arange(data.y.size) if cells is None else np.asarray(cells)
    folds = (data.folds if folds is None else np.asarray(folds))[idx]
    res = np.full(idx.size, np.nan)
    fits = []
    c2cells = chi2_matrix(data, mu[:, idx], n[:, idx], idx)
    for lab in np.unique(folds):
        test, train = np.flatnonzero(folds == lab), np.flatnonzero(folds != lab)
        if train.size == 0 or not np.isfinite(c2cells[:, train]).any():
            # nansum of nothing is 0 for every point: the grid's first would "win"
            raise FlumeInputError("folds", sorted(map(str, np.unique(folds))),
                                  f"two or more folds with data: holding out {lab} leaves no "
                                  "cell to fit on, so no held-out figure exists")
        c2 = np.nansum(c2cells[:, train], axis=1)
        f = summarize(model, pts, c2)
        j = int(np.argmin(c2))              # predict with the training fit's best point
        res[test] = data.y[idx[test]] - mu[j, idx[test]]
        fits.append({"held_out": str(lab), "estimate": f.best_point})
    return res, fits


def fold_schemes(data: CellData) -> dict[str, np.ndarray]:
    """The held-out schemes a cause must gain under: the cells' own folds (the paper's
    cells: by cluster, fitted on one cluster and judged on the other) and, where the cells
    span two or more slope angles and the folds are not already by angle, by angle (fitted on
    two angles, judged on the third)."""
    out = {str(data.fold_by): data.folds}
    angles = data.cells["angle_deg"].to_numpy(float)
    if data.fold_by != "angle_deg" and np.unique(angles).size >= 2:
        out["angle_deg"] = angles
    return out


def _nearest(pts: list[dict], target: dict) -> int:
    best, bd = 0, math.inf
    for k, p in enumerate(pts):
        d = sum((0.0 if p[c] == v else 1e9) if isinstance(v, str) else (p[c] - v) ** 2
                for c, v in target.items())
        if d < bd:
            best, bd = k, d
    return best


def _bootstrap_indices(folds: np.ndarray, n_boot: int, seed: int) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    labels = np.unique(folds)
    return [np.concatenate([rng.choice(np.flatnonzero(folds == lab),
                                       size=int(np.sum(folds == lab)))
                            for lab in labels]) for _ in range(n_boot)]


ALPHA = 0.05             # family-wise error of a selection step (see forward_selection)
PAIR_PARTNERS = 2        # pairs at every step: each of the best singles with every other option


def forward_selection(data: CellData, candidates: list[str] | None = None, *,
                      max_causes: int = 3, n_boot: int = 2000, seed: int = 0,
                      shape: str = "spheres") -> dict:
    """The selection path: baseline -> +1 -> +2 -> +3, with the stones as ``shape`` unless
    "shape" itself is selected (a candidate without runs of that shape is left out).

    At each step every option is tried: each candidate alone, and pairs -- each of the
    ``PAIR_PARTNERS`` best singles with every other candidate, so that a cause that hurts
    alone and helps only with another is met -- and every kept cause is refitted with it.
    An option is *admissible* when, under every held-out scheme (``fold_schemes``: by cluster
    and by angle), its held-out gain over the current model is beyond what the current
    model's own scatter gives (``null_gain_pvalues``: a parametric bootstrap, family-wise
    p-value below ``ALPHA`` over the options of the step) *and* holds when the cells are
    resampled (the paired cell bootstrap's one-sided ``ALPHA`` bound above 0: the parametric
    null cannot see a model error that is not noise -- a grid's interpolation, a cause that
    mimics another -- and a gain that rests on a few cells fails here), and each of its new
    causes is located (its profile chi^2 at the baseline value at least the chi^2(1) quantile
    of the step's family-wise level, Bonferroni over the options, above the minimum; a search
    not open at both ends), also with any one cell left out (``located_without_one_cell``: a
    cause only one cell tells from its baseline is that cell's scatter as far as the data
    can tell).  A pair must also beat each of its members alone under every
    scheme (the cell bootstrap's intervals at that level above 0).  The best
    admissible single is taken unless an admissible pair beats it under every scheme, and
    only if no inadmissible single fits the held-out cells better while tied with it
    (``not_separated_from``: the data prefer a cause they cannot support, so neither is
    kept); the selection stops when nothing is kept.  Options are ranked by the held-out log-RMSE
    of the first scheme."""
    from scipy.stats import chi2 as _chi2

    names = available_causes(data) if candidates is None else list(candidates)
    schemes = fold_schemes(data)
    boots = {k: _bootstrap_indices(f, n_boot, seed) for k, f in schemes.items()}
    first = next(iter(schemes))
    cache: dict = {}

    def evaluate(causes: tuple) -> dict:
        key = tuple(sorted(causes))
        if key in cache:
            return cache[key]
        m = Model(causes, shape=shape)
        pts = m.points(data)
        pred = m.predict(data, pts)
        out = {"model": m, "pts": pts, "pred": pred, "fit": fit(data, m, pts=pts, pred=pred),
               "schemes": {}}
        for k, folds in schemes.items():
            res, fits = held_out(data, m, pts=pts, pred=pred, folds=folds)
            # paired bootstrap: the same resampled cells for every model
            out["schemes"][k] = {"heldout": rms(res), "residuals": res, "fold_fits": fits,
                                 "boot": np.array([rms(res[b]) for b in boots[k]])}
        out["heldout"] = out["schemes"][first]["heldout"]
        out["residuals"] = out["schemes"][first]["residuals"]
        out["fold_fits"] = out["schemes"][first]["fold_fits"]
        out["boot"] = out["schemes"][first]["boot"]
        cache[key] = out
        return out

    current = evaluate(())
    path = [{"causes": [], "heldout_log_rmse": current["heldout"],
             "heldout_ci": _ci(current["boot"]), "chi2": current["fit"].chi2_min,
             "heldout_by_scheme": {k: v["heldout"] for k, v in current["schemes"].items()}}]
    selected: list[str] = []
    tried: list[dict] = []
    while len(selected) < max_causes:
        chosen = tuple(selected)
        singles = []
        for c in names:
            if c in chosen:
                continue
            try:
                singles.append((c, evaluate(chosen + (c,))))
            except FlumeInputError:
                continue          # same axis as a chosen cause
        if not singles:
            break
        singles.sort(key=lambda o: o[1]["heldout"])
        pairs = []
        if len(chosen) + 2 <= max_causes:
            seen = set()
            for a, _ in singles[:PAIR_PARTNERS]:
                for b, _ in singles:
                    if a == b or frozenset((a, b)) in seen:
                        continue
                    seen.add(frozenset((a, b)))
                    try:
                        pairs.append(((a, b), evaluate(chosen + (a, b))))
                    except FlumeInputError:
                        continue  # one axis (two frame formations, two re-calibrated choices)
        n_tests = len(singles) + len(pairs)
        options = [o for _, o in singles] + [o for _, o in pairs]
        q = 100.0 * ALPHA / 2.0 / n_tests           # one-sided, Bonferroni over the options
        chi2_bar = float(_chi2.ppf(1.0 - ALPHA / n_tests, 1))
        by_name = dict(singles)

        def gain_ci(o, ref, level=q):
            return {k: _ci(ref["schemes"][k]["boot"] - o["schemes"][k]["boot"], level)
                    for k in schemes}

        def is_located(o, new):
            return all(located(o["fit"], c, baseline_x(data, c, shape), chi2_bar) for c in new)

        pvals = null_gain_pvalues(data, current, options, schemes, seed=seed + len(tried))
        rows = []
        for i, (c, o) in enumerate(singles):
            g = gain_ci(o, current)
            rows.append({"option": [c], "o": o, "gain_ci": g, "located": is_located(o, (c,)),
                         "p": {k: float(v[i]) for k, v in pvals.items()}, "admissible": False})
        for i, ((a, b), o) in enumerate(pairs, len(singles)):
            g = gain_ci(o, current)
            over = {m: gain_ci(o, by_name[m]) for m in (a, b)}
            rows.append({"option": [a, b], "o": o, "gain_ci": g, "over_single": over,
                         "located": is_located(o, (a, b)),
                         "p": {k: float(v[i]) for k, v in pvals.items()}, "admissible": False})
        for r in rows:
            # the gain beyond the current model's scatter (family-wise, parametric) and not
            # resting on a few cells (the cells resampled: one-sided ALPHA, per option)
            r["gain_low_one_sided"] = {k: ci[0] for k, ci in
                                       gain_ci(r["o"], current, 100.0 * ALPHA).items()}
            ok = (r["located"] and all(p < ALPHA for p in r["p"].values())
                  and all(lo > 0.0 for lo in r["gain_low_one_sided"].values()))
            if len(r["option"]) == 2:
                ok = ok and all(ci[0] > 0.0 for m in r["over_single"].values()
                                for ci in m.values())
            # not resting on one cell: only for an option that passes the rest (a refit per
            # cell)
            r["without_one_cell"] = (located_without_one_cell(
                data, r["o"], tuple(r["option"]), shape, chi2_bar) if ok else None)
            if ok:
                ok = r["without_one_cell"]["located"]
            r["admissible"] = ok
        adm_single = [r for r in rows if r["admissible"] and len(r["option"]) == 1]
        adm_pair = [r for r in rows if r["admissible"] and len(r["option"]) == 2]
        best = min(adm_single, key=lambda r: r["o"]["heldout"]) if adm_single else None
        if best is not None:
            adm_pair = [r for r in adm_pair
                        if all(ci[0] > 0.0 for ci in gain_ci(r["o"], best["o"]).values())]
        if adm_pair:
            best = min(adm_pair, key=lambda r: r["o"]["heldout"])
        # A cause the data prefer but cannot support (a single that fits the held-out cells
        # better, is tied with the best admissible option, and fails its gain test: its gain
        # rests on the few cells it acts on) is not told apart from it: keep neither.  Seen on
        # the landing scenario (tests/test_criticism_hidden.py, seed 3115): a planted landing
        # pads' restitution (held out 0.217, its cell-resampling bound -0.004) lost to a
        # 42 Hz scan that reads every pad's spikes higher (0.223, bound +0.012).
        rivals = [] if best is None else [
            r for r in rows if len(r["option"]) == 1 and not r["admissible"]
            and r["option"][0] not in best["option"]
            and r["o"]["heldout"] < best["o"]["heldout"]
            and _ci(r["o"]["boot"] - best["o"]["boot"], q)[0] <= 0.0]
        not_separated = [r["option"][0] for r in rivals]
        held_back = best if rivals else None
        if rivals:
            best = None
        lead = held_back or best or min(rows, key=lambda r: r["o"]["heldout"])
        o = lead["o"]
        unlocated = [r["option"][0] for r in rows if len(r["option"]) == 1 and not r["located"]]
        step = {"step": len(tried) + 1, "added": " + ".join(lead["option"]),
                "added_causes": list(lead["option"]), "causes": list(chosen) + lead["option"],
                "pair": len(lead["option"]) == 2,
                "heldout_log_rmse": o["heldout"], "heldout_ci": _ci(o["boot"]),
                "gain": current["heldout"] - o["heldout"],
                "gain_ci": lead["gain_ci"][first], "gain_ci_by_scheme": lead["gain_ci"],
                "p_family_by_scheme": lead["p"],
                "heldout_by_scheme": {k: v["heldout"] for k, v in o["schemes"].items()},
                "gain_by_scheme": {k: current["schemes"][k]["heldout"] - v["heldout"]
                                   for k, v in o["schemes"].items()},
                "n_options": n_tests, "interval_level": 1.0 - 2.0 * q / 100.0,
                "gain_low_one_sided": lead["gain_low_one_sided"],
                "without_one_cell": lead["without_one_cell"],
                "chi2_located": chi2_bar,
                "chi2": o["fit"].chi2_min, "not_located": unlocated,
                "ties": [" + ".join(r["option"]) for r in rows if r is not lead
                         and _ci(r["o"]["boot"] - o["boot"], q)[0] <= 0.0][:8],
                "tied_singles": [r["option"][0] for r in rows if r is not lead
                                 and len(r["option"]) == 1 and r["admissible"]
                                 and _ci(r["o"]["boot"] - o["boot"], q)[0] <= 0.0],
                "alpha": ALPHA,
                "not_separated_from": not_separated,
                "estimates": o["fit"].estimate, "cis": o["fit"].ci, "closed": o["fit"].closed,
                "fold_fits": o["fold_fits"],
                "others": [{"cause": " + ".join(r["option"]), "heldout_log_rmse": r["o"]["heldout"],
                            "heldout_by_scheme": {k: v["heldout"]
                                                  for k, v in r["o"]["schemes"].items()},
                            "gain_ci_low_by_scheme": {k: ci[0] for k, ci in r["gain_ci"].items()},
                            "p_family_by_scheme": r["p"],
                            "gain_low_one_sided": r["gain_low_one_sided"],
                            "without_one_cell": r["without_one_cell"],
                            "located": r["located"], "admissible": r["admissible"]}
                           for r in sorted(rows, key=lambda r: r["o"]["heldout"])],
                "kept": best is not None}
        if "over_single" in lead:
            step["gain_over_single_ci_low"] = {m: min(ci[0] for ci in v.values())
                                               for m, v in lead["over_single"].items()}
        tried.append(step)
        if best is None:
            break
        path.append({"causes": step["causes"], "heldout_log_rmse": o["heldout"],
                     "heldout_ci": step["heldout_ci"], "chi2": o["fit"].chi2_min,
                     "heldout_by_scheme": step["heldout_by_scheme"]})
        current = o
        selected.extend(lead["option"])
    final = current["fit"]
    sel = [{"cause": c, "estimate": final.estimate[c], "ci": final.ci.get(c),
            "search": final.closed[c]} for c in selected]
    return {"shape": shape, "path": path, "steps": tried, "selected": sel,
            "final_model": list(final.model.causes), "final_fit": final,
            "final_residuals": current["residuals"], "n_boot": n_boot,
            "schemes": list(schemes),
            "final_heldout_by_scheme": {k: v["heldout"] for k, v in current["schemes"].items()}}


def baseline_x(data: CellData, cause: str, shape: str = "spheres"):
    """The search coordinate of ``cause``'s baseline value, or None where the baseline model
    has no value on its axis (an instantaneous scan: the baseline integrates)."""
    if is_run_cause(cause):
        ax = data.run_axes.get(cause, {})
        return node(ax[shape][0]) if shape in ax else None
    jc = JOINT_CAUSES[cause]
    if jc.categorical:
        return shape if cause == "shape" else jc.baseline
    return None if jc.baseline is None else _x(jc.baseline)


def located(fitres: JointFit, cause: str, baseline=None, chi2_bar: float = CHI2_95) -> bool:
    """Whether the data locate ``cause`` in ``fitres`` away from its baseline: its search is
    not open at both ends, and its profile chi^2 at the baseline value (others refitted) is
    at least 3.84 above the minimum -- the 95 % likelihood-ratio test of the cause against
    the baseline, the bound that closes a search."""
    if fitres.closed.get(cause) == "open at both ends":
        return False
    prof = fitres.profiles.get(cause, {})
    if baseline is None or not prof:
        return True
    at = _profile_at(prof, cause, baseline)
    return at is None or at - min(prof.values()) >= chi2_bar


def _profile_at(prof: dict, cause: str, baseline):
    """A profile chi^2 at the baseline value (a continuous cause: at its nearest node)."""
    if isinstance(baseline, str) or is_discrete(cause):
        return prof.get(baseline)
    xs = np.array(list(prof))
    return prof[xs[np.argmin(np.abs(xs - baseline))].item()]


N_NULL = 500             # draws of the parametric null of a selection step's gain test: a
                         # p-value's resolution 1/501, its SE at 0.05 about 0.01


def located_without_one_cell(data: CellData, option: dict, new: tuple, shape: str,
                             chi2_bar: float) -> dict:
    """Whether each of ``new`` (the option's added causes) is still located (``located``)
    when any one cell is left out and the option refitted on the others -- a deletion
    diagnostic (Belsley, Kuh & Welsch 1980, "Regression diagnostics", ch. 2): a cause only one
    cell tells from its baseline cannot be told from that cell's scatter or from an error
    particular to it (the 60 deg toe's wedge is the cell a pad's capacity can move alone:
    tests/test_criticism_hidden.py, seed 24632).  Returns ``located``, the first cell without
    which a cause is not (``cell``, ``cause``), and the smallest margin of the profile chi^2
    at the baseline above the bar over the cells (``margin``; None for a cause with no
    baseline on its axis, judged by its search alone).

    In-sample on purpose: a held-out gain with one cell out also tests the folds (a cause
    located by one training cell of a small fold -- rolling friction at 30 deg, the only x = 0
    cell it moves much -- loses its held-out gain without that cell however many cells of the
    other fold it moves)."""
    mu, n = option["pred"]
    c2cells = chi2_matrix(data, mu, n)
    finite = np.isfinite(c2cells)
    total = np.where(finite, c2cells, 0.0).sum(axis=1)
    out = {"located": True, "cell": None, "cause": None, "margin": None}
    for i in range(data.y.size):
        c2 = total - np.where(finite[:, i], c2cells[:, i], 0.0)
        f = summarize(option["model"], option["pts"], c2)
        for c in new:
            base = baseline_x(data, c, shape)
            if base is not None and c in f.profiles and not is_discrete(c):
                prof = f.profiles[c]
                m = _profile_at(prof, c, base) - min(prof.values()) - chi2_bar
                out["margin"] = m if out["margin"] is None else min(out["margin"], m)
            if out["located"] and not located(f, c, base, chi2_bar):
                out.update(located=False, cause=c,
                           cell=" ".join(str(data.cells.iloc[i][k]) for k in KEY))
    if out["margin"] is not None:
        out["margin"] = float(out["margin"])
    return out


def _heldout_rms_many(data: CellData, pred, Y: np.ndarray, folds: np.ndarray) -> np.ndarray:
    """Held-out log-RMSE of a model for each row of ``Y`` (synthetic cell means, one set a
    row), each fold fitted on the others: the grid point of least training chi^2, as
    ``held_out`` does for the measured cells.  Vectorised over rows (the chi^2 of every row
    and point is three matrix products)."""
    mu, n = pred
    v = data.var(np.maximum(n, 1.0))
    ok = np.isfinite(mu)
    # single precision for the chi^2 of every (draw, point): only its argmin is used
    w = np.where(ok, 1.0 / v, 0.0).astype(np.float32)   # a cell a point cannot predict: no term
    m = np.where(ok, mu, 0.0).astype(np.float32)
    Yf = Y.astype(np.float32)
    res = np.full(Y.shape, np.nan)
    for lab in np.unique(folds):
        test, train = folds == lab, folds != lab
        wt, mt, yt = w[:, train], m[:, train], Yf[:, train]
        c2 = ((yt * yt) @ wt.T - 2.0 * yt @ (mt * wt).T
              + np.sum(mt * mt * wt, axis=1)[None, :])
        j = np.argmin(c2, axis=1)
        res[:, test] = Y[:, test] - mu[j][:, test]
    return np.sqrt(np.nanmean(res ** 2, axis=1))


def null_gain_pvalues(data: CellData, current: dict, options: list[dict],
                      schemes: dict[str, np.ndarray], *, n_draws: int = N_NULL,
                      seed: int = 0) -> dict[str, np.ndarray]:
    """Family-wise p-values of the options' held-out gains over the current model, per
    held-out scheme, from a parametric bootstrap of the current model (Davison & Hinkley
    1997, "Bootstrap methods and their application", sec. 4.2): synthetic cell means drawn
    from the current model's best fit with each cell's own variance (the lab's scatter over
    its tests and the runs' seed scatter), inflated by the option's residual dispersion
    chi^2_min / (cells - parameters) where that exceeds 1 (the F test's logic: what the
    option leaves unexplained counts as noise, so a cause that only soaks up part of a
    model error is not mistaken for one that explains it).  Each draw is fitted and held
    out exactly as the measured cells are.  The p-values are adjusted over the options with
    Westfall & Young's min-P (1993): the chance that *some* option's null gain is as
    extreme, for its own null distribution, as the one measured.

    The cell bootstrap the intervals come from cannot serve as this test on a few cells: its
    extreme resamples drop every cell a cause moves (a pad cause barely moves the base pads'
    cells), so its lower percentile sits near 0 however large the effect."""
    mu_c, n_c = current["pred"]
    c2 = np.nansum(chi2_matrix(data, mu_c, n_c), axis=1)
    j0 = int(np.argmin(c2))
    m0 = np.where(np.isfinite(mu_c[j0]), mu_c[j0], data.y)
    v0 = data.var(np.maximum(n_c[j0], 1.0))
    z = np.random.default_rng(seed).standard_normal((n_draws, data.y.size))
    n_cells = data.y.size
    out = {}
    for k, folds in schemes.items():
        obs = np.array([current["schemes"][k]["heldout"] - o["schemes"][k]["heldout"]
                        for o in options])
        null = np.empty((n_draws, len(options)))
        base_cache: dict = {}
        for i, o in enumerate(options):
            dof = max(n_cells - len(o["model"].causes), 1)
            phi = max(1.0, o["fit"].chi2_min / dof)
            Y = m0[None, :] + np.sqrt(phi * v0)[None, :] * z
            if phi not in base_cache:
                base_cache[phi] = _heldout_rms_many(data, current["pred"], Y, folds)
            null[:, i] = base_cache[phi] - _heldout_rms_many(data, o["pred"], Y, folds)
        # each option's p-value, and each draw's smallest p-value over the options
        p_obs = (1.0 + np.sum(null >= obs[None, :], axis=0)) / (n_draws + 1.0)
        from scipy.stats import rankdata

        p_null = (n_draws + 1.0 - rankdata(null, axis=0, method="min")) / n_draws
        min_p = p_null.min(axis=1)
        out[k] = np.array([(1.0 + np.sum(min_p <= p)) / (n_draws + 1.0) for p in p_obs])
    return out


def _ci(x, q: float = 2.5) -> list[float]:
    """The (q, 100 - q) percentiles of the finite values of ``x``."""
    x = np.asarray(x, float)
    x = x[np.isfinite(x)]
    if not x.size:
        return [math.nan, math.nan]
    lo, hi = np.percentile(x, [q, 100.0 - q])
    return [float(lo), float(hi)]
