"""The design chart of a sweep: peak force on the wall against what was varied.

One panel per charted variable (wall offset, slope angle, cluster mass when varied; else the
first numeric varied key), one curve per series (each combination of the other varied keys):

* the DEM's peak force, mean over seeds, with the seeds' min-max as a band;
* a second, wider band: the model's measured error, exp(+-held-out log-RMSE) around the mean,
  from the validation against Tables 2-3 (results/diagnosis/report.json, read, not copied);
  drawn only when the sweep's pad model and shape are one the validation scored;
* the hydrodynamic design formula F = alpha rho v^2 h w (liggghts_flume.design_formulas)
  evaluated from the simulated flow at the wall, alpha 1.5 (Hungr et al. 1984) to 2.5
  (Kwan 2012), as a hatched band, and the DEM wall force averaged over 50 ms (the formula's
  like: a mean force, not an impact peak) as a dotted line.

By default (``force="load-20ms"``) the chart shows a design load: the peak of the DEM wall
force averaged over a structural response time (5, 20 or 50 ms: ``load-5ms`` ...), with its
sensitivity to the wall's contact stiffness (results/design-loads/, measured on the surface
screening's runs) as error bars.  ``force="sensed"`` charts what the tactile pad model reads
(the quantity the validation scored); ``force="raw"`` the largest 20 kHz box-car force on
the wall (set by the contact stiffness; never measured in the paper's lab).  The same numbers go to
``design_chart.csv``; the caption to ``design_chart.md``.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import pandas as pd

from liggghts_flume.atomic import write_csv, write_text, writing
from liggghts_flume.errors import FlumeInputError, ReadError, check_choice
from liggghts_flume.models import PadSettings
from liggghts_flume.scoring import FORCE_FLOOR_N

REPORT = Path(__file__).resolve().parent.parent / "results" / "diagnosis" / "report.json"
CHART_ORDER = ("wall.offset_m", "flume.slope_angle_deg", "cluster.mass_kg")
FORCES = {"load-5ms": "wall_force_5ms_peak_N", "load-20ms": "wall_force_20ms_peak_N",
          "load-50ms": "wall_force_50ms_peak_N", "sensed": "sensed_peak_N",
          "raw": "raw_peak_N"}
DEFAULT_FORCE = "load-20ms"       # a load a structure is sized for, not a pad reading
SENSITIVITY = (Path(__file__).resolve().parent.parent / "results" / "design-loads"
               / "load_sensitivity.csv")
# chart force -> the load's name in the sensitivity table (postproc.design_loads)
SENSITIVITY_LOAD = {"load-5ms": "averaged_peak_5ms_N", "load-20ms": "averaged_peak_20ms_N",
                    "load-50ms": "averaged_peak_50ms_N", "raw": "raw_peak_N"}


def stiffness_band(force: str, path: Path | str = SENSITIVITY) -> dict | None:
    """How much the charted load moves when the wall's contact stiffness goes from 0.001 to
    1 times the stone's modulus (the screening's main effect, results/design-loads/), or
    None for the sensed peak (validated against the lab instead) or without the table."""
    load = SENSITIVITY_LOAD.get(force)
    path = Path(path)
    if load is None or not path.exists():
        return None
    t = pd.read_csv(path)
    row = t[(t["configuration"] == "all") & (t["load"] == load)]
    if row.empty:
        return None
    ratio = float(row["ratio_high_over_low"].iloc[0])
    per = t[(t["configuration"] != "all") & (t["load"] == load)]
    toe = per["offset_m"].astype(float) == 0.0
    spread = {k: [float(g["ratio_high_over_low"].min()), float(g["ratio_high_over_low"].max())]
              for k, g in (("set_back", per[~toe]), ("toe", per[toe])) if len(g)}
    return {"factor": max(ratio, 1.0 / ratio), "ratio": ratio, "load": load,
            "factor_name": str(row["factor"].iloc[0]), "source": _rel(path), "spread": spread}
LABELS = {"wall.offset_m": "wall offset from the toe (m)",
          "flume.slope_angle_deg": "slope angle (deg)", "cluster.mass_kg": "cluster mass (kg)"}


def validation_band(model, pad: dict, shape: str,
                    report_path: Path | str | None = None) -> dict | None:
    """The measured error of ``model`` (a models.FlumeModel) for ``shape`` read by ``pad``
    (models.error_band: the held-out log-RMSE of the criticism that adopted it), or None
    where no validation scored that model, or where the pads are not the model's own (the
    error was measured through the model's pads)."""
    from liggghts_flume.models import error_band

    if PadSettings(**pad) != model.pad:
        return None
    return error_band(model, shape, report_path)


