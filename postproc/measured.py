"""Readers for the measured laboratory data of Meguid et al. (2017).

Source: Meguid, M. A., et al. (2017), Int. J. Geomech.,
doi:10.1061/(ASCE)GM.1943-5622.0001045 -- Table 2 (impact force on the wall),
Table 3 (impact force on the landing surface near the wall), Table 4 (drop tests),
Table 5 (heap tests).  The transcriptions are the CSV files in ``inputs/measured/``.

Units: forces in N, lengths (wall offset ``offset_m`` from the toe, rebound height) in m,
angles (slope inclination ``angle_deg``, angle of repose) in degrees; the COR is
dimensionless.  Lines starting with ``#`` are comments.

Every reader validates what it reads and raises :class:`liggghts_flume.errors.ReadError`
naming the file, the row/column, the bad value and what is allowed.
"""

from __future__ import annotations

import math
from pathlib import Path

import pandas as pd

from liggghts_flume.errors import ReadError
from liggghts_flume.paths import data_path

MEASURED_DIR = data_path("measured")

CLUSTERS = ("C1", "C2")
LOCATIONS = ("wall", "base")
ANGLE_RANGE_DEG = (10.0, 75.0)
CELL = ["cluster", "angle_deg", "offset_m", "location"]
FORCE_COLUMNS = CELL + ["test", "force_N"]


def _read_csv(path, columns) -> pd.DataFrame:
    """Read a commented CSV; keep, as ``attrs['lines']``, each data row's line number."""
    path = Path(path)
    if not path.is_file():
        raise ReadError(f"{path}: file not found")
    try:
        lines = [n for n, text in enumerate(path.read_text(encoding="utf-8").splitlines(), 1)
                 if text.strip() and not text.lstrip().startswith("#")]
        df = pd.read_csv(path, comment="#", skipinitialspace=True)
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as exc:
        raise ReadError(f"{path}: not a readable CSV file ({type(exc).__name__})") from None
    missing = [c for c in columns if c not in df.columns]
    if missing:
        raise ReadError(f"{path}: missing column(s) {missing}; required columns are {columns}, "
                        f"found {list(df.columns)}")
    if df.empty:
        raise ReadError(f"{path}: no data rows (only the header {list(df.columns)})")
    df = df[columns].copy()
    df.attrs["path"], df.attrs["lines"] = str(path), lines[1:]
    return df


def _where(df, i, column) -> str:
    return f"{df.attrs['path']}: line {df.attrs['lines'][i]}, column {column!r}"


def _key(df, i, columns) -> str:
    row = df.iloc[i]
    return ", ".join(f"{c}={row[c].item() if hasattr(row[c], 'item') else row[c]!r}"
                     for c in columns)


def _check_choice(df, column, allowed) -> None:
    for i, v in enumerate(df[column]):
        if v not in allowed:
            raise ReadError(f"{_where(df, i, column)}: {v!r} is not allowed; "
                            f"allowed: {', '.join(allowed)}")


def _check_number(df, column, lo=None, hi=None, *, lo_open=False, allowed="") -> None:
    """Coerce ``column`` to float; every value must be finite and within [lo, hi]."""
    for i, raw in enumerate(df[column]):
        try:
            v = float(raw)
        except (TypeError, ValueError):
            v = math.nan
        bad = (not math.isfinite(v) or (lo is not None and (v < lo or (lo_open and v == lo)))
               or (hi is not None and v > hi))
        if bad:
            raise ReadError(f"{_where(df, i, column)}: {raw!r} is not allowed; allowed: {allowed}")
    df[column] = df[column].astype(float)


def _check_tests(df, column="test") -> None:
    _check_number(df, column, 1, allowed="a whole number >= 1")
    for i, v in enumerate(df[column]):
        if not float(v).is_integer():
            raise ReadError(f"{_where(df, i, column)}: {v!r} is not allowed; "
                            "allowed: a whole number >= 1")
    df[column] = df[column].astype(int)
    key_columns = [c for c in CELL + [column] if c in df.columns]
    dup = df.duplicated(key_columns, keep="first")
    if dup.any():
        i = int(dup.to_numpy().argmax())
        raise ReadError(f"{_where(df, i, column)}: duplicated row ({_key(df, i, key_columns)}); "
                        "allowed: each test once")


