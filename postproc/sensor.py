"""A model of the tactile pressure pads (TactArray, Pressure Profile Systems) of the paper.

Each pad has n x n cells (16 x 16 = 256, as in the paper).  A cell saturates at its
capacity (345 kPa on the wall, 138 kPa on the landing area: the paper's "Instrumented
Wall" section) times its area.  The data-acquisition system reports frames at
``sampling_rate_hz``; each frame is the mean normal force over the preceding
``window_s``.  The paper gives neither number; the defaults (100 Hz, window = one frame
period, 10 ms) are an assumption typical of large capacitive arrays, and the model
criticism treats the window as a candidate cause (``sensor_window``).

Inputs (from the run's output, see :mod:`postproc.run`):
* the pad's total normal force as a box-car averaged series at the deck's force rate
  (exact impulse: LIGGGHTS sums the mesh force every step), and
* snapshots of the contacts on the pad's triangles (``compute wall/gran/local``), binned
  into cells.  Snapshots are instantaneous, so they give where the load is, not how much:
  each frame's total comes from the exact series and is split over the cells by the
  snapshots inside its window, then each cell is capped at its capacity.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from liggghts_flume.errors import FlumeInputError, check_positive

from .pad_response import BASE_CAPACITY_PA, WALL_CAPACITY_PA


@dataclass(frozen=True)
class TactileSensor:
    capacity_pa: float = WALL_CAPACITY_PA
    sampling_rate_hz: float = 100.0       # assumption, see module docstring
    window_s: float | None = None         # None: one frame period (1 / sampling_rate_hz)
    frame: str = "integrate"              # or "scan": each frame the value at its time
    response_time_s: float = 0.0          # first-order lag of the dielectric (0: none)

    def __post_init__(self):
        from .pad_response import check_frame

        check_positive("capacity_pa", self.capacity_pa, "Pa")
        check_positive("sampling_rate_hz", self.sampling_rate_hz, "Hz")
        if self.window_s is not None:
            check_positive("window_s", self.window_s, "s")
        check_frame(self.frame)
        if not self.response_time_s >= 0:
            raise FlumeInputError("response_time_s", self.response_time_s, ">= 0 s")

    def pad_model(self):
        """The same pad as a :class:`postproc.pad_response.PadModel` (expected peaks)."""
        from .pad_response import PadModel

        return PadModel(frame=self.frame, rate_hz=self.sampling_rate_hz, window_s=self.window,
                        response_time_s=self.response_time_s, capacity_pa=self.capacity_pa)

    @property
    def window(self) -> float:
        return 1.0 / self.sampling_rate_hz if self.window_s is None else self.window_s

    def frame_times(self, t_end: float) -> np.ndarray:
        n = int(np.floor(t_end * self.sampling_rate_hz + 1e-9))
        return np.arange(1, n + 1) / self.sampling_rate_hz

    def window_means(self, t_bin_end: np.ndarray, force_bin: np.ndarray,
                     frame_t: np.ndarray) -> np.ndarray:
        """Mean of a box-car series over (t - window, t] at each frame time t.

        ``force_bin[i]`` is the mean force over (t_bin_end[i-1], t_bin_end[i]].
        """
        from .pad_response import check_series

        t_bin_end, force_bin = check_series(t_bin_end, force_bin)
        dt = np.diff(t_bin_end)
        t0 = t_bin_end[0] - dt[0]
        edges = np.concatenate([[t0], t_bin_end])
        impulse = np.concatenate([[0.0], np.cumsum(force_bin * np.diff(edges))])
        upper = np.interp(frame_t, edges, impulse)
        lower = np.interp(frame_t - self.window, edges, impulse)
        return (upper - lower) / self.window

    def sense(self, t_bin_end, normal_force_bin, *, cell_area_m2: np.ndarray | None = None,
              snapshot_t: np.ndarray | None = None, snapshot_cells: np.ndarray | None = None
              ) -> "SensedForce":
        """Sensed total normal force per frame.

        ``snapshot_cells`` is (n_snapshots, n_cells) of instantaneous normal force per cell
        at ``snapshot_t``; without it, saturation cannot be applied and is skipped
        (``saturation_applied`` False).
        """
        from .pad_response import bin_width_s, first_order_response

        t_bin_end = np.asarray(t_bin_end, float)
        frame_t = self.frame_times(t_bin_end[-1])
        f = np.asarray(normal_force_bin, float)
        if self.response_time_s > 0 and f.size > 1:
            f = first_order_response(f, bin_width_s(t_bin_end), self.response_time_s)
        if self.frame == "scan":
            k = np.clip(np.searchsorted(t_bin_end, frame_t, side="left"), 0, f.size - 1)
            total = f[k]
        else:
            total = self.window_means(t_bin_end, f, frame_t)
        sensed = total.copy()
        saturated = np.zeros(frame_t.size, dtype=int)
        applied = snapshot_cells is not None and cell_area_m2 is not None
        if applied:
            cap = self.capacity_pa * np.asarray(cell_area_m2, float)
            snapshot_t = np.asarray(snapshot_t, float)
            load = np.clip(np.asarray(snapshot_cells, float), 0.0, None)
            for k, tk in enumerate(frame_t):
                if self.frame == "scan":    # the latest snapshot
                    inside = np.zeros(snapshot_t.size, bool)
                    j = np.searchsorted(snapshot_t, tk, side="right") - 1
                    if j >= 0:
                        inside[j] = True
                else:
                    inside = (snapshot_t > tk - self.window) & (snapshot_t <= tk)
                share = load[inside].sum(axis=0)
                if share.sum() <= 0 or total[k] <= 0:
                    continue
                cells = total[k] * share / share.sum()
                saturated[k] = int(np.count_nonzero(cells > cap))
                sensed[k] = np.minimum(cells, cap).sum()
        return SensedForce(frame_t, total, sensed, saturated, applied, self)


@dataclass(frozen=True)
class SensedForce:
    t_s: np.ndarray               # frame times
    unsaturated_N: np.ndarray     # window mean of the total normal force
    sensed_N: np.ndarray          # after per-cell capacity
    saturated_cells: np.ndarray   # cells at capacity in each frame
    saturation_applied: bool
    sensor: TactileSensor

    @property
    def peak_N(self) -> float:
        return float(self.sensed_N.max()) if self.sensed_N.size else 0.0

    @property
    def peak_time_s(self) -> float:
        return float(self.t_s[int(np.argmax(self.sensed_N))]) if self.sensed_N.size else float("nan")
