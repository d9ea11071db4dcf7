"""Figures of the calibration sweeps (analogs of the paper's Figs. 10 and 12) and of one heap.

They read the sweep tables (``results/calibration/*_sweep.csv`` rows, as DataFrames) and run
directories, never the deck writer or the runner.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from liggghts_flume.contact import cor_from_damping_ratio

from .readers import read_dump_custom
from .run_files import RunFiles
from .plotting import pyplot

SHAPE_STYLE = {"spheres": dict(marker="o", color="C0"), "clumps": dict(marker="s", color="C3")}


def plot_drop_sweep(table: pd.DataFrame, calibrated: dict, out: Path, *,
                    target: tuple[float, float] = (0.30, 0.01)) -> Path:
    """Kinematic COR (mean +- SD of the ensemble) against the damping ratio, both dashpot modes,
    spheres and clumps, with Eq. 19 and the measured band: the analog of Fig. 10."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(8, 5.6), constrained_layout=True)
    beta = np.linspace(0.0, 0.99, 200)
    ax.plot(beta, [cor_from_damping_ratio(b) for b in beta], color="k", lw=1.2,
            label="Eq. 19 (= LIGGGHTS input COR)")
    m, sd = target
    ax.axhspan(m - sd, m + sd, color="C2", alpha=0.18, lw=0)
    ax.axhline(m, color="C2", lw=1.0, label=f"measured {m:.2f} ± {sd:.2f} (Table 4)")
    ax.axvline(0.28, color="0.4", ls=":", lw=1.0, label="paper's damping ratio 0.28 (PFC, M_d 3)")
    ax.axvspan(0.690, 1.0, color="0.92", lw=0, zorder=0)
    ax.text(0.845, 0.985, "not runnable: LIGGGHTS\nrefuses an input COR ≤ 0.05", ha="center",
            va="top", fontsize=7.5, color="0.35")
    sweep = table[table["stage"] == "sweep"]
    for shape, style in SHAPE_STYLE.items():
        for no_tension, ls, fill in ((True, "-", True), (False, "--", False)):
            c = sweep[(sweep["shape"] == shape) & (sweep["no_tension"] == no_tension)]
            if c.empty:
                continue
            c = c.sort_values("damping_ratio")
            dx = (0.006 if shape == "clumps" else -0.006) + (0.0 if no_tension else 0.003)
            mode = "no tension, M_d 3 (limitForce on)" if no_tension else \
                "tension, M_d 0 (limitForce off)"
            ax.errorbar(c["damping_ratio"] + dx, c["cor"], yerr=c["cor_sd"], ls=ls, lw=1.1,
                        capsize=2.5, ms=5, marker=style["marker"], color=style["color"],
                        mfc=style["color"] if fill else "white",
                        label=f"{shape}, {mode}")
    for shape, sec in calibrated.items():
        style = SHAPE_STYLE[shape]
        ax.errorbar([sec["damping_ratio"]], [sec["simulated_cor"]],
                    yerr=[sec["simulated_cor_sd"]], marker="*", ms=15, color=style["color"],
                    mec="k", capsize=3, ls="none", zorder=5)
        ax.annotate(f"{shape} calibrated: β = {sec['damping_ratio']:.3f}\n(input COR "
                    f"{sec['restitution']:.3f}) → {sec['simulated_cor']:.3f} ± "
                    f"{sec['simulated_cor_sd']:.3f}",
                    xy=(sec["damping_ratio"], sec["simulated_cor"]),
                    xytext=(0.70, 0.60 if shape == "spheres" else 0.48), fontsize=8,
                    color=style["color"], arrowprops=dict(arrowstyle="->", color=style["color"],
                                                          lw=0.8))
    n = int(sweep["n_drops"].max()) if len(sweep) else 0
    ax.set_xlabel("critical damping ratio β (Eq. 19 gives the input COR)")
    ax.set_ylabel("kinematic COR √(H_r / H_i) (Eq. 20), mean ± SD")
    ax.set_title(f"Drop test from 1.0 m onto the flume surface, LIGGGHTS hooke ({n} drops a point)",
                 fontsize=10)
    ax.set_xlim(-0.03, 1.0)
    ax.set_ylim(0.0, 1.05)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7.5, loc="upper center")
    fig.savefig(out, dpi=130)
    plt.close(fig)
    return Path(out)


