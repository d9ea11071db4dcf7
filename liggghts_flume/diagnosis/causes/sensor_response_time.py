"""``sensor_response_time``: the pads' compliant dielectric follows its load with a first-order
lag of this time constant (s); 0 is an ideal cell.  A lag flattens spikes shorter than it.
Post-processing only (re-sensing finished runs).

The searched range is that of the joint fits (``diagnosis.features.RESPONSE_TIMES_S``, its
smallest non-zero value to 1 s); the plausible one and its sources are in
``diagnosis.plausible``."""

from ..features import RESPONSE_TIMES_S
from . import Cause, register


@register
class SensorResponseTime(Cause):
    name = "sensor_response_time"
    meaning = "response time of the pads' compliant dielectric (first-order lag)"
    parameter = "response time (s)"
    needs_runs = False
    lo, hi = min(t for t in RESPONSE_TIMES_S if t > 0), max(RESPONSE_TIMES_S)
    log_scale = True
    grid_points = 15

    def baseline(self, scenario, sensors):
        return float(sensors.response_time_s)

    def apply_sensor(self, sensors, value):
        return sensors.replace(response_time_s=float(self.check(value)))
