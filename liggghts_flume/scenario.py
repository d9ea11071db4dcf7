"""A Scenario is everything a flume run depends on: frozen, validated, SI.

Studies are lists of Scenarios (``dataclasses.replace`` changes one field); the run
directory is named by the hash of ``Scenario.to_params()``.  The sensor model is not part
of it: it is post-processing and can be re-done on a finished run.

The contact model defaults to the calibration of the scenario's shape
(``ContactModel.calibrated(shape)``: inputs/calibrated.toml, written by ``flume calibrate``;
an error where it is absent); ``contact=...`` overrides it (``ContactModel()``: Table 6).
"""

from __future__ import annotations

import dataclasses
import numbers
from dataclasses import dataclass, field

from .calibration import SOURCE_PREFIX as CALIBRATED_SOURCE
from .contact import ContactModel
from .errors import check_choice, check_int, check_positive, check_range, FlumeInputError
from .geometry import Flume

SHAPES = ("clumps", "spheres")


@dataclass(frozen=True)
class RunControl:
    """Time control and output rates of a flume run (s, Hz)."""

    settle_time_s: float = 1.0        # longest settling in the closed box (stops once at rest)
    settle_tau_s: float = 0.05        # time constant of the temporary drag while settling
    max_time_s: float = 4.0           # end time after the door opens, if not at rest before
    min_time_s: float = 1.0           # never stop earlier than this after release
    rest_speed_m_s: float = 0.05      # "at rest": every stone slower than this
    quench_time_s: float = 0.3        # damped phase after the end: the deposit at rest
    check_interval_s: float = 0.05    # how often rest is checked
    force_rate_hz: float = 20000.0    # part-force series (box-car averages), >= 10 kHz
    contacts_fast_hz: float = 2000.0  # pad contact snapshots while a pad is loaded
    contacts_slow_hz: float = 100.0   # ... and while none is
    body_rate_hz: float = 200.0       # body kinematics (xcm, vcm, omega, quat)
    particle_rate_hz: float = 50.0    # sphere positions for renders
    thermo_rate_hz: float = 100.0     # progress
    timeout_s: float = 3600.0         # wall-clock limit of one LIGGGHTS run

    def __post_init__(self):
        check_range("settle_time_s", self.settle_time_s, 0.0, 10.0, lo_open=True, unit="s")
        check_positive("settle_tau_s", self.settle_tau_s, "s")
        check_range("max_time_s", self.max_time_s, 0.0, 60.0, lo_open=True, unit="s")
        check_range("min_time_s", self.min_time_s, 0.0, self.max_time_s, unit="s")
        check_positive("quench_time_s", self.quench_time_s, "s")
        check_positive("rest_speed_m_s", self.rest_speed_m_s, "m/s")
        check_range("check_interval_s", self.check_interval_s, 0.0, self.max_time_s, lo_open=True,
                    unit="s")
        check_range("force_rate_hz", self.force_rate_hz, 10000.0, 1e6, unit="Hz")
        for name in ("contacts_fast_hz", "contacts_slow_hz", "body_rate_hz", "particle_rate_hz",
                     "thermo_rate_hz", "timeout_s"):
            check_positive(name, getattr(self, name))
        if self.contacts_slow_hz > self.contacts_fast_hz:
            raise FlumeInputError("contacts_slow_hz", self.contacts_slow_hz,
                                  f"<= contacts_fast_hz ({self.contacts_fast_hz})")


def _default_of_another_shape(contact: ContactModel, shape: str) -> bool:
    """True if ``contact`` is the calibrated default of the other shape, not of ``shape``:
    then it came with ``dataclasses.replace(scenario, shape=...)`` and is re-resolved (to give
    a shape another shape's calibration on purpose, pass a copy with its own ``source``)."""
    if not contact.source.startswith(CALIBRATED_SOURCE):
        return False
    return any(contact == ContactModel.calibrated(other) for other in SHAPES if other != shape) \
        and contact != ContactModel.calibrated(shape)


def _integer(name: str, value, lo: int, hi: int) -> int:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise FlumeInputError(name, value, f"an integer in [{lo}, {hi}]")
    return check_int(name, value, lo, hi)


def _calibrated_for_flume(shape: str) -> ContactModel:
    """The default contact of a flume run: the shape's drop and heap calibration.  Its
    absence is an error, not a silent Table 6 (which is chosen with contact=ContactModel())."""
    from . import calibration
    from .calfile import require

    require(calibration.read_calibrated(), shape, calibration.CALIBRATED_PATH)
    return ContactModel.calibrated(shape)


@dataclass(frozen=True)
class Scenario:
    flume: Flume = field(default_factory=Flume)
    cluster: str = "C1"                  # Table 1: C1 (53 stones, 8 kg) or C2 (99, 13 kg)
    shape: str = "clumps"                # clumps (multisphere) or spheres
    seed: int = 1                        # stones' sizes, shapes, packing and orientations
    spheres_per_clump: int = 12          # target spheres per clump template
    n_stones: int | None = None          # a reduced cluster (tests): the first n of the gradation
    # None: ContactModel.calibrated(shape), the drop/heap calibration in inputs/calibrated.toml
    # (Table 6 where absent); the resolved model is stored, so to_params() holds its values
    contact: ContactModel | None = None
    control: RunControl = field(default_factory=RunControl)

    def __post_init__(self):
        from .rocks.spec import CLUSTERS, cluster_spec

        from .rocks.spec import ClusterSpec

        if not isinstance(self.cluster, ClusterSpec):   # a custom cluster (scenario files)
            check_choice("cluster", self.cluster, tuple(CLUSTERS))
        check_choice("shape", self.shape, SHAPES)
        if self.contact is not None and not isinstance(self.contact, ContactModel):
            raise FlumeInputError("contact", type(self.contact).__name__, "a ContactModel or None")
        if self.contact is None or _default_of_another_shape(self.contact, self.shape):
            object.__setattr__(self, "contact", _calibrated_for_flume(self.shape))
        # integers only: seed=2.0 would hash to a run of its own, the same as seed=2's
        _integer("seed", self.seed, 0, 2**31 - 1)
        _integer("spheres_per_clump", self.spheres_per_clump, 1, 200)
        if self.n_stones is not None:
            _integer("n_stones", self.n_stones, 1, cluster_spec(self.cluster).n_stones)
        if not isinstance(self.flume, Flume):
            raise FlumeInputError("flume", type(self.flume).__name__, "a geometry.Flume")

    def replace(self, **changes) -> "Scenario":
        """A changed copy.  A default (calibrated) contact follows a change of shape."""
        if ("shape" in changes and "contact" not in changes
                and self.contact.source.startswith(CALIBRATED_SOURCE)   # not Table 6 chosen
                and self.contact == ContactModel.calibrated(self.shape)):
            changes["contact"] = None
        return dataclasses.replace(self, **changes)

    def to_params(self) -> dict:
        """Plain, JSON-able parameters: what the run directory's hash is made of."""
        return dataclasses.asdict(self)

    @property
    def label(self) -> str:
        f = self.flume
        return (f"{self.cluster} {self.shape} {f.slope_angle_deg:g} deg x={f.wall_offset_m:.2f} m "
                f"seed {self.seed}")
