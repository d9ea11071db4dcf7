"""``sensor_capacity``: the pressure at which a pad cell saturates (kPa).  The paper's wall
pads are rated 345 kPa and its landing pads 138 kPa; a lower effective capacity (or a cell
that saturates early) clips concentrated impacts.  The parameter is the wall pads' capacity;
the landing pads keep the rated ratio 138/345.  Post-processing only.  The searched range is
the joint fits' grid (``diagnosis.features.CAPACITIES_KPA``)."""

from ..features import BASE_CAPACITY_KPA, CAPACITIES_KPA
from ..plausible import Plausible
from . import BASE_CAPACITY_PA, WALL_CAPACITY_PA, Cause, register


@register
class SensorCapacity(Cause):
    name = "sensor_capacity"
    meaning = "cell saturation pressure of the wall pads (landing pads in proportion)"
    parameter = "wall-pad cell capacity (kPa)"
    needs_runs = False
    lo, hi = min(CAPACITIES_KPA), max(CAPACITIES_KPA)
    log_scale = True
    grid_points = 15
    joint_axis, joint_nodes, joint_baseline = "capacity", CAPACITIES_KPA, BASE_CAPACITY_KPA
    bound = "3 kPa is the weight of a 5 cm stone on one 37.5 x 18.75 mm cell"
    pad_fields = ("wall_capacity_pa", "base_capacity_pa")
    plausible = Plausible(345.0, 700.0, "a cell reads linearly to its rated full scale (345 kPa "
                          "on the wall, 138 kPa on the landing pads) and clips near 1-2 times it",
                          ("meguid2017", "zvyagin2022"))

    def baseline(self, scenario, sensors):
        return sensors.wall_capacity_pa / 1e3

    def apply_sensor(self, sensors, value):
        kpa = float(self.check(value))
        return sensors.replace(wall_capacity_pa=kpa * 1e3,
                               base_capacity_pa=kpa * 1e3 * BASE_CAPACITY_PA / WALL_CAPACITY_PA)
