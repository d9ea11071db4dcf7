"""Summary and figures of one flume run, written into a report directory."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .figures import plot_force_history, plot_pad_map
from .run import FlumeRunResult
from .summary import flume_summary, write_summary


def flume_report(run_dir: Path | str, out: Path | str, *, render: bool = True,
                 pad=None, model_label: str = "baseline", response_times_s=None,
                 error_band: dict | None = None) -> dict:
    """``pad``: models.PadSettings that read the run (default the baseline pads);
    ``response_times_s``: the structural response times of the design loads (default
    ``postproc.design_loads.RESPONSE_TIMES_S``); ``error_band``: the model's measured error
    (``models.error_band``), put beside the sensed force in the summary."""
    from .design_loads import RESPONSE_TIMES_S, design_loads

    result = FlumeRunResult(run_dir)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    wall_sensor = None if pad is None else pad.sensor("wall")
    summary = (flume_summary(result) if pad is None else
               flume_summary(result, wall_sensor=wall_sensor, base_sensor=pad.sensor("base")))
    summary["model"] = model_label
    summary["error_band"] = None
    if error_band is not None:
        f, k = summary["impact_force_N"], error_band["factor"]
        summary["error_band"] = {
            "factor": k, "heldout_log_rmse": error_band["heldout_log_rmse"],
            "impact_force_lo_N": f / k, "impact_force_hi_N": f * k,
            "what": error_band["what"], "source": error_band["source"]}
    summary["design_loads"] = design_loads(
        result, RESPONSE_TIMES_S if response_times_s is None else response_times_s)
    p = summary
    title = (f"{p['cluster']} {p['shape']}, {p['angle_deg']:g}°, wall at x = {p['offset_m']:.2f} m "
             f"(seed {p['seed']})")
    measured = None if p["measured_mean_N"] is None else (p["measured_mean_N"], p["measured_sd_N"])
    sensed = result.sense("wall_pad", wall_sensor)
    t = result.forces["t_s"].to_numpy()
    figures = {}
    figures["wall_force"] = plot_force_history(
        t, result.normal_force("wall_pad"), sensed, out / "wall_force.png", title=title,
        measured=measured, raw_rate_hz=result.params["control"]["force_rate_hz"]).name

    # Pad map: the cell loads of the contact snapshots inside the peak frame's window.
    info = result.pads["wall_pad"]
    snap_t, snap = result.cell_snapshots("wall_pad")
    t_peak, w = sensed.peak_time_s, sensed.sensor.window
    framed = bool(np.isfinite(t_peak))
    if not framed:             # no pad frame in the run (a pad slower than it): the raw peak
        raw = result.normal_force("wall_pad")
        t_peak = float(t[int(np.argmax(raw))]) if raw.size else 0.0
    at = (f"the sensed peak, t = {t_peak:.3f} s ({sensed.peak_N:.0f} N)" if framed else
          f"the raw peak, t = {t_peak:.3f} s (no pad frame in the run)")
    inside = (snap_t > t_peak - w) & (snap_t <= t_peak)
    if inside.any() and framed:
        cells = np.clip(snap[inside], 0, None).mean(axis=0)
        if cells.sum() > 0:
            cells *= sensed.unsaturated_N[np.argmax(sensed.sensed_N)] / cells.sum()
    else:
        cells = np.zeros(info.n * info.n)
    figures["wall_pad_map"] = plot_pad_map(
        cells, info.cell_area_m2, info.n, info.size_u_m, info.size_v_m, out / "wall_pad_map.png",
        title=f"wall pad at {at}",
        capacity_pa=info.capacity_pa).name

    if render:
        from .render import render_frame

        frame = result.particle_frame(t_peak)
        t_frame = float(frame["t_s"].iloc[0])
        figures["render"] = render_frame(
            result.path, frame, out / "render_peak.png",
            title=f"{title}\nt = {t_frame:.3f} s ({'sensed' if framed else 'raw'} peak at "
                  f"{t_peak:.3f} s)").name
    summary["figures"] = figures
    write_summary(summary, out)
    return summary
