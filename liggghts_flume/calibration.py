"""Calibration from the laboratory tests: drop tests (Table 4) and heap tests (Table 5).

Result file ``inputs/calibrated.toml`` (``read_calibrated`` / ``write_calibrated``), per shape::

    [clumps.drop]  restitution (LIGGGHTS input COR), damping_ratio (its Eq. 19 ratio),
                   no_tension, simulated_cor (+ _sd, _n), the sweep and the date
    [clumps.heap]  friction, rolling_friction, simulated_repose_deg (+ _sd_deg, _n), ...
    [spheres.drop], [spheres.heap], [targets], [meta]

``ContactModel.calibrated(shape)`` (= ``calibrated_contact``) turns it into the contact model a
flume ``Scenario`` uses by default; a section that is absent leaves Table 6's value.

Sweeps (``calibrate_drop``, ``calibrate_heap``; ``flume calibrate drop|heap``): every sweep point
is one run directory under ``runs/`` (``RunStore``: cached, so a re-run skips finished points),
run in parallel by a process pool (one LIGGGHTS per worker: multisphere LIGGGHTS is serial),
with a progress bar.  Then the input reproducing the target is found by interpolation on the
sweep and *checked by a run at that input* (refined by secant steps until within tolerance);
the achieved value of that last run is what ``simulated_cor`` / ``simulated_repose_deg`` report.
Tables (CSV) and figures (the analogs of Figs. 10 and 12) go to ``results/calibration/``.
"""

from __future__ import annotations

import dataclasses
import math
import os
import time
import tomllib
from dataclasses import dataclass
from datetime import date
from functools import lru_cache
from pathlib import Path

from .contact import ContactModel, cor_from_damping_ratio, damping_ratio_from_cor
from .errors import (FlumeInputError, ReadError, SolverFailed, check_choice, check_int,
                     check_range)

ROOT = Path(__file__).resolve().parent.parent
CALIBRATED_PATH = ROOT / "inputs" / "calibrated.toml"
RESULTS_DIR = ROOT / "results" / "calibration"
SHAPES = ("clumps", "spheres")
SOURCE_PREFIX = "inputs/calibrated.toml"


# --- the calibrated-parameters file ----------------------------------------------------

def read_calibrated(path: Path | str | None = None) -> dict:
    """The calibrated-parameters file as a dict ({} if it does not exist)."""
    path = Path(path) if path is not None else CALIBRATED_PATH
    if not path.exists():
        return {}
    st = path.stat()
    return _read_cached(str(path), st.st_mtime_ns, st.st_size)


@lru_cache(maxsize=8)
def _read_cached(path: str, mtime_ns: int, size: int) -> dict:
    from .calfile import load          # checked as a whole: file, line and key of a problem

    return load(path)


# What a calibration file is a calibration *of*: the contact law, the rolling-resistance model
# and the clump resolution its drop and heap tests ran with ([model]; absent = these defaults).
MODEL_DEFAULTS = {"normal_law": "hooke", "rolling_model": "epsd2", "spheres_per_clump": 12}


def calibration_model(path: Path | str | None = None) -> dict:
    """The file's ``[model]`` table with the defaults filled in, each value checked."""
    from .contact import NORMAL_LAWS, ROLLING_MODELS

    data = read_calibrated(path)
    sec = data.get("model", {})
    unknown = sorted(set(sec) - set(MODEL_DEFAULTS))
    if unknown:
        raise ReadError(f"{path or CALIBRATED_PATH}: [model] has unknown keys "
                        f"{', '.join(unknown)} (allowed: {', '.join(MODEL_DEFAULTS)})")
    out = {**MODEL_DEFAULTS, **sec}
    check_choice("normal_law", out["normal_law"], NORMAL_LAWS)
    check_choice("rolling_model", out["rolling_model"], ROLLING_MODELS)
    check_int("spheres_per_clump", out["spheres_per_clump"], 1, 200)
    return out


def start_calibration_file(path: Path | str, model: dict) -> Path:
    """Make ``path`` a calibration of ``model`` (``MODEL_DEFAULTS``' keys): write its
    ``[model]`` table if the file is new or has none; a file calibrated for another model
    is an error (a calibration belongs to one law, rolling model and resolution)."""
    unknown = sorted(set(model) - set(MODEL_DEFAULTS))
    if unknown:
        raise FlumeInputError("model", ",".join(unknown), f"keys among {', '.join(MODEL_DEFAULTS)}")
    want = {**MODEL_DEFAULTS, **model}
    data = dict(read_calibrated(path))
    if "model" in data:
        have = calibration_model(path)
        if have != want:
            diff = {k: (have[k], want[k]) for k in want if have[k] != want[k]}
            raise FlumeInputError("calibration", str(path),
                                  f"a file of this model (it holds {diff}: (file, asked))")
        return Path(path)
    if any(k in data for k in SHAPES) and want != MODEL_DEFAULTS:
        raise FlumeInputError("calibration", str(path),
                              "a new file (this one holds a calibration of the default model)")
    data["model"] = want
    return write_calibrated(data, path)


