"""``sensor_response_time``: the pads' compliant dielectric follows its load with a first-order
lag of this time constant (s); 0 is an ideal cell.  A lag flattens spikes shorter than it.
Post-processing only (re-sensing finished runs).

The searched range is that of the joint fits (``diagnosis.features.RESPONSE_TIMES_S``, its
smallest non-zero value to 1 s); the plausible one, with its sources, is below."""

from ..features import BASE_RESPONSE_S, RESPONSE_TIMES_S
from ..plausible import Plausible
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
    joint_axis, joint_nodes, joint_baseline = "response", RESPONSE_TIMES_S, BASE_RESPONSE_S
    bound = "0 (an ideal dielectric) to 1 s (a foam that creeps over a whole test)"
    pad_fields = ("response_time_s",)
    plausible = Plausible(0.0, 0.05, "the compliant dielectric of a capacitive tactile cell "
                          "responds in ms to tens of ms", ("dahiya2010", "gao2013"))

    def baseline(self, scenario, sensors):
        return float(sensors.response_time_s)

    def apply_sensor(self, sensors, value):
        return sensors.replace(response_time_s=float(self.check(value)))
