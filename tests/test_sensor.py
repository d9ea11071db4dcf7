import numpy as np
import pytest

from liggghts_flume.errors import FlumeInputError
from postproc.sensor import TactileSensor


def _pulse(rate_hz=20000.0, t_end=0.1, t0=0.03, width=0.0005, peak=1000.0):
    t = np.arange(1, int(t_end * rate_hz) + 1) / rate_hz
    f = np.where((t > t0) & (t <= t0 + width), peak, 0.0)
    return t, f


def test_window_mean_preserves_impulse_and_lowers_a_short_peak():
    t, f = _pulse()
    s = TactileSensor(sampling_rate_hz=1000.0, window_s=0.005)
    out = s.sense(t, f)
    assert np.allclose(out.t_s, np.arange(1, 101) / 1000.0)      # frames at k / rate
    mean = out.unsaturated_N
    # a 0.5 ms, 1000 N pulse averaged over 5 ms: 100 N at most
    assert mean.max() == pytest.approx(100.0, rel=1e-6)
    # windows tile the record when window == 5 frame periods: every frame sees the impulse 5x
    assert mean.sum() * 0.005 == pytest.approx(5 * 1000.0 * 0.0005, rel=1e-6)


def test_constant_load_is_read_exactly():
    t = np.arange(1, 2001) / 20000.0
    s = TactileSensor(sampling_rate_hz=100.0)
    out = s.sense(t, np.full(t.size, 42.0))
    assert np.allclose(out.sensed_N, 42.0)
    assert not out.saturation_applied


def test_saturation_caps_each_cell():
    t = np.arange(1, 2001) / 20000.0
    s = TactileSensor(capacity_pa=1000.0, sampling_rate_hz=100.0)
    area = np.full(4, 0.01)                  # 10 N capacity per cell
    snap_t = np.array([0.005, 0.015, 0.025])
    snaps = np.array([[30.0, 0.0, 0.0, 0.0]] * 3)   # all the load on cell 0
    out = s.sense(t, np.full(t.size, 30.0), cell_area_m2=area, snapshot_t=snap_t,
                  snapshot_cells=snaps)
    assert out.saturation_applied
    assert out.sensed_N[2] == pytest.approx(10.0)
    assert out.unsaturated_N[2] == pytest.approx(30.0)
    # spread over four cells the same load is below capacity
    spread = s.sense(t, np.full(t.size, 30.0), cell_area_m2=area, snapshot_t=snap_t,
                     snapshot_cells=np.full((3, 4), 7.5))
    assert spread.sensed_N[2] == pytest.approx(30.0)


def test_the_frames_of_a_curve_are_one_phase_of_the_expected_peak_s():
    """One implementation of a reading: the frames ``sense`` draws are those the expected
    peak averages over phases, at the phase whose frames end at k / rate."""
    from postproc.pad_response import PadSignal

    rng = np.random.default_rng(3)
    t = np.arange(1, 4001) / 20000.0 + 1.3e-5          # bins not aligned with the frames
    f = np.where(rng.random(t.size) < 0.01, rng.uniform(0, 2000, t.size), 0.0)
    area = np.full(4, 0.01)
    snap_t = np.arange(0.0005, 0.2, 0.001)
    snaps = rng.uniform(0, 10, (snap_t.size, 4))
    for s in (TactileSensor(capacity_pa=2000.0, sampling_rate_hz=100.0),
              TactileSensor(capacity_pa=2000.0, sampling_rate_hz=50.0, frame="scan"),
              TactileSensor(capacity_pa=2000.0, response_time_s=0.003)):
        out = s.sense(t, f, cell_area_m2=area, snapshot_t=snap_t, snapshot_cells=snaps)
        sig = PadSignal(t, f, snap_t, snaps, area)
        period = int(round(1.0 / (s.sampling_rate_hz * sig.bin_s)))
        values = sig.frame_values(s.pad_model())
        phases = [values[p::period].max() for p in range(period)]
        assert out.peak_N in phases
        assert min(phases) <= out.peak_N <= max(phases)
        assert np.mean(phases) == pytest.approx(sig.expected_peak(s.pad_model()), rel=1e-9)
        assert np.all(np.abs(out.t_s - np.rint(out.t_s * s.sampling_rate_hz)
                             / s.sampling_rate_hz) <= sig.bin_s / 2 + 1e-12)


@pytest.mark.parametrize("kw", [{"capacity_pa": 0}, {"sampling_rate_hz": -1}, {"window_s": 0}])
def test_bad_sensor_input(kw):
    with pytest.raises(FlumeInputError) as err:
        TactileSensor(**kw)
    assert list(kw)[0] in str(err.value)
