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
the gain's interval below 0 for planted effects the full fit recovers).  A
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
from ..scoring import log_force
from . import features as F
from .stats import rms  # noqa: F401  (one RMS of log residuals for both rounds)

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

JOINT_CAUSES: dict[str, JointCause] = {c.name: c for c in (
    JointCause("sensor_window", "frame_window", "integration window of a pad frame (100 frames/s)",
               "s", F.SENSOR_WINDOWS_S, F.BASE_WINDOW_S,
               "2 s is longer than a test's whole flow; past it every reading is impulse/window"),
    JointCause("sensor_scan_rate", "frame_scan",
               "frame rate of a pad that scans its cells instantaneously", "Hz",
               F.SCAN_RATES_HZ, None,
               "1-2000 frames/s spans tactile arrays from video-rate scanners to fast DAQs"),
    JointCause("sensor_response_time", "response",
               "response time of the pads' compliant dielectric (first-order lag)", "s",
               F.RESPONSE_TIMES_S, F.BASE_RESPONSE_S,
               "0 (an ideal dielectric) to 1 s (a foam that creeps over a whole test)"),
    JointCause("sensor_capacity", "capacity",
               "cell saturation pressure of the wall pads (landing pads in proportion)", "kPa",
               F.CAPACITIES_KPA, F.BASE_CAPACITY_KPA,
               "3 kPa is the weight of a 5 cm stone on one 37.5 x 18.75 mm cell"),
    JointCause("shape", "shape", "stones as multisphere clumps instead of spheres", "",
               ("spheres", "clumps"), "spheres"),
)}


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
            if len(mdiff) == 1:
                c = mdiff[0]
                variants.setdefault((shape, c, model_mode[c], node(row[c])), []).append(key)
                continue
            if mdiff:
                continue
            diff = [c for c in F.RUN_CAUSE_COLUMNS
                    if not math.isclose(float(row[c]), float(mode[c]), rel_tol=1e-5)]
            if not diff:
                base_keys.append(key)
            elif len(diff) == 1:
                variants.setdefault((shape, diff[0], mode[diff[0]], float(row[diff[0]])),
                                    []).append(key)
    base = features[features["run_key"].isin(base_keys)]
    return base, {k: features[features["run_key"].isin(v)] for k, v in variants.items()}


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
    data = CellData(cells, s2_lab, math.nan)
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


# run-cause inputs (features columns) and the causes that vary them
RUN_AXIS_CAUSE = {"runout_friction": "runout_friction", "runout_restitution": "runout_restitution",
                  "wall_friction": "friction", "wall_restitution": "restitution",
                  "rolling_friction": "rolling_friction",
                  "wall_pad_modulus_ratio": "wall_pad_stiffness",
                  "wall_pad_restitution": "wall_pad_restitution",
                  "normal_law": "contact_law", "rolling_model": "rolling_model",
                  "spheres_per_clump": "clump_resolution",
                  "stiffness_mapping": "stiffness_mapping"}
CAUSE_COLUMN = {v: k for k, v in RUN_AXIS_CAUSE.items()}
# run causes whose values are choices (each with its own calibration): the fits try their
# values with runs, never a value between two
DISCRETE_RUN_CAUSES = ("contact_law", "rolling_model", "clump_resolution", "stiffness_mapping")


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


def chi2_matrix(data: CellData, mu: np.ndarray, n: np.ndarray) -> np.ndarray:
    """Per point and cell: the squared standardized residual."""
    r = data.y[None, :] - mu
    return r * r / data.var(np.maximum(n, 1.0))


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
    c2 = np.nansum(chi2_matrix(data, mu[:, idx], n[:, idx]), axis=1) \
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


def point_of(fitres: JointFit) -> dict:
    """The scan coordinates of a fit's estimate (continuous: the posterior mean)."""
    return {c: (v if is_discrete(c) else to_x(c, v)) for c, v in fitres.estimate.items()}


def point_of_best(fitres: JointFit) -> dict:
    """The scan coordinates of a fit's best point (its chi^2 minimum)."""
    return {c: (v if is_discrete(c) else to_x(c, v)) for c, v in fitres.best_point.items()}


