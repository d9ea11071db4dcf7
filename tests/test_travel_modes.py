"""Travel-mode classification on synthetic trajectories with known answers."""

import numpy as np
import pytest

from postproc.travel_modes import TravelModeCriteria, classify, fractions

ANGLE = np.radians(30.0)
N = np.array([np.sin(ANGLE), 0.0, np.cos(ANGLE)])      # out of the slope
DOWN = np.array([np.cos(ANGLE), 0.0, -np.sin(ANGLE)])  # downslope, along the bed
R = 0.025
T = np.linspace(0.0, 0.5, 101)
G = np.array([0.0, 0.0, -9.81])


def _along_bed(mu: float) -> np.ndarray:
    """Velocity of a body moving down the bed from rest with net acceleration g(sin - mu cos)."""
    a = 9.81 * (np.sin(ANGLE) - mu * np.cos(ANGLE))
    return (0.2 + a * T)[:, None] * DOWN


def test_a_pure_slide_is_sliding():
    v = _along_bed(mu=0.38)
    w = np.zeros_like(v)
    r_c = np.tile(-R * N, (T.size, 1))
    labels = classify(v, w, r_c, np.zeros(T.size), N)
    assert (labels == "sliding").all()
    assert fractions(labels) == {"sliding": 1.0, "rolling": 0.0, "bouncing": 0.0, "carried": 0.0}


def test_a_pure_roll_is_rolling():
    v = _along_bed(mu=0.0) * (5.0 / 7.0)          # a solid sphere rolls at 5/7 g sin
    w = np.cross(N, v) / R                         # no slip: v + w x (-R n) = 0
    r_c = np.tile(-R * N, (T.size, 1))
    assert np.allclose(v + np.cross(w, r_c), 0.0)
    labels = classify(v, w, r_c, np.full(T.size, 0.0005), N)
    assert (labels == "rolling").all()


def test_a_roll_with_some_slip_is_still_rolling_and_a_spinning_slide_is_sliding():
    v = _along_bed(mu=0.0)
    r_c = np.tile(-R * N, (T.size, 1))
    assert (classify(v, 0.9 * np.cross(N, v) / R, r_c, np.zeros(T.size), N) == "rolling").all()
    # spinning backwards while sliding: the contact point slips faster than the centre moves
    assert (classify(v, -0.5 * np.cross(N, v) / R, r_c, np.zeros(T.size), N) == "sliding").all()


def test_a_ballistic_flight_is_bouncing():
    x0 = 0.06 * N                                  # launched 6 cm off the bed (centre)
    v0 = 2.0 * DOWN + 1.5 * N
    x = x0 + v0 * T[:, None] + 0.5 * G * T[:, None] ** 2
    v = v0 + G * T[:, None]
    gap = x @ N - R                                # lowest point's height above the bed
    fly = gap > 0.0
    assert fly.sum() > 20
    w = np.tile([0.0, 30.0, 0.0], (T.size, 1))    # tumbling in the air
    labels = classify(v[fly], w[fly], np.tile(-R * N, (fly.sum(), 1)), gap[fly], N)
    assert (labels == "bouncing").all()


def test_a_grazing_impact_and_rest():
    c = TravelModeCriteria()
    v = [DOWN - 1.0 * N]                           # striking the bed hard
    assert classify(v, [[0, 0, 0]], [-R * N], [0.0], N)[0] == "bouncing"
    still = classify([DOWN * 0.01], [[0, 0, 0]], [-R * N], [0.0], N)
    assert still[0] == "rest" and c.rest_speed_m_s > 0.01
    assert np.isnan(fractions(still)["sliding"])


def test_classify_checks_shapes():
    with pytest.raises(ValueError):
        classify(np.zeros((3, 3)), np.zeros((2, 3)), np.zeros((3, 3)), np.zeros(3), N)


def test_a_stone_riding_on_another_is_carried_not_bouncing():
    """Off the bed by a stone's height, moving along the slope, touching another stone."""
    v = _along_bed(mu=0.0)
    w = np.zeros_like(v)
    r_c = np.tile(-R * N, (T.size, 1))
    gap = np.full(T.size, 2 * R)
    alone = classify(v, w, r_c, gap, N)
    assert (alone == "bouncing").all()
    riding = classify(v, w, r_c, gap, N, touching=np.ones(T.size, bool))
    assert (riding == "carried").all()
    # striking the bed (large normal speed) stays bouncing even when touching
    strike = classify(v - 1.0 * N, w, r_c, gap, N, touching=np.ones(T.size, bool))
    assert (strike == "bouncing").all()


def test_touching_is_found_from_sphere_positions():
    import pandas as pd

    from postproc.travel_modes import _touching

    df = pd.DataFrame({"step": [1, 1, 1, 2, 2], "id": [1, 2, 3, 1, 2],
                       "x": [0.0, 0.051, 0.5, 0.0, 0.2], "y": 0.0, "z": 0.0,
                       "radius": [0.025, 0.025, 0.025, 0.025, 0.025]})
    assert _touching(df, "id", 0.003).tolist() == [True, True, False, False, False]
