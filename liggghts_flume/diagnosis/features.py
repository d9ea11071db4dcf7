"""What each finished run contributes to a diagnosis, as a compact table.

For every run and measured location (the wall pad, and the landing pad before the wall) the
expected sensed peak (``postproc.pad_response``) on a grid of pad models: every combination of

* the frame: integrating over a window at 100 frames/s (``SENSOR_WINDOWS_S``), or an
  instantaneous scan at a frame rate (``SCAN_RATES_HZ``);
* the dielectric's response time (``RESPONSE_TIMES_S``, 0 = none);
* the wall cells' capacity (``CAPACITIES_KPA``; landing cells keep the rated ratio 138/345).

The ranges are what a capacitive tactile array could have, wide enough that a fit to Tables
2-3 closes inside them (issue 15: a search that ends at its range's end is not a finding).
The table, with the runs' identities (cluster, angle, offset, shape, seed and the model's
run-cause values), is all the fits and the forward selection read: committed as
``results/diagnosis/features.csv.gz`` it lets a fresh clone diagnose without LIGGGHTS.
"""

from __future__ import annotations

import json
import os
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context
from pathlib import Path

import pandas as pd
from postproc.pad_response import (BASE_CAPACITY_PA, BASE_RATE_HZ, BASE_RESPONSE_S,  # noqa: F401
                                   BASE_WINDOW_S, WALL_CAPACITY_PA)

from ..progress import counter

from ..atomic import writing
from ..contact import SURFACE_PROPERTIES, SURFACES
from ..errors import ReadError

# The baseline pad (postproc.pad_response, its one home): integrating frames of 10 ms at
# 100 Hz, no lag, the rated capacities
BASE_CAPACITY_KPA = WALL_CAPACITY_PA / 1e3
BASE_TO_WALL_CAPACITY = BASE_CAPACITY_PA / WALL_CAPACITY_PA   # landing / wall pad ratings

SENSOR_WINDOWS_S = (0.001, 0.002, 0.005, 0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1.0, 2.0)
SCAN_RATES_HZ = (1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0, 200.0, 500.0, 1000.0, 2000.0)
RESPONSE_TIMES_S = (0.0, 1e-4, 3e-4, 1e-3, 3e-3, 0.01, 0.03, 0.1, 0.3, 1.0)
CAPACITIES_KPA = (3.0, 10.0, 30.0, 100.0, 345.0, 1000.0, 3000.0)

LOCATION_PAD = {"wall": "wall_pad", "base": "base_pad_wall"}
# run causes: the contact inputs LIGGGHTS was given (a variant run differs from its shape's
# baseline in one of them, or in the bed)
# Per surface (contact.SURFACES): its friction and restitution inputs and its modulus ratio
SURFACE_COLUMNS = tuple(f"{srf}_{prop}" for srf in SURFACES for prop in SURFACE_PROPERTIES)
RUN_CAUSE_COLUMNS = ("friction", "wall_friction", "restitution", "wall_restitution",
                     "rolling_friction", *SURFACE_COLUMNS)
# model choices that come with a calibration of their own (diagnosis/recalibrated.py): a run
# that differs from its shape's baseline in one of them is that choice's variant, whatever its
# re-calibrated contact inputs are.  Value for runs written before the column existed.
MODEL_COLUMNS = {"normal_law": "hooke", "rolling_model": "epsd2", "spheres_per_clump": 12,
                 "stiffness_mapping": "pfc_deformability", "stone_shape": "rounded-v1"}
