"""``sensor_scan_rate``: pads that scan every cell at one instant, at this frame rate (Hz),
instead of integrating each frame over a window.  A slow scan misses short impact spikes and
reads a sustained load.  Post-processing only (re-sensing finished runs).

The baseline pad integrates 10 ms frames at 100 Hz, so no scan rate is the baseline; the
cause's reference value is the baseline pad's frame rate, read as a scan.  The searched range is
that of the joint fits (``diagnosis.features.SCAN_RATES_HZ``); the plausible one and its
sources are in ``diagnosis.plausible``."""

from ..features import SCAN_RATES_HZ
from . import Cause, register


@register
class SensorScanRate(Cause):
    name = "sensor_scan_rate"
    meaning = "frame rate of a pad that scans its cells instantaneously"
    parameter = "scan rate (Hz)"
    needs_runs = False
    lo, hi = min(SCAN_RATES_HZ), max(SCAN_RATES_HZ)
    log_scale = True
    grid_points = 15

    def baseline(self, scenario, sensors):
        return float(sensors.rate_hz)

    def apply_sensor(self, sensors, value):
        return sensors.replace(frame="scan", rate_hz=float(self.check(value)))
