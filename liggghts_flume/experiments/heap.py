"""The heap test (Table 5): the stones in a square hopper, two adjacent walls removed.

Laboratory (Table 5, "Coefficient of Friction"): a hopper 0.17 m wide and 0.6 m high holding
the rock cluster, two adjacent walls removed at once, the stones spread into a heap; 30 tests,
angle of repose 26.2 +- 0.46 deg.  The paper simulated it with four walls forming a column and
deleted two adjacent ones (Fig. 11).

The simulation (``heap.in.j2``):

* the hopper ``[0, W] x [0, W]``, ``W`` = 0.17 m, 0.6 m high: four wall meshes, one per wall;
  the walls at x = 0 and y = 0 stay, the walls at x = W and y = W are *removed* by moving them
  straight out (+x, +y) at ``wall_speed_m_s`` for ``wall_move_time_s`` and then stopping them
  (LIGGGHTS allows one ``fix wall/gran`` for all meshes and cannot unfix a mesh after a run,
  LIGGGHTS-NOTES; 5 m/s is far faster than a stone can follow, so nothing is dragged);
* the base plate (type 2, the flume's surface material) reaches ``plate_reach_m`` beyond the
  hopper in the open directions and ``plate_back_m`` behind it, with a low rim
  (``rim_height_m``) so that a sphere rolling away stays in the model;
* the cluster (C1: 53 stones, 8 kg, the flume's 12 templates; ``n_stones`` reduces it for
  tests, ``copies`` multiplies the template counts) is inserted in the hopper, falls for
  ``fill_time_s``, settles with a temporary drag (as the flume's release box does), then the
  walls move and the run continues until every stone within ``zone_radius_m`` of the hopper is
  slower than ``rest_speed_m_s`` (or ``max_time_s``; ``creep_m`` in the manifest says how far
  the heap still moved in its last 0.5 s: a rocking clump keeps the speed up, not the shape);
* the angle of repose is measured on the final spheres by ``postproc.repose.repose_angle``
  about the inner corner of the two remaining walls (the heap's axis), over the open quadrant
  (0-90 deg): the line from the top of the heap to its toe on the ring envelope of the
  ray-cast surface.

Contact: ``friction`` (stone-stone and stone-surface, as the paper's single value) and
``rolling_friction`` are the swept values; everything else comes from ``base_contact``, by
default the drop-test calibration of the shape (``calibrated_contact(shape, parts=("drop",))``).
The stone templates are the flume's (``cluster_seed`` 1); ``seed`` varies only the fill
(insertion positions and orientations), so an ensemble of heaps is of the same stones.
"""

from __future__ import annotations

import dataclasses
import json
import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from postproc.readers import read_dump_custom
from postproc.repose import repose_angle

from ..calibrated import calibrated_contact
from ..constants import SHAPES
from ..contact import ContactModel
from ..deck import contact_context, fmt, render, templates_digest
from ..errors import (FlumeInputError, NotMeasurable, SolverFailed, StonesLost, check_choice, check_int,
                      check_positive, check_range)
from ..runner import Profile, execute
from ..runstore import RunRecord, RunStore
from ..calibrated import DEFAULT_STONE_SHAPE, resolve_stone_shape
from ..rocks.shapes import StoneShape
from ..scenario import Scenario, stone_shape_calibration
from .flume import settle_gamma, stones_for
from .template import run_experiment
from .drop import (X, Y, Z, bounding_radius, flume_timestep, rect, shape_params, write_mesh,
                   write_templates)

TABLE_5 = {"repose_deg": 26.2, "repose_sd_deg": 0.46, "n_tests": 30,
           "source": "Meguid et al. (2017), Table 5 (30 heap tests)"}
FILES = {"final_particles": "final_particles.txt", "particles": "particles.txt",
         "repose": "repose.json"}