# a model choice that comes with others: a run whose differing model columns are the head and
# some of its members is a variant of the head alone (issue 26: the faceted-v1 stones were
# calibrated at 24 spheres a clump, so they differ in both)
MODEL_GROUPS = {"stone_shape": ("spheres_per_clump",)}
RUN_CAUSE_DEFAULTS = {f"{srf}_modulus_ratio": 1.0 for srf in SURFACES}
# a column that, where a table lacks it, equals another: tables written before every surface
# was a material of its own had one material for the chute, its walls, box and frame (the
# flume surface), one for the run-out floor with its landing pads, and the wall pad
RUN_CAUSE_FALLBACK = {
    **{f"{srf}_friction": "wall_friction" for srf in SURFACES},
    **{f"{srf}_restitution": "wall_restitution" for srf in SURFACES},
    "landing_pads_friction": "runout_friction", "landing_pads_restitution": "runout_restitution",
}
# a cause that moves several columns at once: a run whose differing columns are the head and
# some of its members is a variant of the head alone (``joint.split_runs``)
COLUMN_GROUPS = {
    "wall_friction": tuple(f"{srf}_friction" for srf in SURFACES),
    "wall_restitution": tuple(f"{srf}_restitution" for srf in SURFACES),
    "runout_friction": ("landing_pads_friction",),
    "runout_restitution": ("landing_pads_restitution",),
}
IDENTITY = ("run_key", "cluster", "angle_deg", "offset_m", "shape", "seed", "bed",
            *RUN_CAUSE_COLUMNS, *MODEL_COLUMNS, "timestep_safety", "n_stones", "n_stones_lost")


def frame_specs() -> list[tuple[str, float, float]]:
    """(frame, rate_hz, window_s) of every frame in the grid."""
    return ([("integrate", BASE_RATE_HZ, w) for w in SENSOR_WINDOWS_S]
            + [("scan", f, 0.0) for f in SCAN_RATES_HZ])


def run_identity(result) -> dict:
    p = result.params
    m = result.manifest
    c = m.get("contact_derived") or {}
    wall_mu = c.get("wall_friction_input", c.get("friction"))
    wall_e = c.get("wall_restitution_input", c.get("restitution_input"))
    pc = p.get("contact") or {}
    # runs written before the run-out floor was its own material had one surface material:
    # their run-out values are the flume's (the deck gave every mesh type 2)
    return {"run_key": m["key"], "cluster": p["cluster"],
            "angle_deg": float(result.flume.slope_angle_deg),
            "offset_m": float(result.flume.wall_offset_m), "shape": p["shape"],
            "seed": int(p["seed"]), "bed": result.flume.bed,
            "friction": _r(c.get("friction")), "wall_friction": _r(wall_mu),
            "restitution": _r(c.get("restitution_input")), "wall_restitution": _r(wall_e),
            "rolling_friction": _r(pc.get("rolling_friction")),
            **_surface_identity(c, pc, wall_mu, wall_e),
            "normal_law": pc.get("normal_law", MODEL_COLUMNS["normal_law"]),
            "rolling_model": pc.get("rolling_model", MODEL_COLUMNS["rolling_model"]),
            "spheres_per_clump": int(p.get("spheres_per_clump", 12)),
            "stiffness_mapping": pc.get("stiffness_mapping", MODEL_COLUMNS["stiffness_mapping"]),
            "stone_shape": stone_shape_label(p),
            "timestep_safety": m.get("timestep_safety"),
            "n_stones": m.get("n_stones_inserted"), "n_stones_lost": m.get("n_stones_lost")}


def stone_shape_label(params: dict) -> str:
    """A run's stone shape as a features value: "rounded-v1" where its key holds none (spheres,
    and every clump run before issue 26), the preset's name where it is one, else its fields."""
    rec = params.get("stone_shape")
    if not rec or params.get("shape") == "spheres":
        return MODEL_COLUMNS["stone_shape"]
    from ..calibrated import STONE_SHAPE_FILES, stone_shape_preset
    from ..errors import FlumeInputError
    from ..rocks.shapes import stone_shape

    got = stone_shape(dict(rec))
    for name in STONE_SHAPE_FILES:
        try:
            if stone_shape_preset(name) == got:
                return name
        except FlumeInputError:
            continue
    return "faceted(" + ",".join(f"{k}={v}" for k, v in sorted(rec.items())) + ")"


