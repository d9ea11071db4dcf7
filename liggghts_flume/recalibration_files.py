"""The model choices that need a calibration of their own (another normal contact law, clump
resolution, rolling-resistance model or stone shape), each with its calibration file.

Data only, low in the layers: a model file (``models``) names a re-calibrated choice and is
checked against this table; what the choice does to a Scenario is
``recalibrated_scenarios``'; the calibrating is ``diagnosis.recalibrated``'s.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from .errors import FlumeInputError
from .paths import data_path


@dataclass(frozen=True)
class Recalibration:
    """One re-calibrated model variant: the cause it is a value of, the value, its file."""

    cause: str
    value: object
    file: str                          # relative to the repository root
    model: tuple[tuple[str, object], ...]
    shapes: tuple[str, ...]

    @property
    def path(self) -> Path:
        return data_path(self.file.removeprefix("inputs/"))

    @property
    def name(self) -> str:
        return f"{self.cause}={self.value}"


RECALIBRATIONS = (
    Recalibration("contact_law", "hertz", "inputs/calibrated-hertz.toml",
                  (("normal_law", "hertz"),), ("spheres", "clumps")),
    Recalibration("clump_resolution", 24, "inputs/calibrated-clumps24.toml",
                  (("spheres_per_clump", 24),), ("clumps",)),
    Recalibration("rolling_model", "epsd3", "inputs/calibrated-epsd3.toml",
                  (("rolling_model", "epsd3"),), ("clumps",)),
    Recalibration("rolling_model", "cdt", "inputs/calibrated-cdt.toml",
                  (("rolling_model", "cdt"),), ("clumps",)),
    Recalibration("clump_resolution", 48, "inputs/calibrated-clumps48.toml",
                  (("spheres_per_clump", 48),), ("clumps",)),
    # issue 26: the faceted stones, their angularity calibrated on the heap without rolling
    # friction (flume calibrate heap-shape)
    Recalibration("stone_shape", "faceted-v1", "inputs/calibrated-faceted-v1.toml",
                  (("stone_shape", "faceted-v1"), ("spheres_per_clump", 24)), ("clumps",)),
)

#: the causes that are re-calibrated choices
RECALIBRATED_CAUSES = tuple(dict.fromkeys(r.cause for r in RECALIBRATIONS))


def recalibration(cause: str, value) -> Recalibration:
    for r in RECALIBRATIONS:
        if r.cause == cause and r.value == value:
            return r
    known = ", ".join(r.name for r in RECALIBRATIONS if r.cause == cause)
    raise FlumeInputError(cause, value, f"one of the re-calibrated variants ({known})")