def _check_plan_model(plan, path) -> None:
    m = calibration_model(path)
    if plan.spheres_per_clump != m["spheres_per_clump"]:
        raise FlumeInputError("spheres_per_clump", plan.spheres_per_clump,
                              f"{m['spheres_per_clump']}, the resolution of "
                              f"{path or CALIBRATED_PATH} ([model])")


def _model_changes(path) -> dict:
    m = calibration_model(path)
    return {"normal_law": m["normal_law"], "rolling_model": m["rolling_model"]}


def _source_prefix(path) -> str:
    return SOURCE_PREFIX if path is None else _rel(str(path))


def calibrated_contact(shape: str = "clumps", path: Path | str | None = None, *,
                       parts: tuple[str, ...] = ("drop", "heap")) -> ContactModel:
    """Table 6's ContactModel with the calibrated values of ``shape`` from the file.

    ``parts`` selects which calibrations apply (the heap test takes only the drop's damping).
    The ``source`` names the values, not the date, so a run's hash changes only when a
    calibrated value does.  Raises ReadError for a malformed file, FlumeInputError for a
    value outside the ContactModel's range.
    """
    check_choice("shape", shape, SHAPES)
    for p in parts:
        check_choice("parts", p, ("drop", "heap"))
    sec = read_calibrated(path).get(shape, {})
    changes, notes = {}, []
    if "drop" in parts and "drop" in sec:
        d = sec["drop"]
        e = float(d["restitution"])
        changes.update(restitution=e, wall_restitution=None,
                       damping_ratio=damping_ratio_from_cor(e), no_tension=bool(d["no_tension"]))
        notes.append(f"drop-test restitution {e:.6g} (limitForce "
                     f"{'on' if d['no_tension'] else 'off'})")
    if "heap" in parts and "heap" in sec:
        h = sec["heap"]
        changes.update(friction=float(h["friction"]), wall_friction=None,
                       rolling_friction=float(h["rolling_friction"]))
        notes.append(f"heap-test friction {float(h['friction']):.6g}"
                     + (f", rolling friction {float(h['rolling_friction']):.6g}"
                        if float(h["rolling_friction"]) > 0 else ""))
    kept = "" if len(notes) == 2 else "; other values Table 6"
    model = _model_changes(path)
    if model != {k: MODEL_DEFAULTS[k] for k in model}:
        notes.insert(0, f"{model['normal_law']} law, {model['rolling_model']} rolling model")
    if not notes:
        return ContactModel()
    return ContactModel(**changes, **model,
                        source=f"{_source_prefix(path)} [{shape}]: " + ", ".join(notes) + kept)


def write_calibrated(data: dict, path: Path | str | None = None) -> Path:
    """Write the file (TOML, with a header saying what it is and how it is made)."""
    import tomli_w

    path = Path(path) if path is not None else CALIBRATED_PATH
    header = (
        "# Calibrated contact parameters of liggghts-flume, per stone shape.\n"
        "# Written by `flume calibrate drop` (drop tests, Table 4) and `flume calibrate heap`\n"
        "# (heap tests, Table 5) of Meguid et al. (2017); do not edit by hand: re-run them.\n"
        "# Flume runs use these values by default (ContactModel.calibrated(shape)); a Scenario\n"
        "# given contact=... uses its own.  restitution = the coefficientRestitution given to\n"
        "# LIGGGHTS (hooke); damping_ratio = its Eq. 19 equivalent; simulated_* = what a run at\n"
        "# the calibrated input gave (mean, SD over the ensemble, n).\n\n")
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".toml.tmp")
    tmp.write_text(header + tomli_w.dumps(_plain(data)), encoding="utf-8")
    os.replace(tmp, path)
    return path


def _plain(obj):
    """numpy scalars and tuples -> TOML-writable Python values; NaN -> dropped."""
    if isinstance(obj, dict):
        return {str(k): _plain(v) for k, v in obj.items()
                if not (isinstance(v, float) and math.isnan(v)) and v is not None}
    if isinstance(obj, (list, tuple)):
        return [_plain(v) for v in obj]
    if hasattr(obj, "item"):
        return obj.item()
    return obj


# --- sweep plans -----------------------------------------------------------------------

TARGET_COR = 0.30             # Table 4 (printed mean; SD 0.01)
TARGET_COR_SD = 0.01
TARGET_REPOSE_DEG = 26.2      # Table 5 (SD 0.46)
TARGET_REPOSE_SD_DEG = 0.46
PAPER_DAMPING_RATIO = 0.28    # Table 6 / "Damping Ratio and Coefficient of Restitution"
PAPER_FRICTION = 0.38         # Table 6 / "Coefficient of Friction"