def sweep_model(sweep: dict, shape: str):
    """The model a sweep's ``shape`` cases ran under (sweep.json ``model_by_shape``; a sweep
    written before it had one model, ``model_source``), with the pad that read them."""
    from liggghts_flume.models import MODEL_DIR, load_model

    entry = sweep.get("model_by_shape", {}).get(shape) or {
        "source": sweep.get("model_source", "built-in baseline"), "pad": sweep["pad"]}
    src = entry["source"]
    if src == "built-in baseline":
        return load_model(None), entry["pad"]
    p = Path(src)
    p = p if p.is_absolute() else MODEL_DIR.parent.parent / p   # the package's own models
    return load_model(p if p.exists() else src), entry["pad"]


def _rel(path: Path) -> str:
    try:
        return str(path.resolve().relative_to(REPORT.parent.parent.parent))
    except ValueError:
        return str(path)


def chart_axes(runs: pd.DataFrame, varied: list[str]) -> list[str]:
    xs = [k for k in CHART_ORDER if k in varied]
    if not xs:
        xs = [k for k in varied if pd.api.types.is_numeric_dtype(runs[k])][:1]
    if not xs:
        raise FlumeInputError("sweep", ", ".join(varied) or "nothing varied",
                              "a sweep that varies a numeric key (e.g. wall.offset_m)")
    return xs


def chart_table(runs: pd.DataFrame, varied: list[str], force: str,
                bands: dict[str, dict | None]) -> pd.DataFrame:
    """One row per (panel, series, x): the numbers the chart draws (``bands``: the
    validation's error band of each shape, see :func:`validation_band`)."""
    col = FORCES[check_choice("force", force, tuple(FORCES))]
    if col not in runs.columns:
        raise ReadError(f"runs.csv has no column {col!r} (a sweep read before the design "
                        "loads were added: run its `flume sweep` again, which re-reads the "
                        "finished runs without running them)")
    out = []
    for x in chart_axes(runs, varied):
        others = [k for k in varied if k != x]
        groups = runs.groupby(others, dropna=False) if others else [((), runs)]
        for key, g in groups:
            key = key if isinstance(key, tuple) else (key,)
            series = ", ".join(f"{k} = {v}" for k, v in zip(others, key)) or "all"
            for xv, cell in g.groupby(x):
                f = cell[col].astype(float)
                mean = float(f.mean())
                band = bands.get(str(cell["shape"].iloc[0]))
                row = {"panel": x, "series": series, "x": float(xv), "force": force,
                       "n_seeds": int(len(cell)), "mean_N": mean, "min_N": float(f.min()),
                       "max_N": float(f.max()),
                       "error_band_lo_N": mean / band["factor"] if band else float("nan"),
                       "error_band_hi_N": mean * band["factor"] if band else float("nan"),
                       "formula_hungr1984_N": float(cell["formula_hungr1984_N"].mean()),
                       "formula_kwan2012_N": float(cell["formula_kwan2012_N"].mean()),
                       "dem_50ms_mean_peak_N": float(cell["wall_force_50ms_peak_N"].mean()),
                       "raw_peak_mean_N": float(cell["raw_peak_N"].mean()),
                       "flow_speed_m_s": float(cell["flow_speed_m_s"].mean()),
                       "flow_depth_m": float(cell["flow_depth_m"].mean()),
                       "flow_bulk_density_kg_m3": float(cell["flow_bulk_density_kg_m3"].mean()),
                       "stones_reaching_wall": float(cell["stones_reaching_wall"].mean()),
                       "ke_at_toe_J": float(cell["ke_at_toe_J"].mean()),
                       "impulse_Ns": float(cell["impulse_Ns"].mean())}
                out.append(row)
    return pd.DataFrame(out)


