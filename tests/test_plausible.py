"""Plausible ranges: every cause has one, with its source, and estimates are judged by it."""

import pytest

from liggghts_flume.diagnosis import joint
from liggghts_flume.diagnosis.causes import REGISTRY
from liggghts_flume.diagnosis.plausible import (REFERENCES, is_physical, judge, plausible,
                                                plausible_table)
from liggghts_flume.errors import FlumeInputError


def test_every_cause_has_a_plausible_range_with_a_source():
    names = set(REGISTRY) | set(joint.JOINT_CAUSES) | set(joint.RUN_AXIS_CAUSE.values())
    missing = sorted(names - set(plausible_table()))
    assert not missing, missing
    for name in names:
        p = plausible(name)
        assert p.basis
        assert all(r in REFERENCES for r in p.refs)
        if p.lo is not None:               # a number: a range and at least one source
            assert p.lo < p.hi and p.refs, name


@pytest.mark.parametrize("cause, value, verdict", [
    ("sensor_scan_rate", 1.438, "implausible"),     # extended-v2's pad
    ("sensor_scan_rate", 40.0, "plausible"),
    ("sensor_capacity", 16.7, "implausible"),       # 5 % of the pads' rated 345 kPa
    ("wall_pad_friction", 0.1, "implausible"),      # below any cover but a PTFE-like film
    ("runout_friction", 1.027, "plausible"),
    ("contact_law", "hertz", "a choice"),
])
def test_estimates_are_judged_against_the_plausible_range(cause, value, verdict):
    assert judge(cause, value) == verdict


def test_physical_causes_are_everything_but_the_pad():
    assert not is_physical("sensor_scan_rate") and not is_physical("sensor_window")
    assert is_physical("wall_pad_friction") and is_physical("contact_law")
    with pytest.raises(FlumeInputError, match="no_such_cause"):
        plausible("no_such_cause")