def _surface_identity(c: dict, pc: dict, wall_mu, wall_e) -> dict:
    """Each surface's friction, restitution and modulus ratio as the run had them; a run
    written before a surface was its own material had the flume surface's values (the run-out
    floor's for the landing pads, which shared its material)."""
    runout_mu = c.get("runout_friction_input", wall_mu)
    runout_e = c.get("runout_restitution_input", wall_e)
    old_mu = {"runout": runout_mu, "landing_pads": runout_mu}
    old_e = {"runout": runout_e, "landing_pads": runout_e,
             "wall_pad": c.get("wall_pad_restitution_input", wall_e)}
    out = {}
    for srf in SURFACES:
        out[f"{srf}_friction"] = _r(c.get(f"{srf}_friction_input", old_mu.get(srf, wall_mu)))
        out[f"{srf}_restitution"] = _r(c.get(f"{srf}_restitution_input", old_e.get(srf, wall_e)))
        out[f"{srf}_modulus_ratio"] = _r(c.get(f"{srf}_modulus_ratio",
                                              pc.get(f"{srf}_modulus_ratio", 1.0)))
    return out


def _r(v):
    return None if v is None else float(f"{float(v):.6g}")


def run_features(run_dir: Path | str) -> pd.DataFrame:
    """The sensed peaks of one run on the whole pad-model grid (one row per model and
    location)."""
    from postproc.pad_response import PadModel, PadSignal
    from postproc.run import FlumeRunResult

    result = FlumeRunResult(run_dir)
    ident = run_identity(result)
    rows = []
    for loc, pad in LOCATION_PAD.items():
        if pad not in result.pads:
            continue
        signal = PadSignal.from_run(result, pad)
        ratio = 1.0 if loc == "wall" else BASE_TO_WALL_CAPACITY
        for frame, rate, window in frame_specs():
            for tau in RESPONSE_TIMES_S:
                for cap in CAPACITIES_KPA:
                    model = PadModel(frame=frame, rate_hz=rate, window_s=window or 1.0,
                                     response_time_s=tau, capacity_pa=cap * 1e3 * ratio)
                    rows.append((loc, frame, rate, window, tau, cap,
                                 signal.expected_peak(model)))
    df = pd.DataFrame(rows, columns=["location", "frame", "rate_hz", "window_s",
                                     "response_time_s", "wall_capacity_kpa", "peak_N"])
    for k, v in ident.items():
        df[k] = v
    return df[list(IDENTITY) + [c for c in df.columns if c not in IDENTITY]]


def features_digest() -> str:
    """Hash of the code and grid that make a run's features: part of each cached table's name,
    so a change to the pad model or the grid recomputes them."""
    import hashlib

    import postproc.pad_response as pr

    h = hashlib.sha256()
    for path in (Path(__file__), Path(pr.__file__)):
        h.update(path.read_bytes())
    h.update(json.dumps(describe_grid(), sort_keys=True).encode())
    return h.hexdigest()[:12]


def _features_or_error(run_dir: str, cache_dir: str | None):
    cached = None
    if cache_dir:
        cached = Path(cache_dir) / f"{Path(run_dir).name}-{features_digest()}.csv.gz"
        if cached.exists():
            return pd.read_csv(cached), None
    try:
        df = run_features(run_dir)
    except ReadError as exc:                 # a damaged run is named, never a silent NaN
        return None, f"{run_dir}: {exc}"
    if cached is not None:
        # what a later call reads back: the first diagnosis and its re-run see one table
        # (the cache's peaks have 4 significant digits)
        return pd.read_csv(write_features(df, cached)), None
    return df, None