def plot_heap_sweep(table: pd.DataFrame, calibrated: dict, out: Path, *,
                    target: tuple[float, float] = (26.2, 0.46), paper_friction: float = 0.38,
                    rolling_at_friction: float = 0.38) -> Path:
    """Angle of repose against friction (no rolling friction) and against rolling friction
    (at ``rolling_at_friction``), spheres and clumps: single heaps, mean +- SD per point, the
    checks at the calibrated values and the measured band: the analog of Fig. 12."""
    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(12.5, 5.2), constrained_layout=True, sharey=True)
    m, sd = target
    panels = [(axes[0], "friction sweep", "friction",
               "friction coefficient μ (stone-stone and stone-surface), no rolling friction"),
              (axes[1], "rolling sweep", "rolling_friction",
               f"rolling friction coefficient (epsd2), at μ = {rolling_at_friction:g}")]
    for ax, stage, var, xlabel in panels:
        df = table[table["stage"] == stage]
        ax.axhspan(m - sd, m + sd, color="C2", alpha=0.2, lw=0)
        ax.axhline(m, color="C2", lw=1.0, label=f"measured {m:.1f} ± {sd:.2f}° (Table 5)")
        for shape, style in SHAPE_STYLE.items():
            c = df[df["shape"] == shape]
            if c.empty:
                continue
            ax.plot(c[var], c["repose_deg"], ls="none", marker=style["marker"], ms=3.5,
                    color=style["color"], alpha=0.4)
            g = c.groupby(var)["repose_deg"].agg(["mean", "std", "count"]).reset_index()
            ax.errorbar(g[var], g["mean"], yerr=g["std"].fillna(0.0), marker=style["marker"],
                        color=style["color"], capsize=3, lw=1.2,
                        label=f"{shape} (mean ± SD of {int(g['count'].max())} heaps)")
        checks = table[table["stage"].astype(str).str.startswith("check")]
        for shape, sec in calibrated.items():
            if sec["calibrated"] != var:
                continue
            style = SHAPE_STYLE[shape]
            g = checks[checks["shape"] == shape].groupby("stage").agg(
                x=(var, "first"), m=("repose_deg", "mean"))
            ax.plot(g["x"], g["m"], ls="none", marker="D", ms=6, mfc="white",
                    mec=style["color"], label=f"{shape}: checks on the way (mean)")
            ax.errorbar([sec[var]], [sec["simulated_repose_deg"]],
                        yerr=[sec["simulated_repose_sd_deg"]], marker="*", ms=16, mec="k",
                        color=style["color"], capsize=3, ls="none", zorder=5,
                        label=f"{shape} calibrated: {sec[var]:.3f} → "
                              f"{sec['simulated_repose_deg']:.1f} ± "
                              f"{sec['simulated_repose_sd_deg']:.1f}° "
                              f"({sec['simulated_repose_n']} new heaps)")
        if var == "friction":
            ax.axvline(paper_friction, color="0.4", ls=":", lw=1.0,
                       label=f"paper's friction {paper_friction:g} (PFC)")
        ax.set_xlabel(xlabel, fontsize=9)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7.5, loc="lower right")
    axes[0].set_ylabel("angle of repose, top-to-toe line (deg)")
    axes[0].set_ylim(-1.0, max(40.0, float(np.nanmax(table["repose_deg"])) + 2.0))
    n = int(table["n_stones"].max())
    fig.suptitle(f"Heap test: C1 ({n} stones) in the 0.17 m hopper, two adjacent walls removed "
                 "(LIGGGHTS); spheres without rolling friction spread in one layer (0°)",
                 fontsize=10)
    fig.savefig(out, dpi=130)
    plt.close(fig)
    return Path(out)


def plot_heap_profile(run_dir: Path, out: Path, *, title: str = "") -> Path:
    """One heap: ray-cast height map from above, and its ring profile with the top-to-toe
    line and the flank's Theil-Sen line."""
    plt = pyplot()
    from .repose import height_field, repose_angle

    run_dir = Path(run_dir)
    files = RunFiles(run_dir)
    manifest = files.read_manifest()
    p = read_dump_custom(files.final_particles)
    s = p[["x", "y", "z", "radius"]].to_numpy()
    fit = repose_angle(s, toe_height_m=manifest["median_d_eq_m"])
    fig, (a0, a1) = plt.subplots(1, 2, figsize=(12, 4.8), constrained_layout=True,
                                 gridspec_kw={"width_ratios": [1, 1.4]})
    par = manifest["parameters"]
    back, reach, w = par["plate_back_m"], par["plate_reach_m"], par["hopper_width_m"]
    edges = np.arange(-back, reach, 0.004)
    h = height_field(s, edges, edges)
    im = a0.imshow(h * 100, origin="lower", extent=(edges[0], edges[-1], edges[0], edges[-1]),
                   cmap="viridis")
    a0.plot([w, 0, 0], [0, 0, w], color="w", lw=2.0, label="hopper walls that stay")
    a0.plot([0, w, w], [w, w, 0], color="w", lw=1.0, ls="--", label="walls removed")
    a0.set_xlabel("x (m)")
    a0.set_ylabel("y (m)")
    a0.legend(fontsize=7, loc="upper right")
    fig.colorbar(im, ax=a0, label="surface height (cm)")
    a1.plot(fit.ring_distance_m, fit.ring_height_m * 100, "o-", ms=3, color="0.5",
            label="ring envelope (0.9 quantile, 3-ring median), 0-90°")
    if not fit.collapsed:
        a1.plot([fit.crest_distance_m, fit.toe_distance_m], [fit.crest_height_m * 100, 0.0],
                "k-", lw=1.6, label=f"top to toe: {fit.angle_deg:.1f}° (the angle of repose)")
        used = fit.ring_used
        if used.any() and np.isfinite(fit.flank_angle_deg):
            d = np.linspace(fit.crest_distance_m, fit.toe_distance_m, 20)
            a1.plot(d, (fit.intercept_m - np.tan(np.radians(fit.flank_angle_deg)) * d) * 100,
                    "--", color="C3", label=f"flank, Theil-Sen: {fit.flank_angle_deg:.1f}°")
    a1.set_xlabel("distance from the hopper's inner corner (m)")
    a1.set_ylabel("height (cm)")
    a1.set_ylim(bottom=0.0)
    a1.set_xlim(0.0, min(reach, float(fit.ring_distance_m.max()) + 0.02))
    a1.grid(alpha=0.3)
    a1.legend(fontsize=8)
    fig.suptitle(title or run_dir.name, fontsize=10)
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return Path(out)
