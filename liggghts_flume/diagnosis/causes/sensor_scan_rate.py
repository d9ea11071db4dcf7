"""``sensor_scan_rate``: pads that scan every cell at one instant, at this frame rate (Hz),
instead of integrating each frame over a window.  A slow scan misses short impact spikes and
reads a sustained load.  Post-processing only (re-sensing finished runs).

The baseline pad integrates 10 ms frames at 100 Hz, so no scan rate is the baseline; the
cause's reference value is the baseline pad's frame rate, read as a scan.  The searched range is
that of the joint fits (``diagnosis.features.SCAN_RATES_HZ``); the plausible one, with its
sources, is below."""

from ..features import SCAN_RATES_HZ
from ..plausible import Plausible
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
    joint_axis, joint_nodes = "frame_scan", SCAN_RATES_HZ     # the baseline integrates: no scan
    bound = "1-2000 frames/s spans tactile arrays from video-rate scanners to fast DAQs"
    pad_fields = ("frame", "rate_hz")
    plausible = Plausible(10.0, 1000.0, "capacitive and resistive tactile arrays of the 2010s "
                          "scan 256-element pads at tens to hundreds of frames/s; Tekscan I-Scan "
                          "to 1000 Hz, high-speed systems to 20 kHz; the paper gives no rate",
                          ("pps", "zvyagin2022", "gillis2013"))

    def baseline(self, scenario, sensors):
        return float(sensors.rate_hz)

    def apply_sensor(self, sensors, value):
        return sensors.replace(frame="scan", rate_hz=float(self.check(value)))
