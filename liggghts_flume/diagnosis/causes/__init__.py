"""The cause catalogue: every candidate cause of a discrepancy between simulation and
measurement, each declared once, in its own module of this package.

Each cause is a model extension with a physical meaning and one parameter: a number within a
range (``kind = "continuous"``) or a category (``"categorical"``).  Its ``role`` says how it
is tried: a ``pad`` cause re-reads finished runs (it changes the pad model), a ``run`` cause
needs new LIGGGHTS runs (it changes the Scenario's contact or bed), a ``choice`` is a model
choice (the stones' shape, or a value that comes with a calibration of its own).

A cause declares in one place everything the rest reads: its searched range (``lo``/``hi``, or
its ``categories``; a pad cause's is its grid on the features table, ``joint_nodes``), its
*plausible* range with its sources (``plausible``, a :class:`..plausible.Plausible`), the
features column its variant runs differ in (``features_column``), its axis in the joint fits
(``joint_axis``, pad causes and the shape), and how a model file holds it (``model_entry``).
The joint fits (``joint.JOINT_CAUSES``, ``joint.RUN_AXIS_CAUSE``), ``synthesize``, ``flume
adopt`` and the report's cause table are built from this registry.

Adding a cause is one small module in this package: a subclass of :class:`Cause` with its
class attributes filled in, ``apply_run`` or ``apply_sensor`` overridden, decorated with
``@register``, and the module's name added to ``_MODULES`` below.
"""

from __future__ import annotations

import importlib
import math
from dataclasses import fields, replace
from typing import ClassVar

from postproc.pad_response import BASE_CAPACITY_PA, WALL_CAPACITY_PA  # noqa: F401  (causes' use)

from ...errors import FlumeInputError, check_range
from ...models import PadSettings
from ...scenario import Scenario
from ..plausible import Plausible

# The pads a cause changes are the model files' pads (one pad model: models.PadSettings; the
# name is kept for the diagnosis API).
SensorSettings = PadSettings


class Cause:
    """One candidate cause.  Subclasses fill in the class attributes."""

    name: ClassVar[str]
    meaning: ClassVar[str]                    # what it stands for physically
    parameter: ClassVar[str]                  # the parameter's name and unit
    kind: ClassVar[str] = "continuous"        # or "categorical"
    needs_runs: ClassVar[bool] = True         # False: post-processing only
    lo: ClassVar[float] = math.nan            # continuous: the range searched
    hi: ClassVar[float] = math.nan
    log_scale: ClassVar[bool] = False         # interpolate and search in log(parameter)
    grid_points: ClassVar[int] = 3            # values tried (with the baseline's) when fitting
    categories: ClassVar[tuple[str, ...]] = ()
    # the features column (diagnosis/features.py) a run cause's variant runs differ in; "" for
    # a cause the features table does not hold as a run input (a pad cause reads finished runs)
    features_column: ClassVar[str] = ""
    # what the value may physically be, with its sources (diagnosis/plausible.py)
    plausible: ClassVar[Plausible]
    # the joint fits' axis on the features grid (pad causes and the shape; a run cause's axis
    # is its variant runs), its nodes (the searched values) and the baseline's value on it
    joint_axis: ClassVar[str] = ""
    joint_nodes: ClassVar[tuple] = ()
    joint_baseline: ClassVar[object] = None
    bound: ClassVar[str] = ""                 # why the searched range stops where it does
    # a pad cause: the PadSettings fields its value sets (what a model file's [pad] holds)
    pad_fields: ClassVar[tuple[str, ...]] = ()

    @property
    def role(self) -> str:
        """``pad`` (re-reads finished runs), ``run`` (new runs of another contact or bed) or
        ``choice`` (a categorical model choice: the shape, a re-calibrated variant)."""
        if not self.needs_runs:
            return "pad"
        return "choice" if self.kind == "categorical" else "run"

    @property
    def unit(self) -> str:
        """The parameter's unit, from ``parameter`` ("window (s)" -> "s")."""
        p = self.parameter
        return p[p.rfind("(") + 1:-1] if p.endswith(")") else ""

    # --- values ------------------------------------------------------------------------
    def baseline(self, scenario: Scenario, sensors: SensorSettings):
        """The parameter's value in the baseline model."""
        raise NotImplementedError

    def check(self, value):
        """``value`` if allowed, else FlumeInputError naming the cause and its range."""
        if self.kind == "categorical":
            # a category as given or as typed on a command line ("24" for the integer 24)
            for c in self.categories:
                if value == c or str(value) == str(c):
                    return c
            raise FlumeInputError(self.name, value,
                                  f"one of {', '.join(map(str, self.categories))}")
        return check_range(self.name, value, self.lo, self.hi)

    def grid(self, scenario: Scenario, sensors: SensorSettings, points=None) -> list:
        """The values at which predictions are made: the baseline and ``points`` others
        spread over the range (default ``grid_points``), or, when ``points`` is a sequence,
        the baseline and those values (each checked against the range)."""
        base = self.baseline(scenario, sensors)
        if self.kind == "categorical":
            return [base] + [c for c in self.categories if c != base]
        if points is not None and not isinstance(points, int):
            pts = [float(self.check(float(v))) for v in points]
        else:
            n = self.grid_points if points is None else points
            if self.log_scale:
                pts = [math.exp(x) for x in _linspace(math.log(self.lo), math.log(self.hi), n)]
            else:
                pts = _linspace(self.lo, self.hi, n)
            pts = [min(max(float(f"{p:.6g}"), self.lo), self.hi) for p in pts]  # exp(log) noise
        return sorted(set([base] + [p for p in pts if not math.isclose(p, base, rel_tol=0.05)]))

    # --- effects -----------------------------------------------------------------------
    def apply_run(self, scenario: Scenario, value) -> Scenario:
        """The Scenario with the cause at ``value`` (causes that need runs override this)."""
        return scenario

    def apply_sensor(self, sensors: SensorSettings, value) -> SensorSettings:
        """The sensor model with the cause at ``value`` (post-processing causes override)."""
        return sensors

    def model_entry(self, value) -> tuple[str, dict]:
        """How a model file holds this cause at ``value``: (section, {key: value}), the
        section one of ``contact``, ``pad``, ``recalibrated`` or ``model``.  A cause a model
        cannot hold raises FlumeInputError naming it."""
        if self.pad_fields:
            pads = self.apply_sensor(PadSettings(), value)
            return "pad", {f: getattr(pads, f) for f in self.pad_fields}
        raise FlumeInputError("selected cause", self.name,
                              "a cause a model file can hold (" + ", ".join(
                                  n for n, c in REGISTRY.items() if c.can_be_adopted) + ")")

    @property
    def can_be_adopted(self) -> bool:
        return bool(self.pad_fields) or type(self).model_entry is not Cause.model_entry

    def searched(self) -> list:
        """The searched range [lo, hi], or the categories."""
        if self.kind == "categorical":
            return list(self.categories)
        return [self.lo, self.hi]

    def describe(self) -> dict:
        d = {"cause": self.name, "meaning": self.meaning, "parameter": self.parameter,
             "kind": self.kind, "role": self.role, "needs_runs": self.needs_runs}
        if self.kind == "categorical":
            d["categories"] = list(self.categories)
        else:
            d["range"] = [self.lo, self.hi]
        d["plausible"] = self.plausible.describe()
        return d