@dataclass(frozen=True)
class DropPlan:
    """What ``calibrate_drop`` runs (defaults: the full calibration, about 4 min on 2 cores).

    8 damping ratios (0 to 0.685: LIGGGHTS needs an input COR > 0.05, i.e. beta < 0.690)
    x 2 modes x 2 shapes = 32 runs, each an ensemble of
    ``n_orientations`` x 12 templates = 120 drops (12 sphere sizes or 12 clump templates);
    then verification runs at the interpolated input (no-tension mode, both shapes) until the
    simulated COR is within ``tolerance`` of 0.30.
    """

    damping_ratios: tuple[float, ...] = (0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.685)
    shapes: tuple[str, ...] = SHAPES
    modes: tuple[bool, ...] = (True, False)    # no_tension: limitForce on (M_d 3) / off (M_d 0)
    n_orientations: int = 10
    target_cor: float = TARGET_COR
    tolerance: float = 0.005
    max_refinements: int = 3
    spheres_per_clump: int = 12            # the clump resolution calibrated

    def __post_init__(self):
        check_int("spheres_per_clump", self.spheres_per_clump, 1, 200)
        if not self.damping_ratios:
            raise FlumeInputError("damping_ratios", self.damping_ratios, "at least one value")
        for s in self.shapes:
            check_choice("shapes", s, SHAPES)
        check_int("n_orientations", self.n_orientations, 1, 1000)
        check_int("max_refinements", self.max_refinements, 0, 10)

    @classmethod
    def quick(cls) -> "DropPlan":
        """A smoke test of the whole chain (about a minute): coarse, 2 orientations."""
        return cls(damping_ratios=(0.0, 0.3, 0.5, 0.685), n_orientations=2,
                   tolerance=0.03, max_refinements=1)

    def tests(self, base_contacts: dict | None = None):
        """The sweep's runs; ``base_contacts`` (shape -> ContactModel) give all but the damping
        (default Table 6)."""
        from .experiments.drop import DropTest

        base_contacts = base_contacts or {}
        return [DropTest(shape=s, damping_ratio=b, no_tension=m, n_orientations=self.n_orientations,
                         base_contact=base_contacts.get(s, ContactModel()),
                         spheres_per_clump=self.spheres_per_clump)
                for s in self.shapes for m in self.modes for b in self.damping_ratios]


@dataclass(frozen=True)
class HeapPlan:
    """What ``calibrate_heap`` runs (defaults: 10-15 min on 2 cores).

    For each shape, in one parallel batch: a friction sweep without rolling friction
    (``frictions`` x ``seeds`` heaps; spheres ``sphere_seeds``: without rolling resistance they
    do not stand as a heap) and a rolling-friction sweep at the paper's friction
    (``rolling_frictions`` x ``seeds`` at ``rolling_at_friction``).  The friction is calibrated
    if its sweep brackets 26.2 deg, else the rolling friction at 0.38; then ``verify_seeds``
    heaps at the interpolated value, refined (secant step) if their mean misses the target by
    more than ``tolerance_deg``.  Heaps use ``timestep_safety`` (10 steps per shortest contact,
    3x the flume's time step: a heap forms slowly and its angle does not change with it).
    """

    frictions: tuple[float, ...] = (0.2, 0.38, 0.6, 1.0, 1.5)
    seeds: tuple[int, ...] = (1, 2, 3)
    sphere_seeds: tuple[int, ...] = (1,)
    rolling_frictions: tuple[float, ...] = (0.1, 0.3, 0.6, 1.0)
    rolling_at_friction: float = PAPER_FRICTION
    verify_seeds: tuple[int, ...] = tuple(range(11, 27))       # 16 heaps: SD 3-4 deg a heap
    shapes: tuple[str, ...] = SHAPES
    n_stones: int | None = None               # None: the whole C1 cluster (53 stones)
    timestep_safety: float | None = 10.0      # None: the flume's (ContactModel default, 30)
    target_deg: float = TARGET_REPOSE_DEG
    tolerance_deg: float = 1.0
    max_refinements: int = 3
    spheres_per_clump: int = 12               # the clump resolution calibrated

    def __post_init__(self):
        check_int("spheres_per_clump", self.spheres_per_clump, 1, 200)
        if not self.frictions or not self.seeds or not self.verify_seeds:
            raise FlumeInputError("frictions/seeds", (self.frictions, self.seeds),
                                  "at least one friction and one seed")
        for mu in self.frictions:
            check_range("frictions", mu, 0.0, 10.0, lo_open=True)
        for r in self.rolling_frictions:
            check_range("rolling_frictions", r, 0.0, 1.0)
        for s in self.shapes:
            check_choice("shapes", s, SHAPES)
        check_int("max_refinements", self.max_refinements, 0, 10)

    @classmethod
    def quick(cls) -> "HeapPlan":
        """A smoke test of the whole chain (a few minutes): two values a sweep, one heap each."""
        return cls(frictions=(0.2, 0.8), seeds=(1,), sphere_seeds=(1,),
                   rolling_frictions=(0.1, 1.0), verify_seeds=(11,), tolerance_deg=10.0,
                   max_refinements=0)


# --- the pool --------------------------------------------------------------------------

def default_workers() -> int:
    return max(1, os.cpu_count() or 1)


