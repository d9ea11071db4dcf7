"""Model criticism: what the simulation gets wrong, its cause, and the gain of fixing it.

* :mod:`.causes` -- the registry of candidate causes (one small module each);
* :mod:`.scenarios` -- where to look (``small``: a reduced flume for CI; ``paper``);
* :func:`synthesize` -- measured-like data with effects planted (the truth kept apart);
* :func:`diagnose` -- the runs a measured CSV needs, their features, the joint fits and
  forward selection (``round2.criticize``), the report.
"""

from .causes import REGISTRY, SensorSettings, cause_names, get_cause
from .diagnose import diagnose, read_measured
from .scenarios import DiagnosisScenario, get_scenario
from .synthesize import parse_effects, synthesize

__all__ = ["REGISTRY", "SensorSettings", "cause_names", "get_cause", "diagnose",
           "read_measured", "DiagnosisScenario", "get_scenario", "parse_effects", "synthesize"]