@dataclass(frozen=True)
class HeapTest:
    """One heap-test run."""

    shape: str = "clumps"
    friction: float = 0.38                # stone-stone and stone-surface (swept)
    rolling_friction: float = 0.0         # epsd2 coefficient (swept for spheres, optional)
    cluster: str = "C1"
    n_stones: int | None = None           # a reduced cluster (tests)
    copies: int = 1                       # the cluster's templates with counts x copies
    seed: int = 1                         # the fill: insertion positions and orientations
    cluster_seed: int = 1                 # the templates: the flume's default (seed 1)
    spheres_per_clump: int = 12
    # the clumps' shapes (rocks/shapes.StoneShape or a preset; None: the default clumps',
    # calibrated.DEFAULT_STONE_SHAPE); not in the key of spheres or of rounded-v1 clumps
    # (to_params), so the tests made before it keep their key parameters
    stone_shape: StoneShape | str | None = None
    base_contact: ContactModel | None = None   # None: the shape's drop calibration
    hopper_width_m: float = 0.17          # paper, "Coefficient of Friction"
    hopper_height_m: float = 0.60
    plate_reach_m: float = 0.80           # plate beyond the hopper's inner corner, open sides
    plate_back_m: float = 0.40            # ... and behind the remaining walls
    rim_height_m: float = 0.10
    zone_radius_m: float = 0.6            # the heap's rest check covers stones this near
    particle_rate_hz: float = 10.0        # sphere positions while the heap forms
    wall_speed_m_s: float = 5.0
    wall_move_time_s: float = 0.24        # 1.2 m out, beyond the plate's rim
    fill_time_s: float = 0.6             # free fall into the hopper (0.35 s from its top)
    settle_time_s: float = 1.0            # longest drag phase (ends once at rest)
    settle_tau_s: float = 0.05
    max_time_s: float = 2.0               # after the release, if not at rest before (a rocking
    min_time_s: float = 1.0               # clump keeps vmax ~0.1 m/s: the heap's shape has
    rest_speed_m_s: float = 0.02          # settled by 1.5 s, see 'creep_m' in the manifest)
    check_interval_s: float = 0.05
    timeout_s: float = 3600.0

    def __post_init__(self):
        check_choice("shape", self.shape, SHAPES)
        check_range("friction", self.friction, 0.0, 10.0, lo_open=True)
        check_range("rolling_friction", self.rolling_friction, 0.0, 1.0)
        if self.n_stones is not None:
            check_int("n_stones", self.n_stones, 1, 10000)
        check_int("copies", self.copies, 1, 20)
        check_int("seed", self.seed, 0, 2**31 - 1)
        check_int("cluster_seed", self.cluster_seed, 0, 2**31 - 1)
        check_int("spheres_per_clump", self.spheres_per_clump, 1, 200)
        if self.shape == "clumps":        # a sphere has no shape: nothing to resolve
            object.__setattr__(self, "stone_shape", resolve_stone_shape(
                DEFAULT_STONE_SHAPE if self.stone_shape is None else self.stone_shape))
        if self.base_contact is None:
            # the drop-test damping only: the friction is what this test sets
            path = (stone_shape_calibration(self.stone_shape) if self.shape == "clumps"
                    else None)
            object.__setattr__(self, "base_contact",
                               calibrated_contact(self.shape, path, parts=("drop",)))
        elif not isinstance(self.base_contact, ContactModel):
            raise FlumeInputError("base_contact", type(self.base_contact).__name__,
                                  "a ContactModel or None")
        check_range("hopper_width_m", self.hopper_width_m, 0.05, 2.0, unit="m")
        check_range("hopper_height_m", self.hopper_height_m, 0.05, 5.0, unit="m")
        check_range("plate_reach_m", self.plate_reach_m, self.hopper_width_m, 20.0,
                    lo_open=True, unit="m")
        check_positive("plate_back_m", self.plate_back_m, "m")
        check_positive("rim_height_m", self.rim_height_m, "m")
        check_range("zone_radius_m", self.zone_radius_m, self.hopper_width_m, None, unit="m")
        check_positive("particle_rate_hz", self.particle_rate_hz, "Hz")
        check_positive("wall_speed_m_s", self.wall_speed_m_s, "m/s")
        check_positive("wall_move_time_s", self.wall_move_time_s, "s")
        if self.wall_speed_m_s * self.wall_move_time_s < self.plate_reach_m:
            raise FlumeInputError("wall_move_time_s", self.wall_move_time_s,
                                  f"long enough to move the walls beyond the plate "
                                  f"(>= {self.plate_reach_m / self.wall_speed_m_s:g} s)")
        check_positive("fill_time_s", self.fill_time_s, "s")
        check_positive("settle_time_s", self.settle_time_s, "s")
        check_positive("settle_tau_s", self.settle_tau_s, "s")
        check_range("max_time_s", self.max_time_s, 0.0, 60.0, lo_open=True, unit="s")
        check_range("min_time_s", self.min_time_s, self.wall_move_time_s, self.max_time_s,
                    unit="s")
        check_positive("rest_speed_m_s", self.rest_speed_m_s, "m/s")
        check_range("check_interval_s", self.check_interval_s, 0.0, self.max_time_s,
                    lo_open=True, unit="s")
        check_positive("timeout_s", self.timeout_s, "s")

    @property
    def contact(self) -> ContactModel:
        return dataclasses.replace(
            self.base_contact, friction=self.friction, wall_friction=None,
            rolling_friction=self.rolling_friction,
            source=f"heap test: friction {self.friction:g}, rolling {self.rolling_friction:g}; "
                   f"damping from {self.base_contact.source}")

    @property
    def label(self) -> str:
        n = self.n_stones if self.n_stones is not None else "all"
        roll = f" rolling={self.rolling_friction:g}" if self.rolling_friction else ""
        return f"heap {self.cluster} {self.shape} ({n} stones) mu={self.friction:g}{roll} seed {self.seed}"

    def replace(self, **changes) -> "HeapTest":
        return dataclasses.replace(self, **changes)

    def to_params(self) -> dict:
        return shape_params(self)


