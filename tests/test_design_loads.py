"""Design loads of a wall force series (postproc.design_loads): exact on hand-made series."""

import math

import numpy as np
import pytest

from liggghts_flume.errors import FlumeInputError
from postproc.design_loads import (averaged_key, averaged_peak_N, check_response_times,
                                   validation_of, wall_loads)


def _series(dt=1e-3, n=400):
    t = dt * np.arange(1, n + 1)        # bin i covers (t_{i-1}, t_i]
    return t, np.zeros(n)


def test_a_rectangular_pulse_gives_its_impulse_and_its_averaged_peaks():
    """A 10 ms pulse of 1,000 N: impulse 10 N s whatever the window; averaged over 5 ms the
    peak is the pulse's height, over 20 ms half of it, over 50 ms a fifth."""
    t, f = _series()
    f[100:110] = 1000.0
    loads = wall_loads(t, f, (0.005, 0.02, 0.05))
    assert loads["impulse_Ns"] == pytest.approx(10.0)
    assert loads["raw_peak_N"] == 1000.0
    assert loads[averaged_key(0.005)] == pytest.approx(1000.0)
    assert loads[averaged_key(0.02)] == pytest.approx(500.0)
    assert loads[averaged_key(0.05)] == pytest.approx(200.0)


def test_two_spikes_a_period_apart_are_read_by_the_window_that_holds_both():
    """The averaged peak is not monotone in the window: two 1 ms spikes 25 ms apart are both
    inside a 30 ms window (2/30 of a spike's N s) but one at a time in a 20 ms one (1/20)."""
    t, f = _series()
    f[100] = f[125] = 1000.0
    assert averaged_peak_N(t, f, 0.02) == pytest.approx(1000.0 / 20)
    assert averaged_peak_N(t, f, 0.03) == pytest.approx(2000.0 / 30)


@pytest.mark.parametrize("bad", [[], [0.0], [-0.01], [2.0], [math.nan], [0.02, 0.02], "x"])
def test_response_times_outside_what_is_allowed_name_the_parameter(bad):
    with pytest.raises(FlumeInputError, match="response_times_s"):
        check_response_times(bad)


def test_every_load_says_what_validates_it():
    t, f = _series()
    f[10] = 5.0
    for key in wall_loads(t, f):
        assert validation_of(key)
    assert "pad comparison" in validation_of("sensed_peak_N")
    assert "stiffness" in validation_of(averaged_key(0.02))
