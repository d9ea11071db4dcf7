"""A Scenario is everything a flume run depends on: frozen, validated, SI.

Studies are lists of Scenarios (``dataclasses.replace`` changes one field); the run
directory is named by the hash of ``Scenario.to_params()``.  The sensor model is not part
of it: it is post-processing and can be re-done on a finished run.

The contact: ``contact=ContactModel(...)`` is used as given (``ContactModel()``: Table 6);
``contact=None`` (the default) means *the calibration of the scenario's shape*, chosen in one
place, :func:`default_contact` (inputs/calibrated.toml, written by ``flume calibrate``; an
error where it is absent).  Constructing a Scenario reads no file: the default is resolved
when the contact is asked for (``Scenario.contact_model``, ``to_params``), so a changed shape
takes its own calibration and nothing is swapped behind the caller's back.
"""

from __future__ import annotations

import dataclasses
import numbers
from dataclasses import dataclass, field
from pathlib import Path

from .calfile import require
from . import calibrated as _calibrated
from .calibrated import SHAPES, calibrated_contact, read_calibrated
from .constants import MAX_FORCE_RATE_HZ, MAX_RUN_S, MAX_SEED, MAX_SPHERES_PER_CLUMP
from .contact import ContactModel
from .errors import check_choice, check_int, check_positive, check_range, FlumeInputError
from .geometry import Flume
from .calibrated import DEFAULT_STONE_SHAPE, resolve_stone_shape, stone_shape_file
from .rocks.shapes import StoneShape, shape_dict
from .rocks.spec import CLUSTERS, ClusterSpec, cluster_spec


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
        check_range("check_interval_s", self.check_interval_s, 0.0, 60.0, lo_open=True, unit="s")
        check_range("max_time_s", self.max_time_s, 0.0, MAX_RUN_S, lo_open=True, unit="s")
        if self.max_time_s < self.check_interval_s:
            # a run shorter than one rest check ends before anything is checked: the limit
            # is named as the value the user set, not as the interval they never touched
            raise FlumeInputError("max_time_s", self.max_time_s,
                                  f"a number in [{self.check_interval_s:g}, {MAX_RUN_S:g}] s (at least one "
                                  f"rest check: check_interval_s = {self.check_interval_s:g} s)")
        check_range("min_time_s", self.min_time_s, 0.0, self.max_time_s, unit="s")
        check_positive("quench_time_s", self.quench_time_s, "s")
        check_positive("rest_speed_m_s", self.rest_speed_m_s, "m/s")
        check_range("force_rate_hz", self.force_rate_hz, 10000.0, MAX_FORCE_RATE_HZ, unit="Hz")
        for name in ("contacts_fast_hz", "contacts_slow_hz", "body_rate_hz", "particle_rate_hz",
                     "thermo_rate_hz", "timeout_s"):
            check_positive(name, getattr(self, name))
        if self.contacts_slow_hz > self.contacts_fast_hz:
            raise FlumeInputError("contacts_slow_hz", self.contacts_slow_hz,
                                  f"<= contacts_fast_hz ({self.contacts_fast_hz})")


# The densest a cluster can be placed in the release box: LIGGGHTS' insert/pack puts the
# stones in one at a time at random positions where they overlap nothing (random sequential
# addition), which jams at a solid fraction of 0.383 for equal spheres (Torquato, Uche &
# Stillinger 2006, Phys. Rev. E 74:061308; clumps, checked by their bounding spheres, and
# wide gradations jam no denser in practice).  A box holding less than solid / 0.383 cannot
# take the cluster: LIGGGHTS would fail after the run started (issue 29: 8 kg in 5 x 5 cm).
INSERTION_PACKING_FRACTION = 0.383


