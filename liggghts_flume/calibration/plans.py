"""What the calibration sweeps run: the drop-test and heap-test plans and their targets
(Tables 4-6 of the paper)."""

from __future__ import annotations

from dataclasses import dataclass

from ..calibrated import SHAPES
from ..constants import MAX_DAMPING_RATIO, MAX_SPHERES_PER_CLUMP
from ..contact import ContactModel
from ..errors import FlumeInputError, check_choice, check_int, check_range
from ..experiments.drop import DropTest

TARGET_COR = 0.30             # Table 4 (printed mean; SD 0.01)
TARGET_COR_SD = 0.01
TARGET_REPOSE_DEG = 26.2      # Table 5 (SD 0.46)
TARGET_REPOSE_SD_DEG = 0.46
PAPER_DAMPING_RATIO = 0.28    # Table 6 / "Damping Ratio and Coefficient of Restitution"
PAPER_FRICTION = 0.38         # Table 6 / "Coefficient of Friction"


@dataclass(frozen=True)
class DropPlan:
    """What ``calibrate_drop`` runs (defaults: the full calibration, about 4 min on 2 cores).

    8 damping ratios (0 to 0.685: LIGGGHTS needs an input COR > 0.05, i.e. beta < 0.690)
    x 2 modes x 2 shapes = 32 runs, each an ensemble of
    ``n_orientations`` x 12 templates = 120 drops (12 sphere sizes or 12 clump templates);
    then verification runs at the interpolated input (no-tension mode, both shapes) until the
    simulated COR is within ``tolerance`` of 0.30.
    """

    damping_ratios: tuple[float, ...] = (0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, MAX_DAMPING_RATIO)
    shapes: tuple[str, ...] = SHAPES
    modes: tuple[bool, ...] = (True, False)    # no_tension: limitForce on (M_d 3) / off (M_d 0)
    n_orientations: int = 10
    target_cor: float = TARGET_COR
    tolerance: float = 0.005
    max_refinements: int = 3
    spheres_per_clump: int = 12            # the clump resolution calibrated
    # the clumps' stone shape (a StoneShape or a preset; None: the file's [model] stone_shape,
    # i.e. rounded-v1 for inputs/calibrated.toml)
    stone_shape: object = None

    def __post_init__(self):
        check_int("spheres_per_clump", self.spheres_per_clump, 1, MAX_SPHERES_PER_CLUMP)
        if not self.damping_ratios:
            raise FlumeInputError("damping_ratios", self.damping_ratios, "at least one value")
        for s in self.shapes:
            check_choice("shapes", s, SHAPES)
        check_int("n_orientations", self.n_orientations, 1, 1000)
        check_int("max_refinements", self.max_refinements, 0, 10)

    @classmethod
    def quick(cls) -> "DropPlan":
        """A smoke test of the whole chain (about a minute): coarse, 2 orientations."""
        return cls(damping_ratios=(0.0, 0.3, 0.5, MAX_DAMPING_RATIO), n_orientations=2,
                   tolerance=0.03, max_refinements=1)

    def tests(self, base_contacts: dict | None = None):
        """The sweep's runs; ``base_contacts`` (shape -> ContactModel) give all but the damping
        (default Table 6)."""

        base_contacts = base_contacts or {}
        return [DropTest(shape=s, damping_ratio=b, no_tension=m, n_orientations=self.n_orientations,
                         base_contact=base_contacts.get(s, ContactModel()),
                         spheres_per_clump=self.spheres_per_clump,
                         stone_shape=self.stone_shape if s == "clumps" else None)
                for s in self.shapes for m in self.modes for b in self.damping_ratios]


@dataclass(frozen=True)
class HeapPlan:
    """What ``calibrate_heap`` runs (defaults: 10-15 min on 2 cores).

    For each shape, in one parallel batch: a friction sweep without rolling friction
    (``frictions`` x ``seeds`` heaps; spheres ``sphere_seeds``: without rolling resistance they
    do not stand as a heap) and a rolling-friction sweep at the paper's friction
    (``rolling_frictions`` x ``seeds`` at ``rolling_at_friction``).  The friction is calibrated
    if its sweep brackets 26.2 deg, else the rolling friction at 0.38; then ``verify_seeds``
    heaps at the interpolated value, refined (secant step) if their mean misses the target by
    more than ``tolerance_deg``.  Heaps use ``timestep_safety`` (10 steps per shortest contact,
    3x the flume's time step: a heap forms slowly and its angle does not change with it).
    """

    frictions: tuple[float, ...] = (0.2, 0.38, 0.6, 1.0, 1.5)
    seeds: tuple[int, ...] = (1, 2, 3)
    sphere_seeds: tuple[int, ...] = (1,)
    rolling_frictions: tuple[float, ...] = (0.1, 0.3, 0.6, 1.0)
    rolling_at_friction: float = PAPER_FRICTION
    verify_seeds: tuple[int, ...] = tuple(range(11, 27))       # 16 heaps: SD 3-4 deg a heap
    shapes: tuple[str, ...] = SHAPES
    n_stones: int | None = None               # None: the whole C1 cluster (53 stones)
    timestep_safety: float | None = 10.0      # None: the flume's (ContactModel default, 30)
    target_deg: float = TARGET_REPOSE_DEG
    tolerance_deg: float = 1.0
    max_refinements: int = 3
    spheres_per_clump: int = 12               # the clump resolution calibrated

    def __post_init__(self):
        check_int("spheres_per_clump", self.spheres_per_clump, 1, MAX_SPHERES_PER_CLUMP)
        if not self.frictions or not self.seeds or not self.verify_seeds:
            raise FlumeInputError("frictions/seeds", (self.frictions, self.seeds),
                                  "at least one friction and one seed")
        for mu in self.frictions:
            check_range("frictions", mu, 0.0, 10.0, lo_open=True)
        for r in self.rolling_frictions:
            check_range("rolling_frictions", r, 0.0, 1.0)
        for s in self.shapes:
            check_choice("shapes", s, SHAPES)
        check_int("max_refinements", self.max_refinements, 0, 10)

    @classmethod
    def quick(cls) -> "HeapPlan":
        """A smoke test of the whole chain (a few minutes): two values a sweep, one heap each."""
        return cls(frictions=(0.2, 0.8), seeds=(1,), sphere_seeds=(1,),
                   rolling_frictions=(0.1, 1.0), verify_seeds=(11,), tolerance_deg=10.0,
                   max_refinements=0)



