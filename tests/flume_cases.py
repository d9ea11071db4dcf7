"""Small cases shared by the tests (kept here so the stored deck and the runs agree)."""

from liggghts_flume.geometry import Flume
from liggghts_flume.scenario import RunControl, Scenario


def reduced_scenario(**changes) -> Scenario:
    """Six C1 stones on a 1.0 m chute at 30 deg, wall 0.25 m from the toe; the two base
    pads (0.125 m each) tile the landing area between the toe and the wall."""
    base = Scenario(
        flume=Flume(slope_angle_deg=30.0, wall_offset_m=0.25, slope_length_m=1.0,
                    box_length_m=0.3, base_pad_length_m=0.125),
        cluster="C1", shape="clumps", seed=3, n_stones=6,
        # the smooth stones these cases were made with (their stored decks and measured
        # numbers; also the default); faceted-v1 has tests of its own (test_stone_shapes,
        # test_deck)
        stone_shape="rounded-v1",
        control=RunControl(settle_time_s=0.5, max_time_s=1.5, min_time_s=0.8,
                           quench_time_s=0.3))
    return base.replace(**changes)
