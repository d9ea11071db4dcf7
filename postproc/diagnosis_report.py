"""The diagnosis report: ``report.json``, ``report.md`` and its figures.

Figures: the baseline's residuals per cell against angle, offset and magnitude (what is
wrong); each cause's chi^2 profile (how well each extension can fit); measured against
simulated for the baseline and the best extension (the gain).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
from liggghts_flume.atomic import json_default, write_text

from .plotting import pyplot


_atomic = write_text         # liggghts_flume.atomic: the one home of atomic writes


def plot_residuals(cells: pd.DataFrame, out: Path) -> Path:
    plt = pyplot()
    fig, axes = plt.subplots(1, 3, figsize=(13, 4), sharey=True)
    markers = {"wall": "o", "base": "s"}
    for loc, g in cells.groupby("location"):
        err = 2 * g["sd_log"]
        for ax, key in zip(axes, ("angle_deg", "offset_m", "y")):
            x = g[key] if key != "y" else np.exp(g["y"])
            jitter = 0.0 if key == "y" else (0.6 if loc == "base" else -0.6) * (
                1.0 if key == "angle_deg" else 0.01)
            ax.errorbar(x + jitter, g["log_residual"], yerr=err, fmt=markers.get(loc, "o"),
                        capsize=3, label=f"{loc} (±2 SD)")
    for ax, lab in zip(axes, ("slope angle (deg)", "wall offset (m)", "measured mean force (N)")):
        ax.axhline(0.0, color="k", lw=0.8)
        ax.set_xlabel(lab)
        ax.grid(alpha=0.3)
    axes[2].set_xscale("log")
    axes[0].set_ylabel("log(measured) - log(baseline)")
    axes[0].legend()
    fig.suptitle("What the baseline gets wrong: residual per measured cell")
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def plot_profiles(ranking: list[dict], out: Path) -> Path:
    plt = pyplot()
    n = len(ranking)
    cols = min(4, n)
    rows = int(math.ceil(n / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(3.4 * cols, 2.8 * rows), squeeze=False)
    for ax, r in zip(axes.flat, ranking):
        prof = r.get("profile") or []
        if prof and isinstance(prof[0][0], str):
            ax.bar([p[0] for p in prof], [p[1] for p in prof], color="C0")
        elif prof:
            x, y = zip(*prof)
            ax.plot(x, y, "C0-")
            ax.axvline(r["baseline_value"], color="0.5", ls=":", label="baseline")
            ax.axvline(r["estimate"], color="C3", ls="--", label="fit")
            if r["cause"].startswith("sensor_"):
                ax.set_xscale("log")
        ax.set_title(f"{r['cause']} (held-out {r['score']:.2f})", fontsize=9)
        ax.set_xlabel(r["parameter"], fontsize=8)
        ax.set_ylabel("chi²", fontsize=8)
        ax.grid(alpha=0.3)
    for ax in list(axes.flat)[n:]:
        ax.axis("off")
    fig.suptitle("Fit of each candidate cause (chi² against its parameter)")
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def plot_measured_vs_sim(cells: pd.DataFrame, preds: dict, best: str | None, estimate,
                         out: Path) -> Path:
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(5.2, 5))
    m = np.exp(cells["y"])
    ax.errorbar(cells["sim_baseline_N"], m, yerr=None, fmt="o", mfc="none", label="baseline")
    if best is not None:
        mu, _ = preds[best].at(estimate)
        lab = estimate if isinstance(estimate, str) else f"{estimate:.3g}"
        ax.plot(np.exp(mu), m, "C3^", label=f"{best} = {lab}")
    lo = 0.5 * min(m.min(), cells["sim_baseline_N"].min())
    hi = 2 * max(m.max(), cells["sim_baseline_N"].max())
    ax.plot([lo, hi], [lo, hi], "k-", lw=0.8)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("simulated peak force (N)")
    ax.set_ylabel("measured mean peak force (N)")
    ax.legend()
    ax.grid(alpha=0.3, which="both")
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def _fmt(v) -> str:
    if isinstance(v, str):
        return v
    if v is None:
        return "-"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_fmt(x) for x in v) + "]"
    return f"{v:.4g}"


def write_report(report: dict, cells: pd.DataFrame, preds: dict, ranking: list[dict],
                 out_dir: Path, *, figures: bool = True) -> Path:
    out_dir.mkdir(parents=True, exist_ok=True)
    figs = {}
    if figures:
        figs["residuals"] = plot_residuals(cells, out_dir / "residuals.png").name
        figs["profiles"] = plot_profiles(ranking, out_dir / "cause_profiles.png").name
        top = ranking[0] if ranking else None
        figs["measured_vs_simulated"] = plot_measured_vs_sim(
            cells, preds, top["cause"] if top else None, top["estimate"] if top else None,
            out_dir / "measured_vs_simulated.png").name
    report = {**report, "figures": figs}
    cells.to_csv(out_dir / "cells.csv", index=False)
    _atomic(out_dir / "report.json", json.dumps(report, indent=2, default=_json_default))
    g = report["gain"] or {}
    lines = [
        f"# Diagnosis ({report['scenario']} scenario, {report['n_cells']} measured cells)",
        "",
        f"Measured data: `{report['measured']}`.  Baseline: spheres with the calibrated "
        f"contact; {len(report['noise_model']['baseline_seeds'])} seeds a configuration.",
        "",
        "## What is wrong",
        "",
        f"- Discrepancy {'**detected**' if report['discrepancy_detected'] else 'not significant'}:"
        f" chi² = {report['statistic']:.1f} on {report['dof']} cells, p = {report['p_value']:.3g}"
        f" (threshold {report['significance']}).",
        f"- Noise model (log force): single test SD {report['noise_model']['s_lab_log']:.3f} "
        f"({report['noise_model']['s_lab_dof']} dof), single run seed SD "
        f"{report['noise_model']['s_seed_log']:.3f} ({report['noise_model']['s_seed_dof']} dof).",
        f"- Pattern: {report['pattern']['words']}",
        f"- Largest residual: {report['pattern']['largest']['cell']} "
        f"(z = {report['pattern']['largest']['z']:.2f}).",
        "",
        "## What this scenario can see (before any fit)",
        "",
        "Each cause's largest effect over the values tried: RMS over the cells of (its "
        "prediction - the baseline's) in standard errors of a cell's measured mean; a run "
        "cause's variant packings add the noise floor, taken off in quadrature.",
        "",
        "| cause | largest effect (SE) | at | noise floor (SE) | cells beyond 2 SE | visible |",
        "|---|---|---|---|---|---|",
        *[f"| {c} | {pw['effect_se']:.2f} | {_fmt(pw['at'])} | {pw['noise_floor_se']:.2f} | "
          f"{pw['cells_above_2se']} | {'yes' if pw['visible'] else '**no**'} |"
          for c, pw in report.get("power", {}).items()],
        "",
        *([f"This scenario cannot see {', '.join(report['cannot_see'])}: no value tried moves "
           f"the cells by {report['power_bar_se']:g} SE (RMS) above the noise floor, so their "
           "absence from the verdict says nothing about them.", ""]
          if report.get("cannot_see") else []),
        "## Candidate causes (best first, by held-out error)",
        "",
        "| cause | estimate | 95 % CI | held-out log-RMSE | AIC | LRT p | needs runs |",
        "|---|---|---|---|---|---|---|",
        f"| (baseline) | - | - | {report['baseline_heldout_rmse']:.3f} | "
        f"{report['baseline_aic']:.1f} | - | - |",
    ]
    for r in report["ranking"]:
        lines.append(f"| {r['cause']} | {_fmt(r['estimate'])} | {_fmt(r['ci'])} | "
                     f"{r['score']:.3f} | {r['aic']:.1f} | {r['lrt_p_value']:.3g} | "
                     f"{'yes' if r['needs_runs'] else 'no'} |")
    lines += ["", "## Verdict", ""]
    if report["best_cause"] is None:
        lines.append("No significant discrepancy that a single candidate cause explains."
                     if not report["discrepancy_detected"] else
                     "A discrepancy, but no candidate improves the held-out error "
                     "significantly: the cause is not among the candidates.")
    else:
        lines.append(f"Best cause: **{report['best_cause']}** = {_fmt(report['ranking'][0]['estimate'])}.")
    if g:
        lines.append(f"Gain ({g['metric']}, {g['held_out']}): {g['before']:.3f} -> "
                     f"{g['after']:.3f}, i.e. {g['before'] - g['after']:.3f} "
                     f"(95 % bootstrap CI {_fmt(g['ci'])}) for {g['cause']}.")
    if "evidence" in report:
        lines += ["", "## Mechanism evidence", "", "```",
                  json.dumps(report["evidence"], indent=1, default=_json_default), "```"]
    lines += ["", f"Runs: {report['runs']} ({report['runs_wallclock_s']} s incl. reuse); "
              f"total {report['wallclock_s']} s.", ""]
    for f in report.get("failed_runs", []):
        lines.append(f"- failed run, its value left out of the fit: {f['cause']} = "
                     f"{_fmt(f['value'])} at {f['configuration']} seed {f['seed']}: {f['error']}")
    for k, f in figs.items():
        lines.append(f"![{k}]({f})")
    _atomic(out_dir / "report.md", "\n".join(lines) + "\n")
    return out_dir / "report.md"


_json_default = json_default