def caption(force: str, sweep: dict, bands: dict[str, dict | None], n_seeds: list[int],
            stiffness: dict | None = None) -> str:
    if force == "sensed":
        what = ("sensed peak: the wall pad as the tactile-pad model reads it, "
                f"{sweep['sensor']} (model {sweep['model']})")
    elif force == "raw":
        what = ("raw peak: the largest 20 kHz box-car normal force on the wall (no sensor "
                "model; the laboratory never measured this quantity)")
    else:
        ms = force.split("-")[1]
        what = (f"design load: the DEM's wall force averaged over a structural response time "
                f"of {ms}, its peak (what a structure of that period is sized for; not a "
                "pad reading, and the laboratory never measured it)")
    if stiffness:
        sp = stiffness.get("spread", {})
        names = {"toe": "walls at the toe", "set_back": "set-back walls"}
        where = "; ".join(f"x{v[0]:.2f}-{v[1]:.2f} at {names[k]}" for k, v in sp.items())
        what += (f". Its sensitivity to the wall's contact stiffness (error bars): "
                 f"x{stiffness['ratio']:.2f} from {stiffness['factor_name']} 0.001 to 1, "
                 f"geometric mean over C1's 12 configurations ({where}; {stiffness['source']})")
    seeds = f"{min(n_seeds)}" if min(n_seeds) == max(n_seeds) else f"{min(n_seeds)}-{max(n_seeds)}"
    seeds += " seed" if max(n_seeds) == 1 else " seeds"
    parts = []
    for shape, band in bands.items():
        if band:
            parts.append(f"×/÷ {band['factor']:.2f} for {shape} (held-out log-RMSE "
                         f"{band['heldout_log_rmse']:.3f} against Tables 2-3, {band['what']}; "
                         f"{band['source']})")
        else:
            parts.append(f"none for {shape} (the validation against Tables 2-3 scored no such "
                         "pad model for this shape)")
    err = "Wider band: the model's measured error, " + "; ".join(parts)
    if force != "sensed" and any(bands.values()):
        err += ("; it was measured on sensed peaks, and loads the lab never measured may err "
                "more")
    return (f"Peak force on the wall, {what}. Line: mean over {seeds}; shaded: the seeds' "
            f"min-max. {err}. Hatched: the hydrodynamic formula F = alpha rho v^2 h w from the "
            "simulated flow at the wall, alpha 1.5 (Hungr et al. 1984) to 2.5 (Kwan 2012, GEO "
            "Report 270); dotted: the DEM wall force averaged over 50 ms (a mean force, the "
            f"formula's like). Forces below {FORCE_FLOOR_N:g} N are drawn at {FORCE_FLOOR_N:g} N (the "
            f"validation's floor). Shape: {sweep['shape']}. DEM: LIGGGHTS 3.8, liggghts-flume.")


def design_chart(sweep_dir: Path | str, out: Path | str | None = None, *,
                 force: str = DEFAULT_FORCE, report_path: Path | str | None = None) -> dict:
    """Draw the chart(s) of a sweep directory; write PNG, CSV and caption; return the paths."""
    from .plotting import pyplot

    plt = pyplot()

    from .sweep_table import read_sweep_dir

    runs, sweep = read_sweep_dir(sweep_dir)
    if runs.empty:
        raise ReadError(f"{sweep_dir}: runs.csv has no finished runs")
    check_against_runs(runs, sweep, Path(sweep_dir) / "runs.csv")
    out = Path(out) if out else Path(sweep_dir)
    out.mkdir(parents=True, exist_ok=True)
    bands = {sh: validation_band(*sweep_model(sweep, sh), sh, report_path)
             for sh in sorted(runs["shape"].astype(str).unique())}
    table = chart_table(runs, sweep["varied"], force, bands)
    stiff = stiffness_band(force)
    panels = list(dict.fromkeys(table["panel"]))
    fig, axes = plt.subplots(1, len(panels), figsize=(8.0 * len(panels), 6.2), squeeze=False)
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for ax, panel in zip(axes[0], panels):
        # forces below the validation's floor (scoring.py) are drawn at it: the log of 0 is
        # undefined and a pad resolves no less; the CSV keeps the values
        t = table[table["panel"] == panel].copy()
        value_cols = [c for c in t.columns if c.endswith("_N")]
        t[value_cols] = t[value_cols].clip(lower=FORCE_FLOOR_N)
        for i, (series, s) in enumerate(t.groupby("series", sort=False)):
            c = colours[i % len(colours)]
            s = s.sort_values("x")
            lab = "" if series == "all" else f" ({series})"
            if s["error_band_hi_N"].notna().all():
                factor = float(s["error_band_hi_N"].iloc[0] / s["mean_N"].iloc[0])
                ax.fill_between(s["x"], s["error_band_lo_N"], s["error_band_hi_N"], color=c,
                                alpha=0.10, lw=0, label=f"model error band ×/÷ {factor:.2f}"
                                f" (held out, Tables 2-3){lab}")
            ax.fill_between(s["x"], s["min_N"], s["max_N"], color=c, alpha=0.35, lw=0,
                            label=f"DEM seeds min-max{lab}")
            ax.plot(s["x"], s["mean_N"], "o-", color=c, label=f"DEM {force} peak, mean{lab}")
            if stiff:
                ax.errorbar(s["x"], s["mean_N"], fmt="none", ecolor=c, capsize=3, lw=0.8,
                            yerr=[s["mean_N"] * (1 - 1 / stiff["factor"]),
                                  s["mean_N"] * (stiff["factor"] - 1)],
                            label=f"×/÷ {stiff['factor']:.2f}: wall contact stiffness "
                                  f"0.001-1 (screening){lab}")
            ax.fill_between(s["x"], s["formula_hungr1984_N"], s["formula_kwan2012_N"],
                            facecolor="none", edgecolor=c, hatch="//", lw=0.8,
                            label=f"F = alpha rho v^2 h w, alpha 1.5-2.5{lab}")
            ax.plot(s["x"], s["dem_50ms_mean_peak_N"], ":", color=c,
                    label=f"DEM wall force, 50 ms mean, peak{lab}")
        ax.set_yscale("log")
        ax.set_ylim(bottom=0.8 * FORCE_FLOOR_N)
        ax.set_xlabel(LABELS.get(panel, panel))
        ax.set_ylabel(f"peak force on the wall (N), {force}")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7, loc="best")
    cap = caption(force, sweep, bands, table["n_seeds"].tolist(), stiff)
    fig.suptitle(f"Design chart: {Path(sweep['sweep_file']).name}, {force} peak", fontsize=11)
    fig.text(0.01, 0.005, _wrap(cap, 145 * len(panels)), fontsize=7, va="bottom", ha="left")
    fig.tight_layout(rect=(0, 0.15 if len(panels) == 1 else 0.10, 1, 0.96))
    # each file atomically: a full disk leaves the old file or none, never half of one
    png = out / f"design_chart_{force}.png"
    try:
        with writing(png) as tmp:
            fig.savefig(tmp, dpi=130, format="png")
    finally:
        plt.close(fig)
    csv = write_csv(table, out / f"design_chart_{force}.csv")
    md = write_text(out / f"design_chart_{force}.md", f"![design chart]({png.name})\n\n{cap}\n")
    return {"png": png, "csv": csv, "caption": md, "bands": bands, "table": table,
            "stiffness": stiff}


