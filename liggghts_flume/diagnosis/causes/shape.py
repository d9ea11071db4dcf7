"""``shape``: the stones' shape, spheres or multisphere clumps (the paper's central contrast:
spheres roll where angular rocks slide, tumble or stop).  Needs new runs; each shape takes its
own calibrated contact (inputs/calibrated.toml)."""

from ..plausible import choice
from . import Cause, register


@register
class Shape(Cause):
    name = "shape"
    meaning = "stone shape: equivalent spheres or 12-sphere clumps of the rock meshes"
    parameter = "shape (category)"
    kind = "categorical"
    categories = ("spheres", "clumps")
    joint_axis, joint_nodes, joint_baseline = "shape", categories, "spheres"
    plausible = choice("a modelling choice: spheres or clumps")

    def baseline(self, scenario, sensors):
        return scenario.shape

    def apply_run(self, scenario, value):
        return scenario.replace(shape=self.check(value))

    def model_entry(self, value):
        return "model", {"shape": self.check(value)}