def check_release_box(flume: Flume, cluster, n_stones: int | None = None) -> None:
    """FlumeInputError naming the box's length if the cluster cannot be inserted in it."""
    spec = cluster_spec(cluster)
    share = 1.0 if n_stones is None else n_stones / spec.n_stones
    solid = spec.mass_kg / spec.density_kg_m3 * share
    box = flume.box_length_m * flume.box_height_m * flume.width_m
    need = solid / INSERTION_PACKING_FRACTION
    if box < need:
        raise FlumeInputError(
            "box_length_m", flume.box_length_m,
            f"a release box that holds the cluster: {spec.mass_kg * share:.3g} kg of stones "
            f"({solid:.3g} m^3 solid) need at least {need:.3g} m^3 at the insertion's densest "
            f"packing ({INSERTION_PACKING_FRACTION}, random sequential addition); this box is "
            f"{flume.box_length_m:g} x {flume.box_height_m:g} x {flume.width_m:g} m = "
            f"{box:.3g} m^3 (make it longer or higher)")


def _integer(name: str, value, lo: int, hi: int) -> int:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise FlumeInputError(name, value, f"an integer in [{lo}, {hi}]")
    return check_int(name, value, lo, hi)


def stone_shape_calibration(stone_shape) -> Path | None:
    """The calibration file of a preset stone shape's clumps (None: inputs/calibrated.toml,
    the rounded-v1 clumps' and the spheres' file): ``calibrated.stone_shape_file``."""
    return stone_shape_file(stone_shape)


def default_contact(shape: str, path=None, stone_shape=None) -> ContactModel:
    """The default contact of a flume run of ``shape``: the shape's drop- and heap-test
    calibration in the calibration file (``path``; None: the clumps' stone shape's file,
    :func:`stone_shape_calibration` - inputs/calibrated.toml for spheres and the rounded-v1
    clumps (the default), inputs/calibrated-faceted-v1.toml for the faceted-v1 clumps).

    The only place a Scenario's default contact is chosen.  A file without that shape's
    ``[shape.drop]`` and ``[shape.heap]`` is an error (FlumeInputError naming the file), never
    a silent Table 6: Table 6 is chosen with ``contact=ContactModel()``."""
    check_choice("shape", shape, SHAPES)
    if path is None and shape == "clumps":
        path = stone_shape_calibration(DEFAULT_STONE_SHAPE if stone_shape is None else stone_shape)
    require(read_calibrated(path), shape, _calibrated.CALIBRATED_PATH if path is None else path)
    return calibrated_contact(shape, path)


