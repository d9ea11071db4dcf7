"""The model variants that need a calibration of their own (another normal contact law,
clump resolution or rolling-resistance model), each with its calibration file, and the
Scenario of a variant at its calibration.  Data and pure functions: the calibrating and the
running are ``recalibrated.py``'s."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from ..calibrated import calibrated_contact, calibration_model, read_calibrated
from ..errors import FlumeInputError
from ..paths import data_path
from ..scenario import Scenario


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
    # friction (flume calibrate heap-shape); the default clumps since then
    Recalibration("stone_shape", "faceted-v1", "inputs/calibrated-faceted-v1.toml",
                  (("stone_shape", "faceted-v1"), ("spheres_per_clump", 24)), ("clumps",)),
)


def recalibration(cause: str, value) -> Recalibration:
    for r in RECALIBRATIONS:
        if r.cause == cause and r.value == value:
            return r
    known = ", ".join(r.name for r in RECALIBRATIONS if r.cause == cause)
    raise FlumeInputError(cause, value, f"one of the re-calibrated variants ({known})")


def recalibrated_scenario(scenario: Scenario, rec: Recalibration) -> Scenario:
    """``scenario`` with ``rec``'s calibrated contact and clump resolution (spheres keep
    the default resolution: it does not describe a sphere)."""
    if scenario.shape not in rec.shapes:
        raise FlumeInputError(rec.cause, rec.value,
                              f"a variant calibrated for {', '.join(rec.shapes)}, "
                              f"not {scenario.shape}")
    if not calibrated(rec):
        raise FlumeInputError(rec.cause, rec.value,
                              f"a calibrated variant: {rec.file} lacks its drop and heap "
                              "calibration (python -m liggghts_flume.diagnosis.recalibrated "
                              f"{rec.name} --calibrate-only makes it)")
    m = calibration_model(rec.path)
    changes = {"contact": calibrated_contact(scenario.shape, rec.path)}
    if scenario.shape == "clumps":
        changes["spheres_per_clump"] = int(m["spheres_per_clump"])
        # the stones the variant was calibrated with (files before issue 26: rounded-v1)
        changes["stone_shape"] = m.get("stone_shape", "rounded-v1")
    return scenario.replace(**changes)


def calibrated(rec: Recalibration) -> bool:
    """Both tests of every shape of ``rec`` are in its file (the final drop included)."""
    data = read_calibrated(rec.path)
    return all("drop" in data.get(s, {}) and "heap" in data.get(s, {})
               and data[s]["drop"].get("rolling_friction") == data[s]["heap"]["rolling_friction"]
               for s in rec.shapes)
