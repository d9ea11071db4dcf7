"""The expected reading of a tactile pad, for many pad models at once.

A capacitive pad (TactArray) is read in four stages, each a model choice the paper is silent on:

1. **response** of the compliant dielectric: each cell follows its load with a first-order lag of
   time constant ``response_time_s`` (0: instantaneous);
2. **saturation**: a cell reads at most its capacity (pressure x cell area);
3. **frame formation**: a frame is either the mean of the response over the ``window_s`` before
   the frame time (``frame="integrate"``), or the response *at* the frame time, every cell
   scanned at once (``frame="scan"``);
4. **frame rate** ``rate_hz``: frames every 1/rate_hz s, at a phase the experiment does not choose.

The paper's "impact force" is the largest frame of a test.  Its phase relative to the impacts is
random, so what one run predicts for one test is the *expected* peak over a uniform phase; this
module computes it exactly on the force series' bins: the peak over the frames of every one of
the 1/(rate x bin) phases, averaged.

Inputs: the pad's total normal force as box-car bins (exact impulse, the deck's force rate) and
the contact snapshots binned into cells (where the load is).  The cell split of a frame comes
from the snapshots (inside the window for an integrating frame, the latest for a scan); the
dielectric lag is applied to the total before the split, which is exact when the load does not
move between cells within one response time.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.signal import lfilter

from liggghts_flume.errors import FlumeInputError, check_choice, check_positive

FRAMES = ("integrate", "scan")
# the cells' rated capacities, the one home of these numbers (the paper's "Instrumented
# Wall" section: 345 kPa pads on the wall, 138 kPa on the landing area)
WALL_CAPACITY_PA = 345e3
BASE_CAPACITY_PA = 138e3
# the baseline pad's frames, the one home of these numbers (an assumption: the paper gives
# neither; large capacitive arrays are read at ~100 frames/s, each frame integrating its
# period): models.PadSettings, postproc.sensor.TactileSensor and the features' grid read them
BASE_FRAME = "integrate"
BASE_RATE_HZ = 100.0
BASE_WINDOW_S = 0.01
BASE_RESPONSE_S = 0.0


def check_frame(frame: str) -> str:
    return check_choice("frame", frame, FRAMES)


def check_series(t_bin_end, force_bin) -> tuple[np.ndarray, np.ndarray]:
    """A box-car force series as arrays: two 1-D arrays of equal length >= 2, times strictly
    increasing (FlumeInputError otherwise)."""
    t = np.asarray(t_bin_end, float)
    f = np.asarray(force_bin, float)
    if t.ndim != 1 or t.shape != f.shape or t.size < 2:
        raise FlumeInputError("force series", f"shape {f.shape}",
                              "two 1-D arrays of equal length >= 2")
    if np.any(np.diff(t) <= 0):
        raise FlumeInputError("force series times", "not increasing", "strictly increasing")
    return t, f


def bin_width_s(t_bin_end) -> float:
    """The width (s) of a box-car series' bins: the mean spacing of its times, not the median
    (times rounded to a few digits -- LIGGGHTS prints 6 -- jitter between two printed widths,
    and the median takes whichever is more common)."""
    t = np.asarray(t_bin_end, float)
    return float((t[-1] - t[0]) / (t.size - 1)) if t.size > 1 else float("nan")


def first_order_response(force_bin: np.ndarray, bin_s: float, response_time_s: float
                         ) -> np.ndarray:
    """The lagged reading y of a box-car series F: dy/dt = (F - y)/tau, exact for a load
    constant within each bin, y at each bin's end.  tau <= 0 returns F unchanged."""
    f = np.asarray(force_bin, float)
    if response_time_s <= 0.0:
        return f
    a = float(np.exp(-bin_s / response_time_s))
    return lfilter([1.0 - a], [1.0, -a], f)


@dataclass(frozen=True)
class PadModel:
    """One pad model: how a frame is formed, at what rate, with what lag and capacity."""

    frame: str = BASE_FRAME
    rate_hz: float = BASE_RATE_HZ
    window_s: float = BASE_WINDOW_S     # integrate only
    response_time_s: float = BASE_RESPONSE_S
    capacity_pa: float = WALL_CAPACITY_PA

    def __post_init__(self):
        check_frame(self.frame)
        check_positive("rate_hz", self.rate_hz, "Hz")
        check_positive("window_s", self.window_s, "s")
        check_positive("capacity_pa", self.capacity_pa, "Pa")
        if self.response_time_s < 0:
            raise FlumeInputError("response_time_s", self.response_time_s, ">= 0 s")


