"""``bed``: the flume's surface, the paper's perforated ebonite sheet (202 holes of 5 cm that
catch and tip stones) or a smooth bed.  Needs new runs."""

import dataclasses

from ..plausible import choice
from . import Cause, register


@register
class Bed(Cause):
    name = "bed"
    meaning = "flume lining: perforated sheet or smooth bed"
    parameter = "bed (category)"
    kind = "categorical"
    categories = ("perforated", "smooth")
    plausible = choice("a modelling choice: the perforated sheet or a smooth bed")

    def baseline(self, scenario, sensors):
        return scenario.flume.bed

    def apply_run(self, scenario, value):
        return scenario.replace(flume=dataclasses.replace(scenario.flume, bed=self.check(value)))
