"""Matplotlib figures of one run: wall force against time, pad pressure map."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .sensor import SensedForce
from .plotting import pyplot


def plot_force_history(t_s: np.ndarray, raw_N: np.ndarray, sensed: SensedForce, out: Path, *,
                       title: str, measured: tuple[float, float] | None = None,
                       raw_rate_hz: float | None = None) -> Path:
    """Raw (box-car at the deck's force rate) and sensed normal force on a pad against time."""
    plt = pyplot()
    # fixed margins: constrained_layout measured 1.0 of the figure's 1.6 s on a C2 run
    fig, (ax, zoom) = plt.subplots(2, 1, figsize=(8, 6.5))
    fig.subplots_adjust(left=0.1, right=0.97, top=0.94, bottom=0.08, hspace=0.3)
    raw_label = f"raw ({raw_rate_hz / 1000:g} kHz box-car)" if raw_rate_hz else "raw"
    sensed_label = (f"sensed ({sensed.sensor.sampling_rate_hz:g} Hz frames, "
                    f"{sensed.sensor.window * 1000:g} ms window)")
    t_peak = sensed.peak_time_s
    # a pad slower than the run (extended-v2 scans at 1.438 Hz, a 0.5 s run) has no frame in
    # it: the zoom is then around the raw peak, and the figure says there was no frame
    framed = bool(np.isfinite(t_peak))
    if not framed:
        t_peak = float(t_s[int(np.argmax(raw_N))]) if raw_N.size else 0.0
    for a in (ax, zoom):
        a.plot(t_s, raw_N, lw=0.6, color="0.55", label=raw_label)
        a.step(sensed.t_s, sensed.sensed_N, where="post", lw=1.6, color="C0", label=sensed_label)
        if measured is not None:
            m, sd = measured
            a.axhspan(m - sd, m + sd, color="C3", alpha=0.15, lw=0)
            a.axhline(m, color="C3", lw=1.2, label=f"measured {m:.1f} ± {sd:.1f} N (Table 2)")
        a.set_ylabel("normal force on the wall pad (N)")
        a.grid(alpha=0.3)
    ax.set_title(title)
    if framed:
        ax.annotate(f"impact force (sensed peak) {sensed.peak_N:.1f} N\nraw peak "
                    f"{raw_N.max():.0f} N", xy=(t_peak, sensed.peak_N), xytext=(0.55, 0.75),
                    textcoords="axes fraction", arrowprops=dict(arrowstyle="->", color="C0"),
                    fontsize=9)
    else:
        ax.text(0.55, 0.75, f"no pad frame in the run ({sensed.sensor.sampling_rate_hz:g} Hz)"
                f"\nraw peak {raw_N.max():.0f} N", transform=ax.transAxes, fontsize=9)
    ax.legend(loc="upper left", fontsize=8)
    lo, hi = t_peak - 0.1, t_peak + 0.1
    zoom.set_xlim(lo, hi)
    inside = (t_s >= lo) & (t_s <= hi)
    if inside.any():
        zoom.set_ylim(0, 1.05 * max(raw_N[inside].max(), sensed.peak_N, 1.0))
    zoom.set_xlabel("time after the door starts to open (s)")
    zoom.set_title(f"±0.1 s around the {'sensed' if framed else 'raw'} peak", fontsize=9)
    fig.savefig(out, dpi=130)
    plt.close(fig)
    return Path(out)


def plot_pad_map(cell_force_N: np.ndarray, cell_area_m2: np.ndarray, n: int, size_u_m: float,
                 size_v_m: float, out: Path, *, title: str, capacity_pa: float,
                 u_label: str = "across the flume (m)", v_label: str = "height (m)") -> Path:
    """n x n map of the pad's cell pressures (kPa); cell k = i*n + j is row i along u."""
    plt = pyplot()
    pressure_kpa = (np.asarray(cell_force_N) / np.asarray(cell_area_m2)).reshape(n, n) / 1e3
    fig, ax = plt.subplots(figsize=(7, 4.2))
    fig.subplots_adjust(left=0.1, right=0.98, top=0.9, bottom=0.12)
    im = ax.imshow(pressure_kpa.T, origin="lower", extent=(0, size_u_m, 0, size_v_m),
                   cmap="magma", vmin=0, vmax=max(capacity_pa / 1e3, 1e-9), aspect="equal",
                   interpolation="nearest")
    fig.colorbar(im, ax=ax, label=f"pressure (kPa); capacity {capacity_pa / 1e3:g} kPa")
    ax.set_xlabel(u_label)
    ax.set_ylabel(v_label)
    ax.set_title(title, fontsize=10)
    fig.savefig(out, dpi=130)
    plt.close(fig)
    return Path(out)
