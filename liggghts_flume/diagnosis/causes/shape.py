"""``shape``: the stones' shape, spheres or multisphere clumps (the paper's central contrast:
spheres roll where angular rocks slide, tumble or stop).  Needs new runs; each shape takes its
own calibrated contact (inputs/calibrated.toml)."""

from . import Cause, register


@register
class Shape(Cause):
    name = "shape"
    meaning = "stone shape: equivalent spheres or 12-sphere clumps of the rock meshes"
    parameter = "shape (category)"
    kind = "categorical"
    categories = ("spheres", "clumps")

    def baseline(self, scenario, sensors):
        return scenario.shape

    def apply_run(self, scenario, value):
        return scenario.replace(shape=self.check(value))