def run_parallel(fn, items: list, *, workers: int | None = None, desc: str = "runs") -> list:
    """``[fn(item) for item in items]`` in a process pool (spawned workers), with a progress
    bar; results in the order of ``items``.  A failing item raises here (the others finish)."""
    from concurrent.futures import as_completed

    from .interrupts import call_in_worker, spawn_pool, stop_pool
    from .progress import progress_bar

    workers = check_int("workers", workers if workers is not None else default_workers(), 1, 256)
    results = [None] * len(items)
    bar = progress_bar(len(items), desc, "runs", "{l_bar}{bar}{r_bar}", fmt_n=lambda v: f"{v:.0f}")
    try:
        if workers == 1 or len(items) <= 1:
            for i, item in enumerate(items):
                results[i] = fn(item)
                bar.update()
            return results
        # interrupts.spawn_pool/stop_pool: on SIGINT/SIGTERM the workers stop their LIGGGHTS
        pool = spawn_pool(min(workers, len(items)))
        try:
            futures = {pool.submit(call_in_worker, fn, item): i for i, item in enumerate(items)}
            errors = []
            for fut in as_completed(futures):
                try:
                    results[futures[fut]] = fut.result()
                except Exception as err:            # re-raised below, after the others
                    errors.append(err)
                bar.update()
        except BaseException:
            stop_pool(pool)
            raise
        pool.shutdown(wait=True)
        if errors:
            raise errors[0]
        return results
    finally:
        bar.close()


def _utc_now() -> str:
    """Now, in the manifests' format (a run created before it was asked for was cached)."""
    from datetime import datetime, timezone

    return datetime.now(timezone.utc).isoformat(timespec="seconds")


def _drop_point(job) -> dict:
    """Worker: one drop run (from the store or run now) -> its row of the sweep table."""
    from .experiments.drop import run_drop
    from .runstore import RunStore

    test, store_root = job
    t0 = _utc_now()
    rec = run_drop(test, store=RunStore(store_root))
    r = rec.manifest["rebound"]
    return {"shape": test.shape, "no_tension": test.no_tension, "mode": test.mode,
            "damping_ratio": test.damping_ratio, "restitution_input": test.cor_input,
            "eq19_cor": test.cor_input, "cor": r["cor_mean"], "cor_sd": r["cor_sd"],
            "n_drops": r["n_drops"], "cor_velocity": r["cor_velocity_mean"],
            "cor_velocity_sd": r["cor_velocity_sd"],
            "rebounded_fraction": r["rebounded_fraction"],
            "h_impact_m": r["h_impact_mean_m"], "timestep_s": rec.manifest["timestep_s"],
            "run_wallclock_s": rec.manifest["wallclock_s"],
            "cached": rec.manifest["created_utc"] <= t0, "run_dir": str(rec.path)}


def _heap_point(job) -> dict:
    """Worker: one heap run -> its row of the sweep table."""
    from .experiments.heap import measure_heap, run_heap
    from .runstore import RunStore

    test, store_root = job
    t0 = _utc_now()
    try:
        rec = run_heap(test, store=RunStore(store_root))
    except SolverFailed as err:
        # one heap that LIGGGHTS cannot finish (a sphere ejected from the domain) is a failed
        # point of the table, not the end of the calibration; it is counted in the file
        return {"shape": test.shape, "friction": test.friction,
                "rolling_friction": test.rolling_friction, "seed": test.seed,
                "repose_deg": math.nan, "at_rest": False, "cached": False, "run_dir": "",
                "failed": (err.error_line or str(err))[:300]}
    m = rec.manifest
    try:        # measured again from the final spheres: the method may be newer than the run
        r = measure_heap(rec.path, toe_height_m=m["median_d_eq_m"]).to_dict()
    except ValueError as err:
        r = {"angle_deg": math.nan, "error": str(err)}
    return {"shape": test.shape, "friction": test.friction,
            "rolling_friction": test.rolling_friction, "seed": test.seed,
            "n_stones": m["n_stones_expected"], "repose_deg": r["angle_deg"],
            "flank_deg": r.get("flank_angle_deg", math.nan),
            "sector_sd_deg": r.get("sector_sd_deg", math.nan),
            "crest_height_m": r.get("crest_height_m", math.nan),
            "toe_distance_m": r.get("toe_distance_m", math.nan),
            "collapsed": bool(r.get("collapsed", False)), "at_rest": m["at_rest"],
            "creep_m": m.get("creep_m", math.nan), "end_time_s": m["end_time_s"],
            "restitution_input": m["contact_derived"]["restitution_input"],
            "timestep_s": m["timestep_s"], "run_wallclock_s": m["wallclock_s"],
            "cached": m["created_utc"] <= t0, "run_dir": str(rec.path)}


# --- fitting ---------------------------------------------------------------------------

def monotone(y, increasing: bool = True, weights=None):
    """Pool-adjacent-violators: the closest monotone sequence to ``y`` (weighted least
    squares; ``weights`` e.g. the number of heaps behind each mean)."""
    import numpy as np

    y = np.asarray(y, float)
    w_in = np.ones(len(y)) if weights is None else np.asarray(weights, float)
    sign = 1.0 if increasing else -1.0
    vals, weights_, counts = [], [], []
    for v, w in zip(sign * y, w_in):
        vals.append(v)
        weights_.append(w)
        counts.append(1)
        while len(vals) > 1 and vals[-2] > vals[-1]:
            w2 = weights_[-2] + weights_[-1]
            v2 = (vals[-2] * weights_[-2] + vals[-1] * weights_[-1]) / w2
            c = counts[-2] + counts[-1]
            vals[-2:], weights_[-2:], counts[-2:] = [v2], [w2], [c]
    return sign * np.repeat(vals, counts)