def held_out(data: CellData, model: Model, *, pts=None, pred=None, cells=None
             ) -> tuple[np.ndarray, list]:
    """Residuals of each cell predicted by the parameters fitted on the other folds."""
    pts = model.points(data) if pts is None else pts
    mu, n = model.predict(data, pts) if pred is None else pred
    idx = np.arange(data.y.size) if cells is None else np.asarray(cells)
    folds = data.folds[idx]
    res = np.full(idx.size, np.nan)
    fits = []
    c2cells = chi2_matrix(data, mu[:, idx], n[:, idx])
    for lab in np.unique(folds):
        test, train = np.flatnonzero(folds == lab), np.flatnonzero(folds != lab)
        c2 = np.nansum(c2cells[:, train], axis=1)
        f = summarize(model, pts, c2)
        j = int(np.argmin(c2))              # predict with the training fit's best point
        res[test] = data.y[idx[test]] - mu[j, idx[test]]
        fits.append({"held_out": str(lab), "estimate": f.best_point})
    return res, fits


def _nearest(pts: list[dict], target: dict) -> int:
    best, bd = 0, math.inf
    for k, p in enumerate(pts):
        d = sum((0.0 if p[c] == v else 1e9) if isinstance(v, str) else (p[c] - v) ** 2
                for c, v in target.items())
        if d < bd:
            best, bd = k, d
    return best


def _bootstrap_indices(data: CellData, n_boot: int, seed: int) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    labels = np.unique(data.folds)
    return [np.concatenate([rng.choice(np.flatnonzero(data.folds == lab),
                                       size=int(np.sum(data.folds == lab)))
                            for lab in labels]) for _ in range(n_boot)]


def forward_selection(data: CellData, candidates: list[str] | None = None, *,
                      max_causes: int = 3, n_boot: int = 2000, seed: int = 0,
                      shape: str = "spheres") -> dict:
    """The selection path: baseline -> +1 -> +2 -> +3 (see the module docstring), with the
    stones as ``shape`` unless "shape" itself is selected; a candidate without runs of that
    shape is left out."""
    names = available_causes(data) if candidates is None else list(candidates)
    boots = _bootstrap_indices(data, n_boot, seed)
    cache: dict = {}

    def evaluate(causes: tuple) -> dict:
        if causes in cache:
            return cache[causes]
        m = Model(causes, shape=shape)
        pts = m.points(data)
        pred = m.predict(data, pts)
        res, fits = held_out(data, m, pts=pts, pred=pred)
        # paired bootstrap of the held-out residuals: the same resampled cells for every model
        boot = np.array([rms(res[b]) for b in boots])
        out = {"model": m, "pts": pts, "pred": pred, "heldout": rms(res), "residuals": res,
               "fold_fits": fits, "boot": boot, "fit": fit(data, m, pts=pts, pred=pred)}
        cache[causes] = out
        return out

    current = evaluate(())
    path = [{"causes": [], "heldout_log_rmse": current["heldout"],
             "heldout_ci": _ci(current["boot"]), "chi2": current["fit"].chi2_min}]
    selected: list[dict] = []
    tried: list[dict] = []
    while len(selected) < max_causes:
        chosen = tuple(s["cause"] for s in selected)
        options = []
        for c in names:
            if c in chosen:
                continue
            try:
                options.append((c, evaluate(chosen + (c,))))
            except FlumeInputError:
                continue          # same axis as a chosen cause
        if not options:
            break
        options.sort(key=lambda o: o[1]["heldout"])
        # a cause the data do not tell from its baseline (see ``located``) is no finding,
        # whatever its held-out gain: its fold fits can land anywhere its likelihood is flat,
        # and a positive gain then is luck of the folds
        unlocated = [c for c, o in options
                     if not located(o["fit"], c, baseline_x(data, c, shape))]
        if len(unlocated) < len(options):
            options = [(c, o) for c, o in options if c not in unlocated]
        name, best = options[0]
        gain = current["boot"] - best["boot"]
        gain_ci = _ci(gain)
        ties = [c for c, o in options[1:]
                if _ci(o["boot"] - best["boot"])[0] <= 0.0]
        step = {"step": len(selected) + 1, "added": name, "causes": list(chosen + (name,)),
                "heldout_log_rmse": best["heldout"], "heldout_ci": _ci(best["boot"]),
                "gain": current["heldout"] - best["heldout"], "gain_ci": gain_ci,
                "chi2": best["fit"].chi2_min, "ties": ties, "not_located": unlocated,
                "estimates": best["fit"].estimate, "cis": best["fit"].ci,
                "closed": best["fit"].closed,
                "fold_fits": best["fold_fits"],
                "others": [{"cause": c, "heldout_log_rmse": o["heldout"]} for c, o in options]}
        tried.append(step)
        if gain_ci[0] <= 0.0 or name in unlocated:
            step["kept"] = False
            pair = None
            if len(selected) + 2 <= max_causes:
                pair = _pair_step(data, evaluate, current, chosen, options, shape,
                                  len(selected) + 1, step)
            if pair is None:
                break
            tried.append(pair)
            step, best = pair, evaluate(tuple(pair["causes"]))
        else:
            step["kept"] = True
        path.append({"causes": step["causes"], "heldout_log_rmse": best["heldout"],
                     "heldout_ci": step["heldout_ci"], "chi2": best["fit"].chi2_min})
        current = best
        selected.extend({"cause": c} for c in step["causes"][len(chosen):])
    final = current["fit"]
    sel = [{"cause": s["cause"], "estimate": final.estimate[s["cause"]],
            "ci": final.ci.get(s["cause"]), "search": final.closed[s["cause"]]}
           for s in selected]
    return {"shape": shape, "path": path, "steps": tried, "selected": sel,
            "final_model": list(final.model.causes), "final_fit": final,
            "final_residuals": current["residuals"], "n_boot": n_boot}