# what the shape calibration may sweep: (increasing angle with the value?, its bounds, its
# rounding); "vertices" is swept in log, "irregularity" linearly
SHAPE_PARAMETERS = {"vertices": (False, (8, 400), 0), "irregularity": (True, (0.0, 0.4), 3)}


@dataclass(frozen=True)
class ShapeHeapPlan:
    """What ``calibrate_shape_heap`` runs (issue 26): the faceted stones' shape parameter
    (``parameter``: "irregularity", the amplitude of the bumps and hollows, default; or
    "vertices", the angularity) that makes the heap stand at 26.2 deg at the paper's friction
    with ``rolling_friction`` (0: none), the other shape parameters those of ``base_shape``; if
    no swept value reaches it, the rolling friction at the best one, up to
    ``max_rolling_friction`` (the issue's bound 0.1), and the shortfall of shape alone is
    recorded.

    ``values`` x ``seeds`` heaps sweep the parameter (one batch); ``verify_seeds`` heaps check
    the interpolated value (rounded: vertices are whole, irregularity to 0.001), refined by
    secant steps while the mean misses the target by more than ``tolerance_deg``.
    """

    parameter: str = "irregularity"
    values: tuple = (0.0, 0.2, 0.35)
    seeds: tuple[int, ...] = (11, 12, 13, 14)
    base_shape: object = None                 # StoneShape: all but the parameter (None: below)
    friction: float = PAPER_FRICTION
    rolling_friction: float = 0.0
    max_rolling_friction: float = 0.1
    rolling_frictions: tuple[float, ...] = (0.05, 0.1)
    rolling_seeds: tuple[int, ...] = (11, 12, 13, 14)           # the rolling sweep's heaps
    verify_seeds: tuple[int, ...] = tuple(range(11, 27))       # 16 heaps
    n_stones: int | None = None
    timestep_safety: float | None = 10.0
    target_deg: float = TARGET_REPOSE_DEG
    tolerance_deg: float = 1.0
    max_refinements: int = 2
    spheres_per_clump: int = 24

    def __post_init__(self):
        from ..rocks.shapes import StoneShape

        check_int("spheres_per_clump", self.spheres_per_clump, 1, MAX_SPHERES_PER_CLUMP)
        check_choice("parameter", self.parameter, tuple(SHAPE_PARAMETERS))
        if not self.values or not self.seeds or not self.verify_seeds:
            raise FlumeInputError("values/seeds", (self.values, self.seeds),
                                  "at least one value and one seed")
        _, (lo, hi), _ = SHAPE_PARAMETERS[self.parameter]
        for v in self.values:
            if self.parameter == "vertices":
                check_int("vertices", v, lo, hi)
            else:
                check_range(self.parameter, v, lo, hi)
        check_range("friction", self.friction, 0.0, 10.0, lo_open=True)
        check_range("max_rolling_friction", self.max_rolling_friction, 0.0, 1.0)
        check_range("rolling_friction", self.rolling_friction, 0.0, self.max_rolling_friction)
        for r in self.rolling_frictions:
            check_range("rolling_frictions", r, 0.0, self.max_rolling_friction)
        check_int("max_refinements", self.max_refinements, 0, 10)
        if self.base_shape is None:
            # the angular faceted stones of the first sweep (issue 26 note): 10 hull points
            object.__setattr__(self, "base_shape", StoneShape(vertices=10))
        elif not isinstance(self.base_shape, StoneShape) or self.base_shape.style != "faceted":
            raise FlumeInputError("base_shape", self.base_shape, "a faceted StoneShape")

    @classmethod
    def quick(cls) -> "ShapeHeapPlan":
        """A smoke test of the chain: two values, one heap each, one check heap."""
        return cls(values=(0.0, 0.35), seeds=(1,), rolling_frictions=(0.1,), verify_seeds=(11,),
                   tolerance_deg=10.0, max_refinements=0)