class PadSignal:
    """A pad's force bins and cell snapshots, ready to be read by many :class:`PadModel`."""

    def __init__(self, t_bin_end_s, normal_force_bin_N, snapshot_t_s, snapshot_cells_N,
                 cell_area_m2):
        t, f = check_series(t_bin_end_s, normal_force_bin_N)
        dt = np.diff(t)
        self.bin_s = bin_width_s(t)
        if np.max(np.abs(dt - self.bin_s)) > 0.25 * self.bin_s:
            raise FlumeInputError("force series times", "unevenly spaced",
                                  "bins of one width (fix ave/time)")
        self.t = t
        self.force = np.clip(f, 0.0, None)           # a pad reads compression only
        self.cell_area = np.asarray(cell_area_m2, float)
        snap_t = np.asarray(snapshot_t_s, float)
        load = np.clip(np.asarray(snapshot_cells_N, float), 0.0, None)
        if load.ndim != 2 or load.shape[0] != snap_t.size or load.shape[1] != self.cell_area.size:
            raise FlumeInputError("snapshot_cells_N", f"shape {load.shape}",
                                  f"(n_snapshots={snap_t.size}, n_cells={self.cell_area.size})")
        # keep the cells that ever carry load: saturation needs only those
        self.active = np.flatnonzero(load.sum(axis=0) > 0)
        self.snap_t = snap_t
        self.load = load[:, self.active]
        self.cum_load = np.vstack([np.zeros((1, self.active.size)), np.cumsum(self.load, 0)])
        self._lagged: dict[float, np.ndarray] = {}
        self._split: dict[tuple, np.ndarray] = {}

    @classmethod
    def from_run(cls, result, pad: str) -> "PadSignal":
        """From a :class:`postproc.run.FlumeRunResult` (the free flow, as the sensor reads)."""
        snap_t, snap = result.cell_snapshots(pad)
        return cls(result.forces["t_s"].to_numpy(), result.normal_force(pad), snap_t, snap,
                   result.pads[pad].cell_area_m2)

    # --- stages ---------------------------------------------------------------------
    def lagged(self, response_time_s: float) -> np.ndarray:
        key = float(response_time_s)
        if key not in self._lagged:
            self._lagged[key] = first_order_response(self.force, self.bin_s, key)
        return self._lagged[key]

    def framed(self, model: PadModel) -> np.ndarray:
        """The unsaturated frame value a frame ending at each bin would report."""
        y = self.lagged(model.response_time_s)
        if model.frame == "scan":
            return y
        m = max(1, int(round(model.window_s / self.bin_s)))
        c = np.concatenate([[0.0], np.cumsum(y)])
        k = np.arange(1, y.size + 1)
        lo = np.maximum(k - m, 0)
        return (c[k] - c[lo]) / m          # windows before the record's start read zero there

    def _shares(self, model: PadModel, bins: np.ndarray) -> np.ndarray:
        """The cell split (rows sum to 1, or 0 without contacts) of frames ending at ``bins``."""
        t = self.t[bins]
        hi = np.searchsorted(self.snap_t, t, side="right")
        if model.frame == "scan":
            lo = np.maximum(hi - 1, 0)
        else:
            lo = np.searchsorted(self.snap_t, t - model.window_s, side="right")
            lo = np.where(lo >= hi, np.maximum(hi - 1, 0), lo)   # no snapshot inside: the latest
        s = self.cum_load[hi] - self.cum_load[lo]
        tot = s.sum(axis=1, keepdims=True)
        return np.divide(s, tot, out=np.zeros_like(s), where=tot > 0)

    def _split_of(self, model: PadModel) -> np.ndarray:
        """Cell split of a frame ending at every bin (cached per frame formation: many
        lags and capacities share it)."""
        key = (model.frame, model.window_s if model.frame == "integrate" else 0.0)
        if key not in self._split:
            share = self._shares(model, np.arange(self.t.size)).astype(np.float32)
            # the largest load per cell area of each row: a frame saturates a cell only if
            # its total times this exceeds the capacity (Pa)
            peak_density = (share / self.cell_area[self.active][None, :]).max(axis=1) \
                if share.size else np.zeros(self.t.size)
            self._split[key] = (share, peak_density)
        return self._split[key]

    def frame_values(self, model: PadModel) -> np.ndarray:
        """Sensed value of a frame ending at each bin (the lag, the frame, each cell capped)."""
        v = self.framed(model)
        if self.active.size == 0:
            return v
        cap = model.capacity_pa * self.cell_area[self.active]
        split, density = self._split_of(model)
        # only frames whose most loaded cell would exceed its capacity change
        maybe = np.flatnonzero(v * density > model.capacity_pa)
        if maybe.size == 0:
            return v
        share = split[maybe]
        has = share.sum(axis=1) > 0
        capped = np.minimum(v[maybe, None] * share, cap[None, :]).sum(axis=1)
        out = v.copy()
        out[maybe] = np.where(has, capped, v[maybe])
        return out

    def phase_bins(self, model: PadModel) -> np.ndarray:
        """The bins that end nearest the frame times k / rate_hz (k = 1, 2, ... within the
        record): one phase of the frames, the one a force-time curve draws."""
        n = int(np.floor(self.t[-1] * model.rate_hz + 1e-9))
        k = np.rint((np.arange(1, n + 1) / model.rate_hz - self.t[0]) / self.bin_s).astype(int)
        return k[(k >= 0) & (k < self.t.size)]

    def saturated_cells(self, model: PadModel, bins: np.ndarray) -> np.ndarray:
        """How many cells read at their capacity in the frames ending at ``bins``."""
        bins = np.asarray(bins, int)
        if self.active.size == 0 or bins.size == 0:
            return np.zeros(bins.size, int)
        split, _ = self._split_of(model)
        cap = model.capacity_pa * self.cell_area[self.active]
        load = self.framed(model)[bins, None] * split[bins]
        return np.count_nonzero(load > cap[None, :], axis=1)

    def expected_peak(self, model: PadModel) -> float:
        """The peak frame averaged over a uniform frame phase (N)."""
        v = self.frame_values(model)
        period = max(1, int(round(1.0 / (model.rate_hz * self.bin_s))))
        n = int(np.ceil(v.size / period)) * period
        padded = np.zeros(n)
        padded[:v.size] = v
        return float(padded.reshape(-1, period).max(axis=0).mean())