def _scenario_stones(test: HeapTest):
    """The cluster's templates as a flume run of the same cluster builds them."""

    scenario = Scenario(cluster=test.cluster, shape=test.shape, seed=test.cluster_seed,
                        spheres_per_clump=test.spheres_per_clump, n_stones=test.n_stones,
                        stone_shape=test.stone_shape if test.shape == "clumps" else "rounded-v1",
                        contact=test.contact)
    return stones_for(scenario)


def _steps(interval_s: float, dt: float) -> int:
    return max(1, int(round(interval_s / dt)))


def write_heap_inputs(test: HeapTest, run_dir: Path) -> dict:
    """Meshes, templates and the deck in ``run_dir``; return the run's facts."""
    run_dir = Path(run_dir)
    contact = test.contact
    cluster, templates = _scenario_stones(test)
    dt = flume_timestep(contact, templates)
    w, h = test.hopper_width_m, test.hopper_height_m
    reach, back, rim = test.plate_reach_m, test.plate_back_m, test.rim_height_m
    mdir = run_dir / "meshes"
    mdir.mkdir(parents=True, exist_ok=True)
    # more than one cluster is poured from above the hopper: its walls reach the top of the
    # fill region so that nothing bounces out (they are then taller than the heap's column)
    h = h * test.copies
    n_w = max(1, round(h / w))
    size = reach + back
    n_plate = max(1, round(size / 0.1))
    o = np.zeros(3)
    # Four meshes (each costs time every step): the two hopper walls that stay, the two that
    # are moved away (their own meshes), the base plate with its rim; all face the stones.
    parts = {
        "hopper": [rect(o, Y, w, Z, h, X, 1, n_w), rect(o, X, w, Z, h, Y, 1, n_w)],
        "wall_x1": [rect([w, 0, 0], Y, w, Z, h, -X, 1, n_w)],
        "wall_y1": [rect([0, w, 0], X, w, Z, h, -Y, 1, n_w)],
        "tray": [rect([-back, -back, 0], X, size, Y, size, Z, n_plate, n_plate),
                 rect([-back, -back, 0], Y, size, Z, rim, X, n_plate, 1),
                 rect([reach, -back, 0], Y, size, Z, rim, -X, n_plate, 1),
                 rect([-back, -back, 0], X, size, Z, rim, Y, n_plate, 1),
                 rect([-back, reach, 0], X, size, Z, rim, -Y, n_plate, 1)],
    }
    centres = {"wall_x1": [w, w / 2, h / 2], "wall_y1": [w / 2, w, h / 2]}
    meshes = []
    for name, rects in parts.items():
        path = write_mesh(mdir / f"{name}.stl", *rects)
        extra = ("reference_point " + " ".join(fmt(v) for v in centres[name])
                 if name in centres else "")
        meshes.append({"id": name, "file": f"meshes/{path.name}", "extra": extra})
    travel = test.wall_speed_m_s * test.wall_move_time_s
    moved = [{"id": "wall_x1", "velocity": ["v_vwall", "v_vzero", "v_vzero"]},
             {"id": "wall_y1", "velocity": ["v_vzero", "v_vwall", "v_vzero"]}]

    r_max = max(bounding_radius(t) for t in templates)
    if w < 2.2 * r_max + 0.004:
        raise FlumeInputError("hopper_width_m", w,
                              f"wider than the largest stone ({2.2 * r_max + 0.004:.3f} m)")
    # fill region: the whole hopper (all_in: whole stones)
    fill = [0.002, w - 0.002, 0.002, w - 0.002, 0.005, h]
    domain = [-back - 0.05, w + travel + 0.05, -back - 0.05, w + travel + 0.05, -0.05,
              fill[5] + r_max + 0.05]
    counts = [t.count * test.copies for t in templates]
    t_ctx = write_templates(templates, test.shape, test.seed, run_dir, counts=counts)
    min_radius = min(float(t.spheres[:, 3].min()) for t in templates)
    context = dict(
        title=test.label, domain=[fmt(v) for v in domain],
        skin_m=fmt(max(0.25 * min_radius, 0.002)),
        contact=contact_context(contact, dt), meshes=meshes,
        stones=dict(multisphere=test.shape == "clumps", density=fmt(contact.density_kg_m3),
                    templates=t_ctx),
        fill_region=[fmt(v) for v in fill],
        thermo_every=_steps(0.01, dt), fill_steps=_steps(test.fill_time_s, dt),
        settle=dict(gamma=fmt(settle_gamma(templates, test.settle_tau_s)),
                    tau_s=fmt(test.settle_tau_s),
                    chunk_steps=_steps(test.check_interval_s, dt),
                    max_chunks=int(math.ceil(test.settle_time_s / test.check_interval_s)),
                    min_time_s=fmt(test.fill_time_s + 0.1),
                    rest_speed_m_s=fmt(test.rest_speed_m_s)),
        moved=[mm["id"] for mm in moved], moved_walls=moved,
        wall_speed_m_s=fmt(test.wall_speed_m_s), wall_move_time_s=fmt(test.wall_move_time_s),
        chunk_steps=_steps(test.check_interval_s, dt),
        max_chunks=int(math.ceil(test.max_time_s / test.check_interval_s)),
        min_time_s=fmt(test.min_time_s), rest_speed_m_s=fmt(test.rest_speed_m_s),
        zone_radius_m=fmt(test.zone_radius_m), zone_top_m=fmt(domain[5]),
        particle_every=_steps(1.0 / test.particle_rate_hz, dt),
        files=FILES,
    )
    (run_dir / "in.liggghts").write_text(render("heap.in.j2", **context))
    (run_dir / "stones.csv").write_text(cluster.templates_table().to_csv(index=False))
    d_eq = np.array([t.d_eq_m for t, c in zip(templates, counts) for _ in range(c)])
    return {"timestep_s": dt, "n_stones_expected": int(sum(counts)),
            "n_spheres_expected": int(sum(c * t.n_spheres for t, c in zip(templates, counts))),
            "stone_mass_kg": float(sum(c * t.mass_kg for t, c in zip(templates, counts))),
            "median_d_eq_m": float(np.median(d_eq)), "wall_travel_m": travel,
            "contact_derived": contact.describe()}


