"""Figures of the round-2 model criticism: the selection path and measured vs simulated."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from .plotting import pyplot


def plot_selection_path(report: dict, out: Path) -> Path:
    plt = pyplot()
    steps = [("baseline", report["selection_path"][0])]
    steps += [("+ " + s["added"] + ("" if s["kept"] else " (not kept)"), s)
              for s in report["steps"]]
    fig, ax = plt.subplots(figsize=(7.5, 4))
    x = np.arange(len(steps))
    y = [s["heldout_log_rmse"] for _, s in steps]
    lo = [y[i] - s["heldout_ci"][0] for i, (_, s) in enumerate(steps)]
    hi = [s["heldout_ci"][1] - y[i] for i, (_, s) in enumerate(steps)]
    ax.errorbar(x, y, yerr=[lo, hi], fmt="o-", capsize=4, color="C0",
                label="held-out log-RMSE (95 % bootstrap)")
    ax.axhline(report["noise_model"]["s_lab_log"], color="grey", ls=":",
               label="single lab test SD (log)")
    ax.set_xticks(x, [n for n, _ in steps], rotation=15, ha="right")
    ax.set_ylabel("held-out log-RMSE (folds by cluster)")
    ax.set_ylim(0, max(max(y) * 1.15, 0.5))
    ax.legend(frameon=False)
    ax.set_title("forward selection on Tables 2-3")
    fig.subplots_adjust(left=0.1, right=0.98, bottom=0.25, top=0.9)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def plot_measured_vs_selected(cells: pd.DataFrame, report: dict, out: Path) -> Path:
    """Log axes, the 1:1 line, the lab's +-2 SD band; baseline and the selected model."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6, 6))
    m = cells["measured_mean_N"].to_numpy(float)
    sd = cells["measured_sd_N"].to_numpy(float)
    lim = [0.5, 5e3]
    ax.plot(lim, lim, color="k", lw=0.8, label="1:1")
    xs = np.sort(m)
    band = np.interp(xs, np.sort(m), (sd / m)[np.argsort(m)])
    ax.fill_between(xs, xs * np.exp(-2 * band), xs * np.exp(2 * band), color="grey", alpha=0.2,
                    label="lab ±2 SD (relative)")
    ax.scatter(m, cells["sim_baseline_N"], marker="x", color="C3", label="baseline")
    names = " + ".join(s["cause"] for s in report["selected"]) or "baseline"
    ax.scatter(m, cells["sim_selected_N"], marker="o", facecolor="none", color="C0",
               label=f"selected: {names}")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlim(lim)
    ax.set_ylim(lim)
    ax.set_xlabel("measured mean force (N), Tables 2-3")
    ax.set_ylabel("simulated mean force (N), 3 seeds")
    ax.legend(frameon=False, fontsize=8, loc="upper left")
    fig.subplots_adjust(left=0.13, right=0.97, bottom=0.1, top=0.97)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out
