"""``sensor_capacity``: the pressure at which a pad cell saturates (kPa).  The paper's wall
pads are rated 345 kPa and its landing pads 138 kPa; a lower effective capacity (or a cell
that saturates early) clips concentrated impacts.  The parameter is the wall pads' capacity;
the landing pads keep the rated ratio 138/345.  Post-processing only."""

from . import BASE_CAPACITY_PA, WALL_CAPACITY_PA, Cause, register


@register
class SensorCapacity(Cause):
    name = "sensor_capacity"
    meaning = "cell saturation pressure of the tactile pads (wall; landing pads in proportion)"
    parameter = "wall-pad cell capacity (kPa)"
    needs_runs = False
    lo, hi = 20.0, 1000.0
    log_scale = True
    grid_points = 15

    def baseline(self, scenario, sensors):
        return sensors.wall_capacity_pa / 1e3

    def apply_sensor(self, sensors, value):
        kpa = float(self.check(value))
        return sensors.replace(wall_capacity_pa=kpa * 1e3,
                               base_capacity_pa=kpa * 1e3 * BASE_CAPACITY_PA / WALL_CAPACITY_PA)
