"""A sweep's table as ``flume sweep`` writes it (``runs.csv`` and ``sweep.json`` of a sweep
directory): its columns, and the checked reader the design chart draws from.

The schema lives here, with the reader, so that reading a sweep needs nothing of the code that
runs one (``liggghts_flume.sweep`` writes these columns and imports them from here).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd

from liggghts_flume.errors import FlumeInputError, ReadError

DESIGN_LOAD_COLUMNS = ("wall_force_5ms_peak_N", "wall_force_20ms_peak_N")   # since 2026-12-22
ROW_COLUMNS = [
    "sensed_peak_N", "raw_peak_N", "wall_force_50ms_peak_N", "wall_force_5ms_peak_N",
    "wall_force_20ms_peak_N", "impulse_Ns", "first_impact_s",
    "ke_at_toe_J", "stones_reaching_wall", "n_stones", "cluster_mass_kg",
    "approach_speed_median_m_s", "flow_mass_per_length_kg_m", "flow_speed_m_s",
    "flow_depth_m", "flow_bulk_density_kg_m3", "formula_hungr1984_N", "formula_kwan2012_N",
    "sensor", "wallclock_s", "created_utc", "run_dir"]


# forces a row must hold as finite, non-negative numbers: what the chart draws
FORCE_COLUMNS = ("sensed_peak_N", "raw_peak_N", "wall_force_50ms_peak_N", *DESIGN_LOAD_COLUMNS)


def check_rows(runs, path, key_columns=()) -> None:
    """A runs.csv as a sweep writes it, or a ReadError naming the file, the column and the
    first bad row: every column present, every force finite and >= 0 (a pad reads no
    negative force, and a NaN row would drop out of a mean silently)."""
    missing = [c for c in (*key_columns, *ROW_COLUMNS) if c not in runs.columns]
    if missing and set(missing) <= set(DESIGN_LOAD_COLUMNS):
        raise ReadError(f"{path}: a sweep read before the design loads (no column "
                        f"{', '.join(missing)}): run its flume sweep again, which re-reads the "
                        "finished runs without running them")
    if missing:
        raise ReadError(f"{path}: not a sweep's runs.csv (no column {', '.join(missing[:3])}"
                        + (" ..." if len(missing) > 3 else "") + ")")
    for col in FORCE_COLUMNS:
        v = np.asarray(runs[col].to_numpy(), dtype=float) if runs[col].dtype != object else \
            np.array([_to_float(x) for x in runs[col]])
        bad = np.flatnonzero(~(np.isfinite(v) & (v >= 0)))
        if bad.size:
            i = int(bad[0])
            raise ReadError(f"{path}: row {i + 1} (run {runs['run_dir'].iloc[i]}) has "
                            f"{col}={runs[col].iloc[i]!r}: a force is a finite number >= 0 N "
                            f"({bad.size} such row(s); re-make the table with flume sweep)")


def _to_float(x) -> float:
    try:
        return float(x)
    except (TypeError, ValueError):
        return float("nan")


# what design_chart reads of sweep.json
SWEEP_JSON_KEYS = ("sweep_file", "pad", "varied", "sensor", "model", "shape")


def read_sweep_dir(sweep_dir: Path | str) -> tuple[pd.DataFrame, dict]:
    """(runs.csv, sweep.json) of a sweep directory, each checked: readable, of a sweep (its
    columns and keys) and with no negative or non-finite force (:func:`check_rows`)."""
    d = Path(sweep_dir)
    if not d.is_dir():
        raise FlumeInputError("sweep_dir", str(sweep_dir), "a sweep directory (flume sweep "
                              "writes runs.csv and sweep.json there)")
    for name in ("runs.csv", "sweep.json"):
        if not (d / name).is_file():
            raise ReadError(f"{d}: no {name}; not a sweep directory (flume sweep writes it)")
    try:
        sweep = json.loads((d / "sweep.json").read_text(encoding="utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ReadError(f"{d / 'sweep.json'}: not JSON ({exc}); flume sweep writes it") from None
    missing = [k for k in SWEEP_JSON_KEYS if not isinstance(sweep, dict) or k not in sweep]
    if missing:
        raise ReadError(f"{d / 'sweep.json'}: not a sweep's facts (no {', '.join(missing)})")
    try:
        runs = pd.read_csv(d / "runs.csv", encoding="utf-8")
    except pd.errors.EmptyDataError:
        raise ReadError(f"{d / 'runs.csv'}: empty (a finished sweep writes its rows there)") from None
    except (UnicodeDecodeError, pd.errors.ParserError) as exc:
        raise ReadError(f"{d / 'runs.csv'}: not a CSV table ({str(exc).splitlines()[0]})") from None
    check_rows(runs, d / "runs.csv", ["case", *sweep["varied"], "seed", "shape"])
    return runs, sweep