_MARK = re.compile(r"^(HEAP_\w+) (.*)$", re.MULTILINE)


def check_heap_outputs(run_dir: Path, facts: dict, screen: str) -> dict:
    marks = {}
    for mm in _MARK.finditer(screen):
        marks.setdefault(mm.group(1), []).append(mm.group(2))
    for key in ("HEAP_INSERTED", "HEAP_SETTLED", "HEAP_END", "HEAP_FINAL", "HEAP_WALL"):
        if key not in marks:
            raise SolverFailed(f"LIGGGHTS output lacks its {key} line: the deck did not finish",
                               run_dir)
    inserted = int(re.search(r"atoms=(\d+)", marks["HEAP_INSERTED"][0]).group(1))
    final = int(re.search(r"atoms=(\d+)", marks["HEAP_FINAL"][0]).group(1))
    if inserted != facts["n_spheres_expected"]:
        raise StonesLost(f"inserted {inserted} of {facts['n_spheres_expected']} spheres: the "
                         "fill region is too small for this cluster", run_dir)
    if final != inserted:
        raise StonesLost(f"{inserted - final} spheres left the domain", run_dir)
    end = marks["HEAP_END"][0]
    t_end = float(re.search(r"t_s=([-\d.eE+]+)", end).group(1))
    v_end = float(re.search(r"vmax_m_s=([-\d.eE+]+)", end).group(1))
    settled = marks["HEAP_SETTLED"][0]
    walls = {}
    for line in marks["HEAP_WALL"]:
        name, ref = line.split(" reference_point=")
        walls[name] = [float(v) for v in ref.split()]
    return {"n_spheres_inserted": inserted, "n_spheres_final": final,
            "end_time_s": t_end, "end_vmax_m_s": v_end,
            "at_rest": bool(v_end < facts["rest_speed_m_s"]),
            "settle_vmax_m_s": float(re.search(r"vmax_m_s=([-\d.eE+]+)", settled).group(1)),
            "moved_wall_reference_points": walls}