class ContactCause(Cause):
    """A cause that is one field of the Scenario's ContactModel (``contact_field``); its
    baseline is the model's effective value (``baseline_property``, e.g. the stone-surface
    value that falls back to the stone-stone one)."""

    contact_field: ClassVar[str]
    baseline_property: ClassVar[str]

    @property
    def features_column(self) -> str:
        # the features table holds a run's contact inputs under the ContactModel's names
        return self.contact_field

    def baseline(self, scenario, sensors):
        return float(getattr(scenario.contact_model, self.baseline_property))

    def apply_run(self, scenario, value):
        c = replace(scenario.contact_model, **{self.contact_field: float(self.check(value))})
        return scenario.replace(contact=c)

    def model_entry(self, value):
        return "contact", contact_changes(self.name, value)


def _linspace(a: float, b: float, n: int) -> list[float]:
    return [a] if n == 1 else [a + (b - a) * i / (n - 1) for i in range(n)]


REGISTRY: dict[str, Cause] = {}


def register(cls):
    """Class decorator: add one instance of ``cls`` to the registry under ``cls.name``."""
    if cls.name in REGISTRY:
        raise FlumeInputError("cause", cls.name, "a name not registered yet")
    if not isinstance(getattr(cls, "plausible", None), Plausible):
        # every cause says what it may physically be, with a source (issue 25)
        raise FlumeInputError(f"cause {cls.name}: plausible", getattr(cls, "plausible", None),
                              "a diagnosis.plausible.Plausible range with its sources")
    REGISTRY[cls.name] = cls()
    return cls


_MODULES = ("shape", "rolling_friction", "friction", "restitution", "bed", "runout_friction",
            "runout_restitution", "wall_pad_stiffness", "wall_pad_restitution",
            "recalibrated_choice", "stiffness_mapping", "sensor_window", "sensor_scan_rate",
            "sensor_response_time", "sensor_capacity", "surfaces")
for _m in _MODULES:
    importlib.import_module(f"{__name__}.{_m}")


def contact_changes(name: str, value) -> dict:
    """The ContactModel fields the run cause ``name`` sets at ``value`` (what a model file
    holds for it); {} for a cause that is not one contact value."""
    cause = REGISTRY.get(name)
    if not isinstance(cause, ContactCause):
        return {}
    base = Scenario().contact_model
    changed = cause.apply_run(Scenario(), value).contact_model
    return {f.name: getattr(changed, f.name) for f in fields(changed)
            if getattr(changed, f.name) != getattr(base, f.name)}


def model_entry(name: str, value) -> tuple[str, dict]:
    """(model-file section, {key: value}) of the cause ``name`` at ``value``
    (``Cause.model_entry``; what ``flume adopt`` writes)."""
    return get_cause(name).model_entry(value)


def features_columns() -> dict[str, str]:
    """{features column: the registered run cause that varies it}."""
    return {c.features_column: n for n, c in REGISTRY.items() if c.features_column}


def get_cause(name: str) -> Cause:
    """The registered cause ``name``; an unknown name lists the known ones."""
    if name not in REGISTRY:
        raise FlumeInputError("cause", name, f"one of {', '.join(REGISTRY)}")
    return REGISTRY[name]


def cause_names() -> list[str]:
    return list(REGISTRY)
