"""``sensor_window``: the time over which a pad frame averages the force (s).  The paper gives
neither the pads' frame rate nor their averaging; a longer window flattens short impact
pulses.  Post-processing only (re-sensing finished runs)."""

from . import Cause, register


@register
class SensorWindow(Cause):
    name = "sensor_window"
    meaning = "averaging window of a tactile pad frame"
    parameter = "window (s)"
    needs_runs = False
    lo, hi = 0.002, 0.1
    log_scale = True
    grid_points = 15

    def baseline(self, scenario, sensors):
        return float(sensors.window_s)

    def apply_sensor(self, sensors, value):
        return sensors.replace(window_s=float(self.check(value)))