def crossing(x, y, target: float, *, increasing: bool, weights=None) -> float:
    """The x where the monotone fit of y(x) crosses ``target`` (linear between points);
    NaN if the sweep does not bracket it."""
    import numpy as np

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


def _secant(points, target: float, *, increasing: bool, lo: float, hi: float) -> float:
    """Next input from all points so far, (input, output) or (input, output, weight): the
    crossing of their (weighted) monotone fit."""
    pts = sorted(p if len(p) == 3 else (p[0], p[1], 1.0) for p in points)
    xs, ys, ws = zip(*pts)
    x = crossing(xs, ys, target, increasing=increasing, weights=ws)
    if not math.isfinite(x):
        raise ValueError(f"the sweep does not bracket the target {target:g}: outputs "
                         f"{[round(v, 4) for v in ys]} at {[round(v, 4) for v in xs]}")
    return float(min(max(x, lo), hi))


# --- the drop-test calibration ---------------------------------------------------------

def calibrate_drop(plan: DropPlan | None = None, *, store_root: Path | str = "runs",
                   workers: int | None = None, out_dir: Path | str | None = None,
                   path: Path | str | None = None) -> dict:
    """Sweep, find and check the damping input giving COR 0.30 in no-tension mode (both shapes);
    write the ``[shape.drop]`` sections of the file, the CSV tables and the Fig. 10 analog.

    Returns a summary: per shape the calibrated input, the achieved COR and the comparisons.
    """
    import pandas as pd

    from .experiments.drop import DROP_HEIGHT_M, TABLE_4

    plan = plan or DropPlan(spheres_per_clump=calibration_model(path)["spheres_per_clump"])
    _check_plan_model(plan, path)
    out_dir = Path(out_dir) if out_dir is not None else RESULTS_DIR
    out_dir.mkdir(parents=True, exist_ok=True)
    store_root = str(store_root)
    t0 = time.monotonic()
    # the stones drop with the heap test's friction and rolling friction where they exist (the
    # rolling friction changes a clump's rebound: 0.298 -> 0.322 at 0.64), so that the two
    # calibrations agree once drop -> heap -> drop has run (make calibrate)
    base = {s: calibrated_contact(s, path, parts=("heap",)) for s in plan.shapes}
    tests = plan.tests(base)
    first = {s: next(t for t in tests if t.shape == s) for s in plan.shapes}
    sweep = pd.DataFrame(run_parallel(_drop_point, [(t, store_root) for t in tests],
                                      workers=workers, desc="drop sweep"))
    sweep["stage"] = "sweep"

    def curve(shape, no_tension):
        c = sweep[(sweep["shape"] == shape) & (sweep["no_tension"] == no_tension)]
        return list(zip(c["damping_ratio"], c["cor"]))

    # the no-tension input reproducing the target: interpolate, run, refine (secant steps)
    points = {s: curve(s, True) for s in plan.shapes}
    beta = {s: _secant(points[s], plan.target_cor, increasing=False, lo=0.0, hi=0.685)
            for s in plan.shapes}
    verify_rows, done = [], {}
    for it in range(plan.max_refinements + 1):
        todo = [s for s in plan.shapes if s not in done]
        if not todo:
            break
        jobs = [(first[s].replace(damping_ratio=beta[s], no_tension=True), store_root)
                for s in todo]
        for s, row in zip(todo, run_parallel(_drop_point, jobs, workers=workers,
                                             desc=f"drop check {it + 1}")):
            row["stage"] = f"check {it + 1}"
            verify_rows.append(row)
            points[s].append((row["damping_ratio"], row["cor"]))
            if abs(row["cor"] - plan.target_cor) <= plan.tolerance or it == plan.max_refinements:
                done[s] = row
            else:
                beta[s] = _secant(points[s], plan.target_cor, increasing=False, lo=0.0,
                                  hi=0.685)
    verify = pd.DataFrame(verify_rows)
    table = pd.concat([sweep, verify], ignore_index=True)
    table.drop(columns=["cached"]).to_csv(out_dir / "drop_sweep.csv", index=False)

    data = dict(read_calibrated(path))
    today = date.today().isoformat()
    version = _liggghts_version()
    summary = {}
    for s in plan.shapes:
        row = done[s]
        tension_beta = crossing(*zip(*curve(s, False)), plan.target_cor, increasing=False) \
            if plan.modes.count(False) else math.nan
        no_t = sorted(curve(s, True))
        cor_at_paper = _interp(no_t, PAPER_DAMPING_RATIO)
        sec = {
            "restitution": row["restitution_input"],
            "damping_ratio": row["damping_ratio"],
            "no_tension": True,
            "simulated_cor": row["cor"], "simulated_cor_sd": row["cor_sd"],
            "simulated_cor_n": int(row["n_drops"]),
            "simulated_cor_velocity": row["cor_velocity"],
            "simulated_cor_velocity_sd": row["cor_velocity_sd"],
            "within_tolerance": bool(abs(row["cor"] - plan.target_cor) <= plan.tolerance),
            "tolerance": plan.tolerance,
            "damping_ratio_tension_mode": tension_beta,
            "eq19_damping_ratio": damping_ratio_from_cor(plan.target_cor),
            "paper_damping_ratio": PAPER_DAMPING_RATIO,
            "simulated_cor_at_paper_damping_ratio": cor_at_paper,
            "friction": base[s].friction, "rolling_friction": base[s].rolling_friction,
            "contact_from": base[s].source,
            "drop_height_m": DROP_HEIGHT_M, "n_orientations": plan.n_orientations,
            "ensemble": f"{int(row['n_drops'])} drops: {plan.n_orientations} random "
                        f"orientations x 12 templates of C1 (seed 1, as the flume)",
            "cor_definition": "sqrt((z_apex - z_contact) / H_i) of the centre of mass (Eq. 20)",
            "sweep_damping_ratios": list(plan.damping_ratios),
            "check_runs": int((verify["shape"] == s).sum()),
            "run_dir": _rel(row["run_dir"]),
            "timestep_s": row["timestep_s"],
            "liggghts_version": version, "date": today,
        }
        data.setdefault(s, {})["drop"] = sec
        summary[s] = sec
    wall = time.monotonic() - t0
    data["targets"] = {**data.get("targets", {}), **_targets(TABLE_4)}
    data["meta"] = {**data.get("meta", {}), **_meta(version), "drop_date": today,
                    "drop_wallclock_s": round(wall, 1),
                    "drop_runs": int(len(table)),
                    "drop_runs_computed": int((~table["cached"]).sum())}
    toml_path = write_calibrated(data, path)

    from postproc.calibration_figures import plot_drop_sweep

    fig = plot_drop_sweep(table, summary, out_dir / "drop_cor_vs_damping.png",
                          target=(plan.target_cor, TARGET_COR_SD))
    return {"shapes": summary, "wallclock_s": wall, "runs": int(len(table)),
            "computed": int((~table["cached"]).sum()), "toml": str(toml_path),
            "figure": str(fig), "table": str(out_dir / "drop_sweep.csv")}