def collect_features(run_dirs: list, *, workers: int | None = None,
                     cache_dir: Path | str | None = None) -> pd.DataFrame:
    """``run_features`` of every run, on a process pool, with a progress bar; a run that
    cannot be read raises ReadError naming it (after the others finished).  With
    ``cache_dir``, each run's table is kept there under its run key and the features' code
    digest, and reused."""
    run_dirs = [str(d) for d in run_dirs]
    workers = max(1, min(workers or os.cpu_count() or 1, len(run_dirs) or 1))
    frames, errors = [], []
    cache = str(cache_dir) if cache_dir else None
    with ProcessPoolExecutor(workers, mp_context=get_context("spawn")) as pool, \
            counter(len(run_dirs), "features") as bar:
        for df, err in pool.map(_features_or_error, run_dirs, [cache] * len(run_dirs)):
            if err:
                errors.append(err)
            else:
                frames.append(df)
            bar.update(1)
    if errors:
        raise ReadError("runs that could not be read: " + "; ".join(errors))
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame(columns=IDENTITY)


def write_features(df: pd.DataFrame, path: Path | str) -> Path:
    """The table as gzip CSV, peaks to 4 significant digits (far below the seed scatter)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    out = df.copy()
    out["peak_N"] = out["peak_N"].map(lambda v: float(f"{v:.4g}"))
    # NaN-free identity columns would otherwise read back as floats or strings by luck
    with writing(path) as tmp:
        out.to_csv(tmp, index=False, compression={"method": "gzip", "mtime": 0})
    return path


def read_features(path: Path | str) -> pd.DataFrame:
    path = Path(path)
    if not path.exists():
        raise ReadError(f"{path}: no features table (make diagnose-features writes it)")
    try:
        df = pd.read_csv(path)
    except (OSError, ValueError) as exc:
        raise ReadError(f"{path}: not a features table ({exc})") from None
    df = with_model_columns(df)
    missing = [c for c in IDENTITY + ("location", "frame", "peak_N") if c not in df.columns]
    if missing:
        raise ReadError(f"{path}: missing columns {missing}")
    return df


# what makes two runs the same run: their configuration and model, not their key (a key
# also hashes the code's version, so a re-run of the same deck gets a new one)
SAME_RUN = ("cluster", "angle_deg", "offset_m", "shape", "seed", "bed", *RUN_CAUSE_COLUMNS,
            *MODEL_COLUMNS)


def new_runs_only(table: pd.DataFrame, add: pd.DataFrame) -> pd.DataFrame:
    """The rows of ``add`` whose run is not in ``table`` already (by ``SAME_RUN``)."""
    table, add = with_model_columns(table), with_model_columns(add)

    def ident(df):
        runs = df.drop_duplicates("run_key")
        cols = {c: runs[c].map(lambda v: v if isinstance(v, str) else
                               (None if pd.isna(v) else float(f"{float(v):.6g}")))
                for c in SAME_RUN}
        return pd.Series(list(zip(*cols.values())), index=runs["run_key"])

    have = set(ident(table))
    keep = [k for k, v in ident(add).items() if v not in have]
    return add[add["run_key"].isin(keep)]


def with_model_columns(df: pd.DataFrame) -> pd.DataFrame:
    """``df`` with the columns added after it was written at their then-only values (a
    table of runs before the model choices and the pad stiffness were variables)."""
    df = df.copy()
    for col, v in {**MODEL_COLUMNS, **RUN_CAUSE_DEFAULTS}.items():
        df[col] = df[col].fillna(v) if col in df.columns else v
    for col, src in RUN_CAUSE_FALLBACK.items():
        if src in df.columns:
            df[col] = df[col].fillna(df[src]) if col in df.columns else df[src]
    return df


def describe_grid() -> dict:
    return {"windows_s": list(SENSOR_WINDOWS_S), "scan_rates_hz": list(SCAN_RATES_HZ),
            "response_times_s": list(RESPONSE_TIMES_S), "capacities_kpa": list(CAPACITIES_KPA),
            "base": {"frame": "integrate", "rate_hz": BASE_RATE_HZ, "window_s": BASE_WINDOW_S,
                     "response_time_s": BASE_RESPONSE_S, "wall_capacity_kpa": BASE_CAPACITY_KPA},
            "landing_to_wall_capacity": BASE_TO_WALL_CAPACITY}
