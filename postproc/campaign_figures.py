"""Figures of a campaign, analogs of the paper's Figs. 14-18, drawn from its CSV files only
(results/campaign/runs.csv and summary.csv), so they can be redone without any run; and a
pyvista animation of one run from its particle dump.

* ``wall_<C>.png``   (Figs. 14, 15): sensed wall force against the wall offset, one panel per
  slope angle: the lab's mean +- SD (Table 2), spheres and clumps (mean +- SD over seeds,
  each seed a dot), and for C1 the paper's PFC3D clump values quoted in its text.
* ``base_<C>.png``   (Figs. 16, 17): the landing pad just before the wall (Table 3 "near the
  wall") and, dashed, the pad near the toe.
* ``toe_vs_wall.png`` (Fig. 18): the largest near-toe base force (walls away from the toe)
  against the wall force with the wall at the toe, per angle.
* ``travel_modes.png``: fractions of sliding / rolling / bouncing / carried on the slope.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

SHAPE_STYLE = {"spheres": dict(color="C0", marker="o"), "clumps": dict(color="C3", marker="s")}
ANGLES = (30.0, 45.0, 60.0)
from .travel_modes import MODES
from .plotting import pyplot

# The paper's PFC3D clump values for C1 on the wall (its text; 28 and 9 N read as x = 0.25 m),
# kept here too so that postproc does not import the campaign package.
PAPER_C1_CLUMPS_WALL = {(30.0, 0.0): 84.0, (30.0, 0.25): 25.0, (30.0, 0.40): 14.0,
                        (30.0, 0.60): 4.0, (45.0, 0.0): 260.0, (45.0, 0.25): 28.0,
                        (60.0, 0.0): 870.0, (60.0, 0.25): 9.0}


def _measured(summary: pd.DataFrame, cluster: str, angle: float, location: str) -> pd.DataFrame:
    """Tables 2/3 for one panel: every measured offset, simulated or not (the summary's
    measured columns are the same numbers, for the simulated cells only)."""
    from .measured import read_impact_forces, summarize_impact_forces

    m = summarize_impact_forces(read_impact_forces()).rename(
        columns={"mean_N": "measured_mean_N", "sd_N": "measured_sd_N"})
    d = m[(m["cluster"] == cluster) & np.isclose(m["angle_deg"], angle)
          & (m["location"] == location)]
    return d.sort_values("offset_m")


def _sim(runs: pd.DataFrame, cluster: str, angle: float, shape: str, column: str) -> pd.DataFrame:
    d = runs[(runs["cluster"] == cluster) & np.isclose(runs["angle_deg"], angle)
             & (runs["shape"] == shape)].dropna(subset=[column])
    return d


def _panels(title: str, ylabel: str):
    plt = pyplot()
    fig, axes = plt.subplots(1, 3, figsize=(13, 4.2), constrained_layout=True)
    fig.suptitle(title)
    for ax, angle in zip(axes, ANGLES):
        ax.set_title(f"{angle:g}°")
        ax.set_xlabel("wall offset from the toe, x (cm)")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel(ylabel)
    return fig, axes


def _plot_sim(ax, d: pd.DataFrame, column: str, shape: str, *, dashed=False, label_suffix=""):
    if d.empty:
        return
    style = SHAPE_STYLE[shape]
    g = d.groupby("offset_m")[column]
    x = g.mean().index.to_numpy() * 100
    ax.errorbar(x, g.mean().to_numpy(), yerr=g.std(ddof=1).fillna(0).to_numpy(), capsize=3,
                color=style["color"], marker=style["marker"], ls="--" if dashed else "-",
                mfc="white" if dashed else style["color"],
                label=f"{shape}{label_suffix} (mean ± SD, {g.size().max()} seeds)")
    ax.plot(d["offset_m"] * 100 + (3 if shape == "clumps" else -3) * 0.3, d[column], ".",
            color=style["color"], alpha=0.35, ms=4)


def _legend(axes) -> None:
    """One legend, on the panel that has the most labelled artists."""
    ax = max(axes, key=lambda a: len(a.get_legend_handles_labels()[1]))
    if ax.get_legend_handles_labels()[1]:
        ax.legend(fontsize=7)


def plot_wall(runs: pd.DataFrame, summary: pd.DataFrame, cluster: str, out: Path) -> Path:
    plt = pyplot()
    fig, axes = _panels(f"Impact force on the wall, cluster {cluster} (analog of Fig. "
                        f"{14 if cluster == 'C1' else 15})", "sensed peak force on the wall (N)")
    for ax, angle in zip(axes, ANGLES):
        m = _measured(summary, cluster, angle, "wall")
        if len(m):
            ax.errorbar(m["offset_m"] * 100, m["measured_mean_N"], yerr=m["measured_sd_N"],
                        color="k", marker="D", ls=":", capsize=4, label="measured (Table 2)")
        for shape in ("spheres", "clumps"):
            _plot_sim(ax, _sim(runs, cluster, angle, shape, "wall_force_N"), "wall_force_N", shape)
        if cluster == "C1":
            pts = sorted((o, v) for (a, o), v in PAPER_C1_CLUMPS_WALL.items() if a == angle)
            ax.plot([o * 100 for o, _ in pts], [v for _, v in pts], "x", color="C2", ms=8,
                    label="paper PFC3D clumps (text)")
        ax.set_xticks([0, 25, 40, 60])
    _legend(axes)
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return Path(out)


def plot_base(runs: pd.DataFrame, summary: pd.DataFrame, cluster: str, out: Path) -> Path:
    plt = pyplot()
    fig, axes = _panels(f"Impact force on the landing surface, cluster {cluster} (analog of "
                        f"Fig. {16 if cluster == 'C1' else 17})", "sensed peak force on a base pad (N)")
    for ax, angle in zip(axes, ANGLES):
        m = _measured(summary, cluster, angle, "base")
        if len(m):
            ax.errorbar(m["offset_m"] * 100, m["measured_mean_N"], yerr=m["measured_sd_N"],
                        color="k", marker="D", ls=":", capsize=4,
                        label="measured near the wall (Table 3)")
        for shape in ("spheres", "clumps"):
            _plot_sim(ax, _sim(runs, cluster, angle, shape, "base_wall_force_N"),
                      "base_wall_force_N", shape, label_suffix=" near the wall")
            _plot_sim(ax, _sim(runs, cluster, angle, shape, "base_toe_force_N"),
                      "base_toe_force_N", shape, dashed=True, label_suffix=" near the toe")
        ax.set_xticks([25, 40, 60])
    _legend(axes)
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return Path(out)


def plot_toe_vs_wall(runs: pd.DataFrame, summary: pd.DataFrame, out: Path) -> Path:
    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), constrained_layout=True)
    fig.suptitle("Largest force near the toe (walls away from it) vs the wall force with the "
                 "wall at the toe (analog of Fig. 18)")
    width = 0.18
    for ax, cluster in zip(axes, ("C1", "C2")):
        ax.set_title(cluster)
        x = np.arange(len(ANGLES))
        m = [_measured(summary, cluster, a, "wall") for a in ANGLES]
        meas = [float(d[np.isclose(d["offset_m"], 0)]["measured_mean_N"].iloc[0])
                if len(d[np.isclose(d["offset_m"], 0)]) else np.nan for d in m]
        ax.bar(x - 2 * width, meas, width, color="0.6", label="measured wall, x = 0")
        for k, shape in enumerate(("spheres", "clumps")):
            wall, toe = [], []
            for a in ANGLES:
                d = _sim(runs, cluster, a, shape, "wall_force_N")
                wall.append(d[np.isclose(d["offset_m"], 0)]["wall_force_N"].mean())
                t = _sim(runs, cluster, a, shape, "base_toe_force_N")
                toe.append(t.groupby("offset_m")["base_toe_force_N"].mean().max()
                           if len(t) else np.nan)
            c = SHAPE_STYLE[shape]["color"]
            ax.bar(x + (2 * k - 1) * width, wall, width, color=c, label=f"{shape}: wall, x = 0")
            ax.bar(x + 2 * k * width, toe, width, color=c, alpha=0.45, hatch="//",
                   label=f"{shape}: near the toe (max over x > 0)")
        ax.set_xticks(x, [f"{a:g}°" for a in ANGLES])
        ax.set_ylabel("sensed peak force (N)")
        ax.grid(alpha=0.3, axis="y")
    _legend(axes)
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return Path(out)


def plot_travel_modes(runs: pd.DataFrame, out: Path) -> Path:
    plt = pyplot()
    cols = [f"{m}_fraction" for m in MODES]
    d = runs.dropna(subset=cols)
    g = d.groupby(["cluster", "angle_deg", "shape"])[cols].mean().reset_index()
    fig, ax = plt.subplots(figsize=(9, 4), constrained_layout=True)
    labels = [f"{r.cluster} {r.angle_deg:g}° {r.shape}" for r in g.itertuples()]
    bottom = np.zeros(len(g))
    for mode, colour in zip(MODES, ("C1", "C2", "C9", "C4")):
        ax.bar(labels, g[f"{mode}_fraction"], bottom=bottom, color=colour, label=mode)
        bottom += g[f"{mode}_fraction"].to_numpy()
    ax.set_ylabel("fraction of moving samples on the slope")
    ax.set_title("Travel modes on the slope (paper: rolling/bouncing at ≤ 45°, sliding at 60°)")
    ax.tick_params(axis="x", rotation=30)
    ax.legend(fontsize=8)
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return Path(out)


def campaign_figures(out: Path | str) -> list[Path]:
    """Every figure from ``out``/runs.csv and summary.csv, into ``out``."""
    out = Path(out)
    runs = pd.read_csv(out / "runs.csv")
    summary = pd.read_csv(out / "summary.csv")
    paths = []
    for cluster in sorted(set(runs["cluster"])):
        paths.append(plot_wall(runs, summary, cluster, out / f"wall_{cluster}.png"))
        if runs["base_wall_force_N"].notna().any():
            paths.append(plot_base(runs, summary, cluster, out / f"base_{cluster}.png"))
    paths.append(plot_toe_vs_wall(runs, summary, out / "toe_vs_wall.png"))
    paths.append(plot_travel_modes(runs, out / "travel_modes.png"))
    return paths
