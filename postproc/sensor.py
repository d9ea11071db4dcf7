"""A model of the tactile pressure pads (TactArray, Pressure Profile Systems) of the paper.

Each pad has n x n cells (16 x 16 = 256, as in the paper).  A cell saturates at its
capacity (345 kPa on the wall, 138 kPa on the landing area: the paper's "Instrumented
Wall" section) times its area.  The data-acquisition system reports frames at
``sampling_rate_hz``; each frame is the mean normal force over the preceding
``window_s``.  The paper gives neither number; the defaults (100 Hz, window = one frame
period, 10 ms) are an assumption typical of large capacitive arrays, and the model
criticism treats the window as a candidate cause (``sensor_window``).

The reading itself is :mod:`postproc.pad_response`'s (a :class:`TactileSensor` is one
:class:`~postproc.pad_response.PadModel`, ``pad_model()``): this module gives the frames of
one phase as a time series, for force-time curves, exports and a run's summary.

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

from .pad_response import (BASE_CAPACITY_PA, BASE_FRAME, BASE_RATE_HZ,  # noqa: F401
                           BASE_RESPONSE_S, WALL_CAPACITY_PA)


@dataclass(frozen=True)
class TactileSensor:
    capacity_pa: float = WALL_CAPACITY_PA
    sampling_rate_hz: float = BASE_RATE_HZ   # assumption, see module docstring
    window_s: float | None = None         # None: one frame period (1 / sampling_rate_hz)
    frame: str = BASE_FRAME               # or "scan": each frame the value at its time
    response_time_s: float = BASE_RESPONSE_S   # first-order lag of the dielectric (0: none)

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

    def sense(self, t_bin_end, normal_force_bin, *, cell_area_m2: np.ndarray | None = None,
              snapshot_t: np.ndarray | None = None, snapshot_cells: np.ndarray | None = None
              ) -> "SensedForce":
        """Sensed total normal force per frame, at the frame times k / sampling_rate_hz (one
        phase of the frames: :meth:`postproc.pad_response.PadSignal.phase_bins`).  The frames
        are the pad model's own (``PadSignal.frame_values``: one implementation of a reading;
        the expected peak over the phase is ``PadSignal.expected_peak``).

        ``snapshot_cells`` is (n_snapshots, n_cells) of instantaneous normal force per cell
        at ``snapshot_t``; without it, saturation cannot be applied and is skipped
        (``saturation_applied`` False).
        """
        from .pad_response import PadSignal, check_series

        t, f = check_series(t_bin_end, normal_force_bin)
        applied = snapshot_cells is not None and cell_area_m2 is not None
        if applied:
            signal = PadSignal(t, f, snapshot_t, snapshot_cells, cell_area_m2)
        else:                                   # no cells: nothing to saturate
            signal = PadSignal(t, f, np.zeros(0), np.zeros((0, 1)), np.ones(1))
        return self.read(signal, saturation_applied=applied)

    def read(self, signal, saturation_applied: bool = True) -> "SensedForce":
        """The frames of one phase of a :class:`postproc.pad_response.PadSignal` (a run's
        pad signal is built once and read by every pad model: ``FlumeRunResult``)."""
        model = self.pad_model()
        bins = signal.phase_bins(model)
        return SensedForce(signal.t[bins], signal.framed(model)[bins],
                           signal.frame_values(model)[bins],
                           signal.saturated_cells(model, bins), saturation_applied, self)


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
