"""The fuller pad model on pulses whose readings are known in closed form (no solver)."""

import math

import numpy as np
import pytest

from liggghts_flume.errors import FlumeInputError
from postproc.pad_response import PadModel, PadSignal, first_order_response

BIN = 5e-5          # 20 kHz box-car bins, as the decks write them


def _signal(force, n_cells=4, load_cell=0):
    t = (np.arange(force.size) + 1) * BIN
    snap_t = t[::10]
    snaps = np.zeros((snap_t.size, n_cells))
    snaps[:, load_cell] = 1.0
    return PadSignal(t, force, snap_t, snaps, np.full(n_cells, 1e-3))


def _pulse(width_bins=4, peak=1000.0, at=20000, n=40000):
    f = np.zeros(n)
    f[at:at + width_bins] = peak
    return f


def test_first_order_response_of_a_step_is_the_exponential():
    f = np.ones(2000)
    y = first_order_response(f, BIN, 0.01)
    t = (np.arange(f.size) + 1) * BIN
    assert np.allclose(y, 1.0 - np.exp(-t / 0.01), rtol=1e-9, atol=1e-12)
    assert first_order_response(f, BIN, 0.0) is not None
    assert np.array_equal(first_order_response(f, BIN, 0.0), f)


def test_integrating_frames_read_the_impulse_over_the_window_whatever_the_phase():
    # 0.2 ms, 1000 N: impulse 0.2 N s; window = frame period = 10 ms (200 bins): 197 of the
    # 200 phases have one frame holding the whole pulse (20 N), 3 split it 3:1, 2:2, 1:3
    s = _signal(_pulse())
    assert s.expected_peak(PadModel(rate_hz=100.0, window_s=0.01)) == pytest.approx(
        (197 * 20.0 + 15.0 + 10.0 + 15.0) / 200)
    # a window of ten periods overlaps ten frames: every phase reads the whole impulse
    assert s.expected_peak(PadModel(rate_hz=100.0, window_s=0.1)) == pytest.approx(2.0)


def test_a_scan_sees_a_short_pulse_with_the_probability_of_hitting_it():
    # a scan every 10 ms (200 bins) lands inside a 4-bin pulse for 4 of the 200 phases
    s = _signal(_pulse())
    big = 1e9                          # no cell saturates
    assert s.expected_peak(PadModel(frame="scan", rate_hz=100.0, capacity_pa=big)) == \
        pytest.approx(1000.0 * 4 / 200)
    # the rated 345 kPa on a 1e-3 m^2 cell caps the 1000 N at 345 N
    assert s.expected_peak(PadModel(frame="scan", rate_hz=100.0)) == pytest.approx(345.0 * 4 / 200)
    # a slower dielectric spreads the pulse: a scan then reads the lag's tail at any phase
    lagged = s.expected_peak(PadModel(frame="scan", rate_hz=100.0, response_time_s=0.005,
                                      capacity_pa=big))
    tau = 0.005
    top = 1000.0 * (1 - math.exp(-4 * BIN / tau))          # the lag's value at the pulse end
    expect = np.mean([top * math.exp(-k * BIN / tau) for k in range(200)])
    assert lagged == pytest.approx(expect, rel=0.02)


def test_a_sustained_load_is_read_by_every_model_up_to_the_capacity():
    f = np.full(40000, 30.0)
    s = _signal(f)
    for m in (PadModel(), PadModel(frame="scan", rate_hz=7.0), PadModel(response_time_s=0.01)):
        assert s.expected_peak(m) == pytest.approx(30.0, rel=1e-6)
    # one cell of 1e-3 m^2 at 10 kPa holds 10 N
    assert s.expected_peak(PadModel(capacity_pa=10e3)) == pytest.approx(10.0)


@pytest.mark.parametrize("kw, name", [({"frame": "average"}, "frame"),
                                      ({"rate_hz": 0}, "rate_hz"),
                                      ({"response_time_s": -1.0}, "response_time_s"),
                                      ({"capacity_pa": -5}, "capacity_pa")])
def test_bad_pad_models_name_the_parameter(kw, name):
    with pytest.raises(FlumeInputError) as err:
        PadModel(**kw)
    assert name in str(err.value)


def test_uneven_bins_and_mismatched_snapshots_are_refused():
    t = np.array([1e-4, 2e-4, 5e-4])
    with pytest.raises(FlumeInputError, match="unevenly spaced"):
        PadSignal(t, np.ones(3), t, np.ones((3, 2)), np.ones(2))
    t = np.arange(1, 11) * BIN
    with pytest.raises(FlumeInputError, match="snapshot_cells_N"):
        PadSignal(t, np.ones(10), t[:3], np.ones((2, 2)), np.ones(2))


def test_times_printed_to_six_digits_read_as_the_exact_bins():
    # LIGGGHTS prints t with 6 significant digits: past 1 s the 5.30e-5 s bins print as 5e-5
    # or 6e-5 s, and on a record that runs to 4 s most print as 5e-5.  The median was then
    # 6 % short, and so were the frame period and window counted in bins: three campaign
    # runs that ran to 4 s read 3-5 % off their shorter reruns, bin for bin the same flow.
    bin_s = 5.2998e-5
    t = (np.arange(75470) + 1) * bin_s                     # 0 to 4.0 s
    printed = np.array([float(f"{x:.6g}") for x in t])
    f = _pulse(width_bins=40, at=40000, n=t.size)          # a 2.1 ms pulse at t = 2.12 s
    snaps = np.ones((t[::10].size, 1))
    exact = PadSignal(t, f, t[::10], snaps, np.full(1, 1e-3))
    rounded = PadSignal(printed, f, printed[::10], snaps, np.full(1, 1e-3))
    assert np.median(np.diff(printed)) < 0.95 * bin_s      # what the median gave
    assert rounded.bin_s == pytest.approx(bin_s, rel=1e-6)
    model = PadModel(frame="integrate", rate_hz=100.0, window_s=0.01)
    assert rounded.expected_peak(model) == pytest.approx(exact.expected_peak(model), rel=1e-6)