@dataclass(frozen=True)
class Scenario:
    flume: Flume = field(default_factory=Flume)
    cluster: str = "C1"                  # Table 1: C1 (53 stones, 8 kg) or C2 (99, 13 kg)
    shape: str = "clumps"                # clumps (multisphere) or spheres
    seed: int = 1                        # stones' sizes, shapes, packing and orientations
    # spheres a clump template (at most); None: the calibrated resolution of the clumps' stone
    # shape (its calibration file's [model]: 12 for rounded-v1, 24 for faceted-v1), 12 for
    # spheres (as every run before issue 26 holds it): ``clump_spheres``
    spheres_per_clump: int | None = None
    # the clumps' generated shapes and packing: a rocks.shapes.StoneShape, a table of its
    # fields or a preset name (calibrated.STONE_SHAPE_FILES; default "rounded-v1", the stones
    # of results/campaign; "faceted-v1" is the shape of the heap calibration, read from its
    # file when asked for: stone_shape_spec).  Spheres ignore it; it is not in the run key of
    # spheres nor of the rounded-v1 clumps (to_params)
    stone_shape: StoneShape | str = DEFAULT_STONE_SHAPE
    n_stones: int | None = None          # a reduced cluster (tests): the first n of the gradation
    # None: default_contact(shape), the drop/heap calibration in inputs/calibrated.toml,
    # resolved when asked for (contact_model, to_params), so to_params() holds its values
    contact: ContactModel | None = None
    control: RunControl = field(default_factory=RunControl)

    def __post_init__(self):
        if not isinstance(self.cluster, ClusterSpec):   # a custom cluster (scenario files)
            check_choice("cluster", self.cluster, tuple(CLUSTERS))
        check_choice("shape", self.shape, SHAPES)
        if self.contact is not None and not isinstance(self.contact, ContactModel):
            raise FlumeInputError("contact", type(self.contact).__name__, "a ContactModel or None")
        # integers only: seed=2.0 would hash to a run of its own, the same as seed=2's
        _integer("seed", self.seed, 0, MAX_SEED)
        if self.spheres_per_clump is not None:
            _integer("spheres_per_clump", self.spheres_per_clump, 1, MAX_SPHERES_PER_CLUMP)
        if isinstance(self.stone_shape, dict):
            object.__setattr__(self, "stone_shape", resolve_stone_shape(self.stone_shape))
        elif not isinstance(self.stone_shape, (str, StoneShape)):
            raise FlumeInputError("stone_shape", self.stone_shape,
                                  "a StoneShape, a table of its fields or a preset name")
        elif isinstance(self.stone_shape, str):
            check_choice("stone_shape", self.stone_shape, tuple(_calibrated.STONE_SHAPE_FILES))
        if self.n_stones is not None:
            _integer("n_stones", self.n_stones, 1, cluster_spec(self.cluster).n_stones)
        if not isinstance(self.flume, Flume):
            raise FlumeInputError("flume", type(self.flume).__name__, "a geometry.Flume")
        check_release_box(self.flume, self.cluster, self.n_stones)

    @property
    def clump_spheres(self) -> int:
        """``spheres_per_clump``, or the calibrated resolution of the stone shape (None)."""
        if self.spheres_per_clump is not None:
            return int(self.spheres_per_clump)
        if self.shape == "spheres":
            return 12
        try:
            return int(_calibrated.calibration_model(
                stone_shape_file(self.stone_shape))["spheres_per_clump"])
        except FlumeInputError:
            raise FlumeInputError("spheres_per_clump", None,
                                  "a number for a stone shape of its own (no calibration "
                                  "names its resolution)") from None

    @property
    def stone_shape_spec(self) -> StoneShape:
        """The StoneShape of ``stone_shape`` (a preset resolved from its calibration file)."""
        return resolve_stone_shape(self.stone_shape)

    @property
    def contact_model(self) -> ContactModel:
        """The contact this scenario runs with: ``contact``, or ``default_contact(shape)``."""
        return (self.contact if self.contact is not None
                else default_contact(self.shape, stone_shape=self.stone_shape))

    def replace(self, **changes) -> "Scenario":
        """A changed copy.  A default contact (None) follows a change of shape; so does a
        contact that *is* the old shape's default (``default_contact``, e.g. written out by a
        scenario file); any other contact given stays as it is."""
        if (("shape" in changes or "stone_shape" in changes) and "contact" not in changes
                and self.contact is not None
                and self.contact.source.startswith(_calibrated.SOURCE_PREFIX.removesuffix(".toml"))
                and self._contact_is_default()):
            changes["contact"] = None
        return dataclasses.replace(self, **changes)

    def _contact_is_default(self) -> bool:
        try:
            return self.contact == dataclasses.replace(self, contact=None).contact_model
        except FlumeInputError:          # a shape of its own: it has no default contact
            return False

    def to_params(self) -> dict:
        """Plain, JSON-able parameters: what the run directory's hash is made of (the contact
        resolved, so a run's key holds the values it ran with)."""
        params = dataclasses.asdict(self)
        params["contact"] = dataclasses.asdict(self.contact_model)
        params["spheres_per_clump"] = self.clump_spheres
        # a sphere has no shape, and the rounded-v1 clumps are the runs made before the
        # option existed: neither key holds it, so their runs keep their key parameters
        if self.shape == "spheres" or self.stone_shape_spec == StoneShape.rounded_v1():
            del params["stone_shape"]
        else:
            params["stone_shape"] = shape_dict(self.stone_shape_spec)
        return params

    @property
    def label(self) -> str:
        f = self.flume
        return (f"{self.cluster} {self.shape} {f.slope_angle_deg:g} deg x={f.wall_offset_m:.2f} m "
                f"seed {self.seed}")