def final_spheres(run_dir: Path) -> np.ndarray:
    """The heap's spheres (n, 4): x y z r."""
    df = read_dump_custom(Path(run_dir) / FILES["final_particles"])
    return df[["x", "y", "z", "radius"]].to_numpy()


def creep(run_dir: Path, window_s: float = 0.5, dt: float | None = None) -> float:
    """Largest sphere displacement (m) over the last ``window_s`` of the heap's formation
    (from the periodic particle dump): how far from final the measured heap still was."""
    p = read_dump_custom(Path(run_dir) / FILES["particles"])
    steps = np.sort(p["step"].unique())
    if len(steps) < 2:
        return math.nan
    dt = dt if dt is not None else json.loads((Path(run_dir) / "manifest.json").read_text())[
        "timestep_s"]
    last = steps[-1]
    first = steps[steps <= last - window_s / dt]
    first = first[-1] if len(first) else steps[0]
    a = p[p["step"] == first].set_index("id")[["x", "y", "z"]]
    b = p[p["step"] == last].set_index("id")[["x", "y", "z"]]
    return float(np.sqrt(((a - b.loc[a.index]) ** 2).sum(axis=1)).max())


def measure_heap(run_dir: Path, toe_height_m: float):
    """The angle of repose of a finished heap (``postproc.repose.repose_angle``)."""
    return repose_angle(final_spheres(run_dir), axis_xy=(0.0, 0.0), base_z=0.0,
                        sector_deg=(0.0, 90.0), toe_height_m=toe_height_m)


def run_heap(test: HeapTest, *, store: RunStore | None = None, profile: Profile | None = None,
             progress: bool = False) -> RunRecord:
    """The finished heap run of ``test`` (from the store, or run now); its manifest holds the
    measured ``repose`` (``ReposeFit.to_dict``), also in ``repose.json``."""
    return run_experiment(HEAP, test, store=store, profile=profile, progress=progress)


class HeapTemplate:
    """The heap test as an experiment template (experiments/template.py)."""

    kind = "heap"

    def key(self, test: HeapTest) -> dict:
        return {"experiment": "heap", "deck_templates": templates_digest("heap"),
                **test.to_params()}

    def write_inputs(self, test: HeapTest, directory: Path) -> dict:
        facts = write_heap_inputs(test, directory)
        facts["rest_speed_m_s"] = test.rest_speed_m_s
        return facts

    def execute(self, test: HeapTest, directory: Path, profile: Profile, progress: bool) -> str:
        total = test.fill_time_s + test.settle_time_s + test.max_time_s
        return execute(directory, "in.liggghts", profile=profile, timeout_s=test.timeout_s,
                       progress_total_s=total if progress else None,
                       time_columns={"v_t_fill": 0.0,
                                     "v_t_release": test.fill_time_s + test.settle_time_s},
                       description=test.label)

    def read_results(self, test: HeapTest, directory: Path, facts: dict, screen: str) -> dict:
        checked = check_heap_outputs(directory, facts, screen)
        checked["creep_m"] = creep(directory, dt=facts["timestep_s"])
        try:
            fit = measure_heap(directory, toe_height_m=facts["median_d_eq_m"])
            repose = fit.to_dict()
        except NotMeasurable as err:  # a heap too flat to have a flank: recorded, not hidden
            repose = {"angle_deg": float("nan"), "error": str(err)}
        (directory / FILES["repose"]).write_text(json.dumps(repose, indent=1))
        return {**facts, **checked, "repose": repose}


HEAP = HeapTemplate()