def _check_cell_columns(df) -> None:
    _check_choice(df, "cluster", CLUSTERS)
    lo, hi = ANGLE_RANGE_DEG
    _check_number(df, "angle_deg", lo, hi, allowed=f"a slope angle in [{lo:g}, {hi:g}] degrees")
    _check_number(df, "offset_m", 0.0, allowed="a finite wall offset >= 0 m")
    df["offset_m"] = df["offset_m"].round(4)      # 0.25 read from text must group with 0.25
    _check_choice(df, "location", LOCATIONS)


def _read_force_file(path) -> pd.DataFrame:
    df = _read_csv(path, FORCE_COLUMNS)
    _check_cell_columns(df)
    _check_number(df, "force_N", 0.0, allowed="a finite force >= 0 N")
    _check_tests(df)
    counts = df.groupby(CELL)["test"].transform("size")
    if (counts < 2).any():
        i = int((counts < 2).to_numpy().argmax())
        raise ReadError(f"{_where(df, i, 'test')}: cell ({_key(df, i, CELL)}) has a single test; "
                        "allowed: at least 2 tests per cell (needed to estimate scatter)")
    return df


def read_impact_forces(path: str | Path | None = None) -> pd.DataFrame:
    """Single-test impact forces: columns cluster, angle_deg, offset_m, location, test, force_N.

    ``path=None`` reads Tables 2 (wall) and 3 (base) from ``inputs/measured/`` and
    concatenates them (72 + 54 rows).
    """
    paths = ([MEASURED_DIR / "wall_force.csv", MEASURED_DIR / "base_force.csv"]
             if path is None else [path])
    df = pd.concat([_read_force_file(p) for p in paths], ignore_index=True)
    df.attrs = {}
    if df.duplicated(CELL + ["test"]).any():
        i = int(df.duplicated(CELL + ["test"]).to_numpy().argmax())
        raise ReadError(f"{', '.join(map(str, paths))}: duplicated row "
                        f"({_key(df, i, CELL + ['test'])}) across files; allowed: each test once")
    return df


def summarize_impact_forces(df: pd.DataFrame) -> pd.DataFrame:
    """One row per (cluster, angle_deg, offset_m, location): mean_N, sd_N (ddof=1), n_tests."""
    g = df.groupby(CELL, sort=True)["force_N"]
    out = pd.DataFrame({"mean_N": g.mean(), "sd_N": g.std(ddof=1), "n_tests": g.size()})
    return out.reset_index()


def read_printed_stats(path: str | Path | None = None) -> pd.DataFrame:
    """The paper's printed Average and Standard deviation rows of Tables 2 and 3 (N)."""
    df = _read_csv(path or MEASURED_DIR / "printed_stats.csv", CELL + ["mean_N", "sd_N"])
    _check_cell_columns(df)
    for column in ("mean_N", "sd_N"):
        _check_number(df, column, 0.0, allowed="a finite value >= 0 N")
    if df.duplicated(CELL).any():
        i = int(df.duplicated(CELL).to_numpy().argmax())
        raise ReadError(f"{_where(df, i, 'cluster')}: duplicated cell; allowed: each cell once")
    df.attrs = {}
    return df


def read_drop_test(path: str | Path | None = None) -> pd.DataFrame:
    """Table 4: columns test, rebound_height_m (m), cor (kinematic COR, Eq. 20)."""
    df = _read_csv(path or MEASURED_DIR / "drop_test.csv", ["test", "rebound_height_m", "cor"])
    _check_number(df, "rebound_height_m", 0.0, lo_open=True, allowed="a finite height > 0 m")
    _check_number(df, "cor", 0.0, 1.0, lo_open=True, allowed="a COR in (0, 1]")
    _check_tests(df)
    df.attrs = {}
    return df


def read_repose_test(path: str | Path | None = None) -> pd.DataFrame:
    """Table 5: columns test, repose_deg (angle of repose, degrees)."""
    df = _read_csv(path or MEASURED_DIR / "repose_test.csv", ["test", "repose_deg"])
    _check_number(df, "repose_deg", 0.0, 90.0, lo_open=True, allowed="an angle in (0, 90] degrees")
    _check_tests(df)
    df.attrs = {}
    return df


def read_printed_notes(path: str | Path | None = None) -> dict[tuple[int, str], float]:
    """The printed notes under Tables 4 and 5, as {(table, quantity): value}."""
    df = _read_csv(path or MEASURED_DIR / "printed_notes.csv", ["table", "quantity", "value"])
    _check_number(df, "value", allowed="a finite number")
    return {(int(t), q): v for t, q, v in df.itertuples(index=False)}