PAIR_CANDIDATES = 4      # the lookahead pairs the best singles only: C(4, 2) = 6 joint refits


def _pair_step(data: CellData, evaluate, current: dict, chosen: tuple, options: list,
               shape: str, number: int, failed: dict) -> dict | None:
    """The lookahead when no single cause is kept: two causes that each mask the other (each
    alone leaves the other's effect in the residuals, so neither single gain clears 0) are
    added together if the pair's gain over the current model excludes 0, each member is
    located in the pair's fit, and the pair beats each member alone (its gain over either
    single excludes 0, so neither rides along).  Only pairs of the best single options that
    lowered the held-out error on their own are tried: a masked cause still helps alone.
    The pairs tried are listed in the ``failed`` single step (``pairs_tried``)."""
    singles = [(c, o) for c, o in options if o["heldout"] < current["heldout"]][:PAIR_CANDIDATES]
    found, failed["pairs_tried"] = [], []
    for (a, oa), (b, ob) in itertools.combinations(singles, 2):
        try:
            both = evaluate(chosen + (a, b))
        except FlumeInputError:
            continue              # one axis (two frame formations, two re-calibrated choices)
        if not all(located(both["fit"], c, baseline_x(data, c, shape)) for c in (a, b)):
            continue
        gain_ci = _ci(current["boot"] - both["boot"])
        over_single = [_ci(o["boot"] - both["boot"])[0] for o in (oa, ob)]
        failed["pairs_tried"].append({"causes": [a, b], "heldout_log_rmse": both["heldout"],
                                      "gain_ci": gain_ci, "gain_over_single_ci_low":
                                      dict(zip((a, b), over_single))})
        if gain_ci[0] > 0.0 and min(over_single) > 0.0:
            found.append((both["heldout"], a, b, both, gain_ci, over_single))
    if not found:
        return None
    _, a, b, both, gain_ci, over_single = min(found, key=lambda f: f[0])
    return {"step": number, "added": f"{a} + {b}", "added_causes": [a, b], "lookahead": True,
            "causes": list(chosen + (a, b)), "heldout_log_rmse": both["heldout"],
            "heldout_ci": _ci(both["boot"]), "gain": current["heldout"] - both["heldout"],
            "gain_ci": gain_ci, "gain_over_single_ci_low": dict(zip((a, b), over_single)),
            "chi2": both["fit"].chi2_min, "ties": [], "not_located": [],
            "estimates": both["fit"].estimate, "cis": both["fit"].ci,
            "closed": both["fit"].closed, "fold_fits": both["fold_fits"],
            "others": [{"cause": f"{x} + {y}", "heldout_log_rmse": h}
                       for h, x, y, *_ in sorted(found, key=lambda f: f[0])],
            "kept": True}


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


def located(fitres: JointFit, cause: str, baseline=None) -> bool:
    """Whether the data locate ``cause`` in ``fitres`` away from its baseline: its search is
    not open at both ends, and its profile chi^2 at the baseline value (others refitted) is
    at least 3.84 above the minimum -- the 95 % likelihood-ratio test of the cause against
    the baseline, the bound that closes a search."""
    if fitres.closed.get(cause) == "open at both ends":
        return False
    prof = fitres.profiles.get(cause, {})
    if baseline is None or not prof:
        return True
    if isinstance(baseline, str) or is_discrete(cause):
        at = prof.get(baseline)
    else:
        xs = np.array(list(prof))
        at = prof[xs[np.argmin(np.abs(xs - baseline))].item()]
    return at is None or at - min(prof.values()) >= CHI2_95


def _ci(x) -> list[float]:
    x = np.asarray(x, float)
    x = x[np.isfinite(x)]
    if not x.size:
        return [math.nan, math.nan]
    lo, hi = np.percentile(x, [2.5, 97.5])
    return [float(lo), float(hi)]
