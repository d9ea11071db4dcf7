"""``sensor_window``: the time over which a pad frame averages the force (s).  The paper gives
neither the pads' frame rate nor their averaging; a longer window flattens short impact
pulses.  Post-processing only (re-sensing finished runs).  The searched range is the joint
fits' grid (``diagnosis.features.SENSOR_WINDOWS_S``)."""

from ..features import BASE_WINDOW_S, SENSOR_WINDOWS_S
from ..plausible import Plausible
from . import Cause, register


@register
class SensorWindow(Cause):
    name = "sensor_window"
    meaning = "integration window of a pad frame (100 frames/s)"
    parameter = "window (s)"
    needs_runs = False
    lo, hi = min(SENSOR_WINDOWS_S), max(SENSOR_WINDOWS_S)
    log_scale = True
    grid_points = 15
    joint_axis, joint_nodes, joint_baseline = "frame_window", SENSOR_WINDOWS_S, BASE_WINDOW_S
    bound = "2 s is longer than a test's whole flow; past it every reading is impulse/window"
    pad_fields = ("frame", "window_s")
    plausible = Plausible(0.001, 0.1, "a frame integrates at most its own period: 10-1000 "
                          "frames/s is 1-100 ms", ("pps", "zvyagin2022"))

    def baseline(self, scenario, sensors):
        return float(sensors.window_s)

    def apply_sensor(self, sensors, value):
        return sensors.replace(frame="integrate", window_s=float(self.check(value)))