def _run_dir_of(row_dir: str, sweep: dict) -> Path | None:
    """The run directory a row names: in the sweep's store (sweep.json), else as written."""
    name = Path(str(row_dir)).name
    for p in ([Path(sweep["store"]) / name] if sweep.get("store") else []) + [Path(str(row_dir))]:
        if p.is_dir():
            return p
    return None


def check_against_runs(runs: pd.DataFrame, sweep: dict, table: Path) -> int:
    """Each row's forces against the run it names, where that run is here: an unfinished or
    damaged run, or a sensed or raw peak the run does not give, is a ReadError (the chart
    never draws a table its runs contradict).  Rows whose run is not here (a committed
    table, a store elsewhere) are counted in one warning.  Returns the rows checked."""
    import logging

    from liggghts_flume.runstore import inspect_run

    from .run import FlumeRunResult

    pad = PadSettings(**sweep["pad"])
    checked, absent = 0, 0
    for i, row in runs.iterrows():
        d = _run_dir_of(row["run_dir"], sweep)
        if d is None:
            absent += 1
            continue
        problem, _ = inspect_run(d)
        if problem is not None:
            raise ReadError(f"{table}: row {i + 1} names {d}, which is {problem}")
        res = FlumeRunResult(d)
        got = {"raw_peak_N": float(res.normal_force("wall_pad").max()),
               "sensed_peak_N": res.expected_peak("wall_pad", pad.sensor("wall"))}
        for col, v in got.items():
            # runs.csv keeps 6 significant digits
            if not math.isclose(float(row[col]), v, rel_tol=1e-5, abs_tol=1e-6):
                raise ReadError(f"{table}: row {i + 1} has {col}={row[col]!r} but its run "
                                f"{d} gives {v:.6g} N: the table does not match its runs "
                                "(re-make it with flume sweep)")
        checked += 1
    if absent:
        logging.getLogger("liggghts_flume").warning(
            "%s: %d of %d rows name runs that are not here (store %s): their forces are "
            "charted as the table gives them, unchecked", table, absent, len(runs),
            sweep.get("store", "?"))
    return checked


def _wrap(text: str, width: int) -> str:
    import textwrap

    return "\n".join(textwrap.wrap(text, width))