def _interp(points, x: float) -> float:
    import numpy as np

    xs, ys = zip(*sorted(points))
    if not xs[0] <= x <= xs[-1]:
        return math.nan
    return float(np.interp(x, xs, ys))


def _rel(p: str) -> str:
    try:
        return str(Path(p).resolve().relative_to(ROOT))
    except ValueError:
        return str(p)


def _liggghts_version() -> str:
    from .runner import liggghts_version

    return liggghts_version()


def _targets(table4: dict | None = None, table5: dict | None = None) -> dict:
    out = {}
    if table4 is not None:
        out.update(cor=TARGET_COR, cor_sd=TARGET_COR_SD, cor_source=table4["source"],
                   drop_height_m=1.0,
                   drop_height_note="inferred from Table 4: printed CORs = sqrt(h/H) for H in "
                                    "[0.971, 1.028] m, least squares 0.9986 m")
    if table5 is not None:
        out.update(repose_deg=TARGET_REPOSE_DEG, repose_sd_deg=TARGET_REPOSE_SD_DEG,
                   repose_source=table5["source"])
    return out


def _meta(version: str) -> dict:
    from . import __version__

    return {"liggghts_version": version, "liggghts_flume_version": __version__,
            "cpu_count": os.cpu_count() or 0}


# --- the heap-test calibration ---------------------------------------------------------

def calibrate_heap(plan: HeapPlan | None = None, *, store_root: Path | str = "runs",
                   workers: int | None = None, out_dir: Path | str | None = None,
                   path: Path | str | None = None) -> dict:
    """Sweep, find and check the friction (else the rolling friction at 0.38) giving 26.2 deg
    for each shape, with the damping of the drop calibration in the file; write the
    ``[shape.heap]`` sections, the CSV table and the Fig. 12 analog; check the drop COR again
    with the final friction.  Returns a summary per shape.
    """
    import numpy as np
    import pandas as pd

    from .experiments.drop import DropTest
    from .experiments.heap import TABLE_5, HeapTest

    plan = plan or HeapPlan(spheres_per_clump=calibration_model(path)["spheres_per_clump"])
    _check_plan_model(plan, path)
    out_dir = Path(out_dir) if out_dir is not None else RESULTS_DIR
    out_dir.mkdir(parents=True, exist_ok=True)
    store_root = str(store_root)
    t0 = time.monotonic()
    target = plan.target_deg
    base = {}
    for s in plan.shapes:
        c = calibrated_contact(s, path, parts=("drop",))
        if plan.timestep_safety is not None:
            c = dataclasses.replace(c, timestep_safety=plan.timestep_safety)
        base[s] = HeapTest(shape=s, base_contact=c, n_stones=plan.n_stones,
                           spheres_per_clump=plan.spheres_per_clump)
    frames = []

    def run(tests, desc, stages):
        rows = run_parallel(_heap_point, [(t, store_root) for t in tests], workers=workers,
                            desc=desc)
        for r, st in zip(rows, stages):
            r["stage"] = st
        frames.append(pd.DataFrame(rows))
        return pd.concat(frames, ignore_index=True)

    # 1. both sweeps for both shapes, in one batch
    tests, stages = [], []
    for s in plan.shapes:
        seeds = plan.seeds if s == "clumps" else plan.sphere_seeds
        for mu in plan.frictions:
            for sd in seeds:
                tests.append(base[s].replace(friction=mu, seed=sd))
                stages.append("friction sweep")
        for r in plan.rolling_frictions:
            for sd in plan.seeds:
                tests.append(base[s].replace(friction=plan.rolling_at_friction,
                                             rolling_friction=r, seed=sd))
                stages.append("rolling sweep")
    table = run(tests, "heap sweeps", stages)

    def means(shape, stage, var):
        c = table[(table["shape"] == shape) & (table["stage"] == stage)]
        g = c.groupby(var)["repose_deg"].agg(["mean", "count"])
        return [(float(x), float(r["mean"]), float(r["count"])) for x, r in g.iterrows()
                if r["count"] > 0]                  # a point whose heaps all failed: none

    # 2. what to calibrate: the friction if its sweep brackets the target, else the rolling
    # friction at the paper's friction; else the closest sweep point (flagged)
    choice = {}
    for s in plan.shapes:
        pts_f = means(s, "friction sweep", "friction")
        pts_r = means(s, "rolling sweep", "rolling_friction")

        def cross(pts):
            if not pts:
                return math.nan
            xs, ys, ws = zip(*pts)
            return crossing(xs, ys, target, increasing=True, weights=ws)

        x = cross(pts_f)
        if math.isfinite(x):
            choice[s] = {"var": "friction", "x": x, "points": pts_f, "bracketed": True}
            continue
        x = cross(pts_r)
        if math.isfinite(x):
            choice[s] = {"var": "rolling_friction", "x": x, "points": pts_r, "bracketed": True}
            continue
        best = min(pts_r + pts_f, key=lambda p: abs(p[1] - target))
        var = "rolling_friction" if best in pts_r else "friction"
        choice[s] = {"var": var, "x": best[0], "points": pts_r if var != "friction" else pts_f,
                     "bracketed": False}

    def test_for(s, var, x):
        t = base[s]
        if var == "friction":
            return t.replace(friction=x)
        return t.replace(friction=plan.rolling_at_friction, rolling_friction=x)

    # 3. heaps at the chosen values; a secant step where their mean misses the target
    checks, pending = {}, list(plan.shapes)
    for it in range(plan.max_refinements + 1):
        if it > 0:
            again = []
            for s in pending:
                ch = choice[s]
                if abs(checks[s]["mean"] - target) <= plan.tolerance_deg or not ch["bracketed"]:
                    continue
                ch["points"] = ch["points"] + [(ch["x"], checks[s]["mean"], checks[s]["n"])]
                lo, hi = ((0.0, 1.0) if ch["var"] == "rolling_friction"
                          else (0.5 * min(plan.frictions), 1.5 * max(plan.frictions)))
                try:
                    ch["x"] = _secant(ch["points"], target, increasing=True, lo=lo, hi=hi)
                except ValueError:      # the check fell outside the monotone fit: keep it
                    continue
                again.append(s)
            pending = again
        if not pending:
            break
        stage = f"check {it + 1}"
        tests, stages = [], []
        for s in pending:
            for sd in plan.verify_seeds:
                tests.append(test_for(s, choice[s]["var"], choice[s]["x"]).replace(seed=sd))
                stages.append(stage)
        table = run(tests, f"heap check {it + 1}", stages)
        for s in pending:
            rows = table[(table["shape"] == s) & (table["stage"] == stage)]
            checks[s] = {"stage": stage, "mean": float(rows["repose_deg"].mean()),
                         "n": float(rows["repose_deg"].notna().sum())}

    # 4. the drop COR again with the final friction (the drop calibration used Table 6's 0.38)
    cal = read_calibrated(path)
    drop_jobs = []
    for s in checks:
        d = cal.get(s, {}).get("drop")
        if d is None:
            continue
        rows = table[(table["shape"] == s) & (table["stage"] == checks[s]["stage"])]
        drop_jobs.append((s, DropTest(
            shape=s, damping_ratio=float(d["damping_ratio"]), no_tension=True,
            n_orientations=int(d.get("n_orientations", 10)),
            spheres_per_clump=plan.spheres_per_clump,
            base_contact=ContactModel(friction=float(rows["friction"].iloc[0]),
                                      rolling_friction=float(rows["rolling_friction"].iloc[0]),
                                      **_model_changes(path)))))
    drop_rows = {}
    if drop_jobs:
        got = run_parallel(_drop_point, [(dt, store_root) for _, dt in drop_jobs],
                           workers=workers, desc="drop at the final friction")
        drop_rows = {s: r for (s, _), r in zip(drop_jobs, got)}
    table.drop(columns=["cached"]).to_csv(out_dir / "heap_sweep.csv", index=False)

    today = date.today().isoformat()
    version = _liggghts_version()
    data = dict(read_calibrated(path))
    results = {}
    for s, ch in checks.items():
        rows = table[(table["shape"] == s) & (table["stage"] == ch["stage"])]
        ang = rows["repose_deg"].to_numpy(dtype=float)
        flank = rows["flank_deg"].to_numpy(dtype=float)
        c = choice[s]
        sec = {
            "friction": float(rows["friction"].iloc[0]),
            "rolling_friction": float(rows["rolling_friction"].iloc[0]),
            "calibrated": c["var"],
            "bracketed": c["bracketed"],
            "simulated_repose_deg": float(ang.mean()),
            "simulated_repose_sd_deg": float(ang.std(ddof=1)) if len(ang) > 1 else math.nan,
            "simulated_repose_sem_deg": float(ang.std(ddof=1) / math.sqrt(len(ang)))
            if len(ang) > 1 else math.nan,
            "simulated_repose_n": int(len(ang)),
            "within_tolerance": bool(abs(ang.mean() - target) <= plan.tolerance_deg),
            "tolerance_deg": plan.tolerance_deg,
            "heaps_deg": [round(float(a), 3) for a in ang],
            "simulated_flank_deg": float(np.nanmean(flank)),
            "seeds": [int(v) for v in rows["seed"]],
            "n_stones": int(rows["n_stones"].iloc[0]),
            "paper_friction": PAPER_FRICTION,
            "restitution": float(rows["restitution_input"].iloc[0]),
            "timestep_safety": plan.timestep_safety,
            "sweep": [[float(v) for v in p] for p in sorted(c["points"])],
            "sweep_columns": [c["var"], "mean_repose_deg", "heaps"],
            "all_at_rest": bool(rows["at_rest"].all()),
            "failed_heaps": int(rows["failed"].notna().sum()) if "failed" in rows else 0,
            "failed_sweep_heaps": int(table.loc[table["shape"] == s, "failed"].notna().sum())
            if "failed" in table else 0,
            "max_creep_m": float(rows["creep_m"].max()),
            "method": "postproc/repose.py: line from the heap's top to its toe on the ring "
                      "envelope of the ray-cast surface about the hopper's inner corner, 0-90 deg",
            "run_dirs": [_rel(p) for p in rows["run_dir"] if p],
            "liggghts_version": version, "date": today,
        }
        if c["var"] == "rolling_friction":
            sec["note"] = (f"friction alone (swept {min(plan.frictions):g}-"
                           f"{max(plan.frictions):g}, no rolling friction) does not raise the "
                           f"heap to {target:g} deg: the rolling friction (epsd2) is calibrated "
                           f"at the paper's friction {plan.rolling_at_friction:g}")
        if not c["bracketed"]:
            sec["note"] = (f"no swept value reaches {target:g} deg: the closest sweep point is "
                           "used and the calibration misses the target")
        if s in drop_rows:
            sec["simulated_cor_at_this_friction"] = drop_rows[s]["cor"]
            sec["simulated_cor_at_this_friction_sd"] = drop_rows[s]["cor_sd"]
        data.setdefault(s, {})["heap"] = sec
        results[s] = sec
    wall = time.monotonic() - t0
    data["targets"] = {**data.get("targets", {}), **_targets(None, TABLE_5)}
    data["meta"] = {**data.get("meta", {}), **_meta(version), "heap_date": today,
                    "heap_wallclock_s": round(wall, 1), "heap_runs": int(len(table)),
                    "heap_runs_computed": int((~table["cached"]).sum())}
    toml_path = write_calibrated(data, path)

    from postproc.calibration_figures import plot_heap_profile, plot_heap_sweep

    fig = plot_heap_sweep(table, results, out_dir / "heap_repose_vs_friction.png",
                          target=(target, TARGET_REPOSE_SD_DEG), paper_friction=PAPER_FRICTION,
                          rolling_at_friction=plan.rolling_at_friction)
    profiles = []
    for s, sec in results.items():
        run_dir = ROOT / sec["run_dirs"][0] if not Path(sec["run_dirs"][0]).is_absolute() \
            else Path(sec["run_dirs"][0])
        title = (f"{s}: friction {sec['friction']:.3g}"
                 + (f", rolling friction {sec['rolling_friction']:.3g}"
                    if sec["rolling_friction"] else "") + f" (seed {sec['seeds'][0]})")
        profiles.append(str(plot_heap_profile(run_dir, out_dir / f"heap_profile_{s}.png",
                                              title=title)))
    return {"shapes": results, "wallclock_s": wall, "runs": int(len(table)),
            "computed": int((~table["cached"]).sum()), "toml": str(toml_path),
            "figures": [str(fig), *profiles], "table": str(out_dir / "heap_sweep.csv"),
            "drop_at_final_friction": {s: r["cor"] for s, r in drop_rows.items()}}
