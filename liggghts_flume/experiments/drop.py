"""The drop test (Table 4): one stone dropped onto a plate of the flume's surface material.

Laboratory (Table 4): 30 drops onto the ebonite sheet, mean rebound height 0.092 m, kinematic
COR ``sqrt(H_r / H_i)`` (Eq. 20) 0.30 +- 0.01.

Drop height.  The paper does not print it.  Each test's printed COR is ``sqrt(h_i / H)`` of its
printed rebound height rounded to 0.01 for every H in [0.971, 1.028] m; least squares over the 30
tests gives 0.9986 m, and 0.092 / 0.30^2 = 1.02 m (biased by the rounding of the mean COR).
We take **H = 1.0 m**: a round laboratory height inside that range.  For a linear contact the COR
does not depend on H anyway (LIGGGHTS' ``hooke`` stiffness uses the characteristic velocity,
not the impact speed).

The simulation (``drop.in.j2``).  ``n_orientations`` copies of every template of the cluster
(C1: its 12 clump templates, or its 12 sphere sizes) are dropped side by side on one plate,
``spacing_m`` apart so they never meet, each in a random orientation (its own insertion seed,
so every damping value of a sweep sees the same ensemble), with no spin.  To keep a run short
the stones start a few millimetres above the plate with the speed of a fall from H,
``sqrt(2 g H)``.  The time step is the flume's (``ContactModel.timestep_s`` of the cluster's
smallest sphere and lightest stone), so the calibration holds the same time discretisation as
the flume runs.

The measurement (``measure_rebounds``), from the body centre-of-mass dump:

* contact height ``z_c``: the centre's height when the stone first touches the plate, from its
  lowest sphere at the start (it does not rotate before the impact); impact speed
  ``v_i = sqrt(v_0^2 + 2 g (z_0 - z_c))`` and ``H_i = v_i^2 / 2g`` (1.00-1.01 m);
* first rebound apex ``z_a``: the highest centre height before the stone first moves down again
  after the impact (refined by ``z + v_z^2 / 2g`` at the last rising sample of the free flight);
* **``cor = sqrt((z_a - z_c) / H_i)``** (Eq. 20 with heights, as Table 4 measured them: the value
  calibrated), 0 if the centre never rises above ``z_c``;
* ``cor_velocity = v_r / v_i`` (Eq. 20 with velocities), ``v_r`` the vertical centre velocity
  when the stone leaves the plate (first free-flight sample, corrected by half a sample of
  gravity).  For a sphere both are the same number (within 0.5 %); for a clump they differ
  when it rotates during the impact, because it leaves the plate at another centre height than
  it touched it.

The damping is given as the critical damping ratio beta of the paper's Eq. 19; LIGGGHTS is
given the restitution ``exp(-beta pi / sqrt(1 - beta^2))`` (a COR of 1 at beta = 0; LIGGGHTS
refuses a COR of 0.05 or less, so beta < 0.690: Fig. 10's range above it cannot be run), in both
damping modes: ``no_tension`` True = ``limitForce on`` (the paper's M_d = 3), False = off
(M_d = 0).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from postproc.readers import read_dump_custom, read_dump_local

from ..constants import GRAVITY_M_S2, SHAPES
from ..contact import ContactModel, cor_from_damping_ratio, damping_ratio_from_cor
from ..deck import contact_context, fmt, prime_seed, render, templates_digest
from ..errors import FlumeInputError, SolverFailed, StonesLost, check_choice, check_int, check_positive, check_range
from ..geometry.mesh2d import grid
from ..geometry.meshes import join, planar_mesh, write_ascii_stl
from ..rocks import build_cluster
from ..calibrated import DEFAULT_STONE_SHAPE, resolve_stone_shape
from ..rocks.shapes import StoneShape, shape_dict
from ..runner import Profile, execute
from ..runstore import RunRecord, RunStore
from .template import run_experiment

# LIGGGHTS 3.8 refuses coefficientRestitution <= 0.05 (global_properties.cpp: "0.05 <
# coefficientRestitution <= 1 required"): the largest damping ratio it can be given
MAX_DAMPING_RATIO = damping_ratio_from_cor(0.05)      # 0.690
DROP_HEIGHT_M = 1.0          # inferred from Table 4 (module docstring)
TABLE_4 = {"cor": 0.30, "cor_sd": 0.01, "mean_rebound_m": 0.092, "rebound_sd_m": 0.009,
           "n_tests": 30, "source": "Meguid et al. (2017), Table 4 (30 drop tests on the "
                                    "ebonite sheet)"}
FILES = {"bodies": "bodies.txt", "initial": "initial.txt", "rebounds": "rebounds.csv"}
X, Y, Z = np.eye(3)


@dataclass(frozen=True)
class DropTest:
    """One drop-test run: an ensemble of stones of one shape at one damping setting."""

    shape: str = "clumps"                 # clumps (multisphere templates of C1) or spheres
    damping_ratio: float = 0.28           # beta of Eq. 19; LIGGGHTS gets COR = Eq. 19(beta)
    no_tension: bool = True               # limitForce on (M_d = 3) / off (M_d = 0)
    drop_height_m: float = DROP_HEIGHT_M  # inferred from Table 4
    n_orientations: int = 10              # random orientations per template
    cluster: str = "C1"                   # whose templates (Table 1)
    seed: int = 1                         # the cluster's templates: the flume's default seed
    orientation_seed: int = 1             # the insertion seeds (orientations) of the ensemble
    spheres_per_clump: int = 12           # as the flume's default Scenario
    # the clumps' shapes (rocks/shapes.StoneShape or a preset; None: the default clumps',
    # calibrated.DEFAULT_STONE_SHAPE); not in the key of spheres or of rounded-v1 clumps
    # (to_params), so the tests made before it keep their key parameters
    stone_shape: StoneShape | str | None = None
    base_contact: ContactModel = field(default_factory=ContactModel)  # all but the damping
    spacing_m: float | None = None        # between neighbouring stones; None: auto_spacing_m
    clearance_m: float = 0.003            # gap under each stone's bounding sphere at the start
    sample_interval_s: float = 2e-4       # body dump interval
    timeout_s: float = 900.0

    def __post_init__(self):
        check_choice("shape", self.shape, SHAPES)
        check_range("damping_ratio", self.damping_ratio, 0.0, MAX_DAMPING_RATIO,
                    hi_open=True)
        if not isinstance(self.no_tension, bool):
            raise FlumeInputError("no_tension", self.no_tension, "one of True, False")
        check_range("drop_height_m", self.drop_height_m, 0.0, 20.0, lo_open=True, unit="m")
        check_int("n_orientations", self.n_orientations, 1, 1000)
        check_int("seed", self.seed, 0, 2**31 - 1)
        check_int("orientation_seed", self.orientation_seed, 0, 2**31 - 1)
        check_int("spheres_per_clump", self.spheres_per_clump, 1, 200)
        if self.shape == "clumps":        # a sphere has no shape: nothing to resolve
            object.__setattr__(self, "stone_shape", resolve_stone_shape(
                DEFAULT_STONE_SHAPE if self.stone_shape is None else self.stone_shape))
        if not isinstance(self.base_contact, ContactModel):
            check_choice("base_contact", type(self.base_contact).__name__, ("ContactModel",))
        if self.spacing_m is not None:
            check_positive("spacing_m", self.spacing_m, "m")
        check_range("clearance_m", self.clearance_m, 0.0, 0.1, lo_open=True, unit="m")
        check_range("sample_interval_s", self.sample_interval_s, 1e-6, 0.01, unit="s")
        check_positive("timeout_s", self.timeout_s, "s")

    @property
    def cor_input(self) -> float:
        """The restitution LIGGGHTS is given: Eq. 19 of the damping ratio."""
        return cor_from_damping_ratio(self.damping_ratio)

    @property
    def expected_cor(self) -> float:
        """A generous guess of the rebound COR (LIGGGHTS-NOTES: no tension, input 0.165 -> 0.30,
        0.30 -> 0.40; with tension the input)."""
        e = self.cor_input
        return min(1.0, e ** 0.6 if self.no_tension else 1.1 * e + 0.05)

    @property
    def auto_spacing_m(self) -> float:
        """Spacing so that stones never meet before their apex: a clump's sideways travel up to
        its apex grows as COR^2 (measured: up to 0.81 m at COR 1, 0.19 m at 0.19)."""
        if self.spacing_m is not None:
            return self.spacing_m
        return max(0.5, 2.0 * 0.85 * self.expected_cor ** 2 + 0.15)

    @property
    def contact(self) -> ContactModel:
        return dataclasses.replace(
            self.base_contact, damping_ratio=self.damping_ratio, restitution=None,
            wall_restitution=None, no_tension=self.no_tension,
            source=f"drop test: beta = {self.damping_ratio:g} (Eq. 19), "
                   f"limitForce {'on' if self.no_tension else 'off'}")

    @property
    def mode(self) -> str:
        return "no tension (M_d 3)" if self.no_tension else "tension (M_d 0)"

    @property
    def label(self) -> str:
        return (f"drop {self.shape} beta={self.damping_ratio:.3g} "
                f"limitForce {'on' if self.no_tension else 'off'} x{self.n_orientations}")

    def replace(self, **changes) -> "DropTest":
        return dataclasses.replace(self, **changes)

    def to_params(self) -> dict:
        return shape_params(self)


def shape_params(test) -> dict:
    """A drop or heap test's parameters, without ``stone_shape`` for spheres and for the
    rounded-v1 clumps (the tests made before the option existed keep their key parameters)."""
    params = dataclasses.asdict(test)
    if test.shape == "spheres" or test.stone_shape == StoneShape.rounded_v1():
        del params["stone_shape"]
    else:
        params["stone_shape"] = shape_dict(test.stone_shape)
    return params


# --- pieces shared with the heap test --------------------------------------------------

def cluster_templates(cluster: str, shape: str, seed: int, spheres_per_clump: int,
                      stone_shape: StoneShape | None = None):
    """The cluster's templates, largest first, exactly as a flume run builds them."""
    c = build_cluster(cluster, shape, seed=seed, spheres_per_clump=spheres_per_clump,
                      stone_shape=stone_shape if shape == "clumps" else None)
    return c, sorted(c.templates, key=lambda t: -t.mass_kg)


def flume_timestep(contact: ContactModel, templates) -> float:
    """The flume's time step for these templates (smallest sphere, lightest stone)."""
    min_radius = min(float(t.spheres[:, 3].min()) for t in templates)
    min_mass = min(t.mass_kg for t in templates)
    return contact.timestep_s(min_radius, min_mass)


def write_templates(templates, shape: str, seed: int, run_dir: Path, counts=None) -> list[dict]:
    """Sphere files (clumps) and the ``templates`` macro entries, with explicit mass/inertia."""
    spheres_dir = Path(run_dir) / "templates"
    spheres_dir.mkdir(parents=True, exist_ok=True)
    out, cumulative = [], 0
    for k, t in enumerate(templates, start=1):
        count = t.count if counts is None else counts[k - 1]
        cumulative += count
        entry = {"seed": prime_seed(seed, 1, k), "seed2": prime_seed(seed, 2, k),
                 "insert_seed": prime_seed(seed, 3, k), "cumulative": cumulative,
                 "count": count, "name": t.name}
        if shape == "clumps":
            path = spheres_dir / f"{t.name}.txt"
            np.savetxt(path, t.spheres, fmt="%.9g", header=f"{t.name}: x y z r (m), body frame")
            i = t.inertia_kg_m2
            entry.update(file=f"templates/{path.name}", nspheres=t.n_spheres, mass=fmt(t.mass_kg),
                         inertia=[fmt(i[0, 0]), fmt(i[0, 1]), fmt(i[0, 2]), fmt(i[1, 1]),
                                  fmt(i[1, 2]), fmt(i[2, 2])])
        else:
            entry.update(radius=fmt(t.spheres[0, 3]))
        out.append(entry)
    return out


def rect(origin, e1, len1: float, e2, len2: float, normal, n1: int = 1, n2: int = 1):
    """A planar rectangle origin + [0, len1] e1 + [0, len2] e2 of n1 x n2 cells, facing
    ``normal`` (two triangles a cell)."""
    pts, tris = grid(len1, len2, n1, n2)
    return planar_mesh(pts, tris, np.asarray(origin, float), e1, e2, normal)


def write_mesh(path: Path, *parts) -> Path:
    """One ASCII STL of the rectangles ``parts`` (one LIGGGHTS mesh)."""
    return write_ascii_stl(join(parts) if len(parts) > 1 else parts[0], path, Path(path).stem)


def bounding_radius(template) -> float:
    """Radius of the sphere about the centre of mass that holds every sphere of the template."""
    s = template.spheres
    return float(np.max(np.linalg.norm(s[:, :3], axis=1) + s[:, 3]))


# --- the drop deck ---------------------------------------------------------------------

def write_drop_inputs(test: DropTest, run_dir: Path) -> dict:
    """Plate mesh, templates and the deck in ``run_dir``; return the run's facts."""
    run_dir = Path(run_dir)
    contact = test.contact
    cluster, templates = cluster_templates(test.cluster, test.shape, test.seed,
                                           test.spheres_per_clump, test.stone_shape)
    dt = flume_timestep(contact, templates)
    g = GRAVITY_M_S2
    v0 = math.sqrt(2.0 * g * test.drop_height_m)
    n_t = len(templates)
    n = n_t * test.n_orientations
    ncol = int(math.ceil(math.sqrt(n)))
    nrow = int(math.ceil(n / ncol))
    s = test.auto_spacing_m
    sites, fall_per_step = [], v0 * dt
    r_max = 0.0
    for k in range(n):
        o, j = divmod(k, n_t)
        t = templates[j]
        rb = bounding_radius(t)
        r_max = max(r_max, rb)
        cx, cy = (k % ncol + 1.5) * s, (k // ncol + 1.5) * s
        a = 1.2 * rb + 0.001
        z_lo = test.clearance_m + fall_per_step * (n - k + 1)
        box = [cx - a, cx + a, cy - a, cy + a, z_lo, z_lo + 2.2 * rb + 0.002]
        sites.append({"box": [fmt(v) for v in box], "template": j + 1, "bounding_radius_m": rb,
                      "seed": prime_seed(test.orientation_seed, 7, k + 1),
                      "x": cx, "y": cy, "template_name": t.name, "orientation": o + 1,
                      "z_box_lo": z_lo})
    # the plate reaches one spacing beyond the outer sites: a clump may jump sideways
    lx, ly = (ncol + 2) * s, (nrow + 2) * s
    (run_dir / "meshes").mkdir(parents=True, exist_ok=True)
    write_mesh(run_dir / "meshes" / "plate.stl", rect([0.0, 0.0, 0.0], X, lx, Y, ly, Z,
                                                    ncol + 2, nrow + 2))

    # run long enough for every stone to pass its first apex (checked by the measurement);
    # LIGGGHTS' no-tension rebound is higher than its input COR (1.8x at 0.165), and a clump
    # with rolling friction can rebound at 0.4 from an input of 0.09, hence the floor of 0.5
    gap_time = (test.clearance_m + fall_per_step * (n + 2) + 2.4 * r_max) / v0
    flight = v0 / g * min(1.0, max(0.5, test.expected_cor + 0.1))
    run_time = gap_time + flight + 0.03
    run_steps = int(math.ceil(run_time / dt))
    top = test.clearance_m + fall_per_step * (n + 2) + 2.4 * r_max + test.drop_height_m * 1.05
    margin = 0.05
    context = dict(
        title=test.label,
        domain=[fmt(v) for v in (-margin, lx + margin, -margin, ly + margin, -0.05, top + 0.1)],
        skin_m=fmt(max(0.25 * min(float(t.spheres[:, 3].min()) for t in templates), 0.002)),
        binsize_m=fmt(max(0.1, 2.5 * r_max)),
        contact=contact_context(contact, dt),
        meshes=[{"id": "plate", "file": "meshes/plate.stl", "extra": ""}],
        stones=dict(multisphere=test.shape == "clumps", density=fmt(contact.density_kg_m3),
                    templates=write_templates(templates, test.shape, test.seed, run_dir,
                                              counts=[test.n_orientations] * n_t)),
        sites=sites, v0=fmt(v0), clearance_m=fmt(test.clearance_m),
        body_every=max(1, int(round(test.sample_interval_s / dt))),
        thermo_every=max(1, int(round(0.01 / dt))),
        run_steps=run_steps, files=FILES,
    )
    (run_dir / "in.liggghts").write_text(render("drop.in.j2", **context))
    site_table = pd.DataFrame([{k: v for k, v in st.items() if k != "box"} for st in sites])
    site_table.insert(0, "site", np.arange(1, n + 1))
    site_table.to_csv(run_dir / "sites.csv", index=False)
    return {"timestep_s": dt, "v0_m_s": v0, "n_stones_expected": n,
            "n_spheres_expected": int(sum(t.n_spheres for t in templates) * test.n_orientations),
            "run_time_s": run_steps * dt, "body_every_steps": context["body_every"],
            "insert_steps": n, "cor_input": test.cor_input, "contact_derived": contact.describe()}


# --- measuring the rebound --------------------------------------------------------------

def _initial_bottoms(run_dir: Path, multisphere: bool) -> pd.DataFrame:
    init = read_dump_custom(run_dir / FILES["initial"])
    key = "mol" if multisphere else "id"
    init["bottom"] = init["z"] - init["radius"]
    return init.groupby(key).agg(x=("x", "mean"), y=("y", "mean"), bottom=("bottom", "min"))


def _body_series(run_dir: Path, multisphere: bool) -> pd.DataFrame:
    if multisphere:
        b = read_dump_local(run_dir / FILES["bodies"]).rename(
            columns={"b_id": "id", "b_x_1": "x", "b_x_2": "y", "b_x_3": "z", "b_v_3": "vz"})
    else:
        b = read_dump_custom(run_dir / FILES["bodies"])
    b["id"] = b["id"].astype(int)
    return b[["step", "id", "x", "y", "z", "vz"]]


def _nearest_site(x, y, sites: pd.DataFrame) -> np.ndarray:
    d = (np.asarray(x)[:, None] - sites["x"].values[None, :]) ** 2 + (
        np.asarray(y)[:, None] - sites["y"].values[None, :]) ** 2
    return np.argmin(d, axis=1)


def rebound(t: np.ndarray, z: np.ndarray, vz: np.ndarray, z_contact: float,
            g: float = GRAVITY_M_S2) -> dict:
    """Impact speed, first apex and both Eq. 20 CORs of one stone's centre-of-mass series.

    ``t`` from the start (the stone falls freely until it touches at ``z_contact``).
    """
    z0, v0 = float(z[0]), float(-vz[0])
    fall = z0 - z_contact
    if fall < -1e-9:
        raise SolverFailed(f"a stone starts in contact with the plate (centre {z0:.4f} m below "
                           f"its contact height {z_contact:.4f} m)")
    v_i = math.sqrt(v0 * v0 + 2.0 * g * max(fall, 0.0))
    h_i = v_i * v_i / (2.0 * g)
    dt = np.diff(t)
    acc = np.diff(vz) / dt
    free = np.abs(acc + g) < 0.05 * g          # free flight between samples k and k+1
    hit = np.nonzero(~free)[0]
    if not len(hit):
        raise SolverFailed("a stone never reached the plate: the drop run is too short")
    i_imp = int(hit[0])                        # contact starts between samples i_imp, i_imp+1
    after = np.arange(i_imp + 1, len(t))
    rising = after[vz[after] > 0.0]
    out = {"v_impact_m_s": v_i, "h_impact_m": h_i, "z_contact_m": z_contact,
           "t_impact_s": float(t[i_imp]), "rebounded": bool(len(rising))}
    if not len(rising):
        return {**out, "z_apex_m": float(np.max(z[i_imp:])), "h_rebound_m": 0.0, "cor": 0.0,
                "v_rebound_m_s": 0.0, "cor_velocity": 0.0, "apex_reached": True}
    first_up = int(rising[0])
    down = after[(after > first_up) & (vz[after] <= 0.0)]
    estimated = False
    if not len(down):
        # still rising at the end: a late rise (a clump rocking up on a corner, or spin turned
        # into a hop by a second contact).  The apex is extrapolated ballistically from the
        # last sample (an upper bound when it is still in contact); counted in the manifest.
        if len(t) - first_up < 3:
            return {**out, "apex_reached": False}
        estimated = True
        z = np.append(z, z[-1] + vz[-1] ** 2 / (2.0 * g))
        vz = np.append(vz, 0.0)
        t = np.append(t, t[-1] + vz[-2] / g)
        free = np.append(free, True)
        down = np.array([len(t) - 1])
    j = int(down[0])                           # first sample moving down again
    z_apex = float(np.max(z[i_imp:j + 1]))
    k = j - 1                                  # last rising sample
    if k >= 0 and free[k] and vz[k] > 0:
        z_apex = max(z_apex, float(z[k] + vz[k] ** 2 / (2.0 * g)))
    # rebound velocity: first free-flight rising sample after the impact
    flight = [m for m in range(first_up, j) if free[m]]
    m = flight[0] if flight else first_up      # (no free-flight sample: a slow, rolling rise)
    v_r = float(vz[m] + 0.5 * g * (t[m] - t[m - 1]))
    h_r = z_apex - z_contact
    return {**out, "z_apex_m": z_apex, "h_rebound_m": h_r,
            "cor": math.sqrt(max(h_r, 0.0) / h_i), "v_rebound_m_s": v_r,
            "cor_velocity": max(v_r, 0.0) / v_i, "apex_reached": True,
            "apex_extrapolated": estimated, "t_apex_s": float(t[j])}


def measure_rebounds(run_dir: Path) -> pd.DataFrame:
    """One row per stone: site, template, orientation and the rebound (``rebound``)."""
    import json

    run_dir = Path(run_dir)
    sites = pd.read_csv(run_dir / "sites.csv")
    manifest_path = run_dir / "manifest.json"
    facts = json.loads(manifest_path.read_text()) if manifest_path.exists() else None
    return _measure(run_dir, sites, facts)


def _measure(run_dir: Path, sites: pd.DataFrame, facts: dict) -> pd.DataFrame:
    multisphere = facts["parameters"]["shape"] == "clumps"
    dt = float(facts["timestep_s"])
    bottoms = _initial_bottoms(run_dir, multisphere)
    series = _body_series(run_dir, multisphere)
    step0 = int(series["step"].min())
    first = series[series["step"] == step0]
    if len(first) != len(sites):
        raise StonesLost(f"{len(first)} stones in the first frame, {len(sites)} sites", run_dir)
    site_of_body = dict(zip(first["id"], _nearest_site(first["x"], first["y"], sites)))
    bottom_site = _nearest_site(bottoms["x"], bottoms["y"], sites)
    bottom_of_site = dict(zip(bottom_site, bottoms["bottom"]))
    if len(set(site_of_body.values())) != len(sites) or len(bottom_of_site) != len(sites):
        raise SolverFailed("stones could not be matched one to one with their sites", run_dir)
    rows = []
    for body, g in series.groupby("id"):
        g = g.sort_values("step")
        k = site_of_body[body]
        z = g["z"].to_numpy()
        z_contact = float(z[0] - bottom_of_site[k])
        r = rebound((g["step"].to_numpy() - step0) * dt, z, g["vz"].to_numpy(), z_contact)
        upto = (g["step"].to_numpy() - step0) * dt <= r.get("t_apex_s", np.inf)
        travel = float(np.hypot(g["x"].to_numpy()[upto] - g["x"].iloc[0],
                                g["y"].to_numpy()[upto] - g["y"].iloc[0]).max())
        site = sites.iloc[k]
        rows.append({"site": int(site["site"]), "template": site["template_name"],
                     "orientation": int(site["orientation"]), "body_id": int(body),
                     "max_horizontal_travel_m": travel, **r})
    df = pd.DataFrame(rows).sort_values("site").reset_index(drop=True)
    if not df["apex_reached"].all():
        bad = int((~df["apex_reached"]).sum())
        raise SolverFailed(f"{bad} stones were still rising at the end of the drop run: "
                           "the run time estimate is too short", run_dir)
    t_apex = df["t_apex_s"] if "t_apex_s" in df else pd.Series(math.nan, index=df.index)
    apex_step = {int(b): step0 + int(round(ta / dt)) if math.isfinite(ta) else step0
                 for b, ta in zip(df["body_id"], t_apex)}
    gaps = _closest_approach(series, site_of_body, sites, apex_step)
    df["neighbour_gap_m"] = [gaps[int(b)] for b in df["body_id"]]
    df["met_neighbour"] = df["neighbour_gap_m"] < 0.0
    if df["met_neighbour"].mean() > 0.25:
        raise SolverFailed(f"{int(df['met_neighbour'].sum())} of {len(df)} stones came within "
                           "reach of another before their apex: increase spacing_m", run_dir)
    return df


def _closest_approach(series, site_of_body, sites, apex_step: dict) -> dict:
    """Per stone, the smallest horizontal gap between its bounding sphere and any other's,
    up to its own first apex (negative: it may have met a neighbour and is left out)."""
    radius = {b: float(sites.iloc[k]["bounding_radius_m"]) for b, k in site_of_body.items()}
    last = max(apex_step.values())
    best = {b: math.inf for b in radius}
    for step, frame in series[series["step"] <= last].groupby("step"):
        ids = frame["id"].to_numpy()
        if len(ids) < 2:
            continue
        xy = frame[["x", "y"]].to_numpy()
        r = np.array([radius[b] for b in ids])
        d = np.hypot(xy[:, None, 0] - xy[None, :, 0], xy[:, None, 1] - xy[None, :, 1])
        gap = d - r[:, None] - r[None, :]
        np.fill_diagonal(gap, np.inf)
        g = gap.min(axis=1)
        for b, v in zip(ids, g):
            if step <= apex_step.get(int(b), last) and v < best[b]:
                best[b] = float(v)
    return best


def summarize(df: pd.DataFrame) -> dict:
    """Mean, SD (ddof 1) and count of both CORs over the ensemble (stones that came within
    reach of a neighbour before their apex are left out and counted)."""
    excluded = int(df["met_neighbour"].sum()) if "met_neighbour" in df else 0
    gap = float(df["neighbour_gap_m"].min()) if "neighbour_gap_m" in df else math.nan
    if "met_neighbour" in df:
        df = df[~df["met_neighbour"]]
    n = len(df)
    sd = (lambda s: float(s.std(ddof=1)) if n > 1 else 0.0)
    return {"cor_mean": float(df["cor"].mean()), "cor_sd": sd(df["cor"]), "n_drops": n,
            "cor_velocity_mean": float(df["cor_velocity"].mean()),
            "cor_velocity_sd": sd(df["cor_velocity"]),
            "rebounded_fraction": float(df["rebounded"].mean()),
            "n_apex_extrapolated": int(df.get("apex_extrapolated", pd.Series(dtype=bool))
                                       .fillna(False).astype(bool).sum()),
            "h_impact_mean_m": float(df["h_impact_m"].mean()),
            "max_horizontal_travel_m": float(df["max_horizontal_travel_m"].max()),
            "closest_approach_margin_m": gap, "n_excluded": excluded}


def check_drop_outputs(run_dir: Path, facts: dict, screen: str) -> None:
    import re

    m_ins = re.search(r"DROP_INSERTED atoms=(\d+)", screen)
    m_end = re.search(r"DROP_END atoms=(\d+)", screen)
    if not m_ins or not m_end:
        raise SolverFailed("LIGGGHTS output lacks its DROP_INSERTED/DROP_END lines", run_dir)
    inserted, final = int(m_ins.group(1)), int(m_end.group(1))
    if inserted != facts["n_spheres_expected"]:
        raise StonesLost(f"inserted {inserted} of {facts['n_spheres_expected']} spheres "
                         f"({facts['n_stones_expected']} stones): a site box is too small",
                         run_dir)
    if final != inserted:
        raise StonesLost(f"{inserted - final} spheres left the domain", run_dir)


def run_drop(test: DropTest, *, store: RunStore | None = None, profile: Profile | None = None,
             progress: bool = False) -> RunRecord:
    """The finished drop run of ``test`` (from the store, or run now); its manifest holds
    ``rebound`` = ``summarize`` of the ensemble and the run holds ``rebounds.csv``."""
    return run_experiment(DROP, test, store=store, profile=profile, progress=progress)


class DropTemplate:
    """The drop test as an experiment template (experiments/template.py)."""

    kind = "drop"

    def key(self, test: DropTest) -> dict:
        return {"experiment": "drop", "deck_templates": templates_digest("drop"),
                **test.to_params()}

    def write_inputs(self, test: DropTest, directory: Path) -> dict:
        return write_drop_inputs(test, directory)

    def execute(self, test: DropTest, directory: Path, profile: Profile, progress: bool) -> str:
        return execute(directory, "in.liggghts", profile=profile, timeout_s=test.timeout_s,
                       description=test.label)

    def read_results(self, test: DropTest, directory: Path, facts: dict, screen: str) -> dict:
        check_drop_outputs(directory, facts, screen)
        sites = pd.read_csv(directory / "sites.csv")
        df = _measure(directory, sites, {"parameters": test.to_params(), **facts})
        df.to_csv(directory / FILES["rebounds"], index=False)
        return {**facts, "rebound": summarize(df)}


DROP = DropTemplate()


def read_rebounds(record: RunRecord) -> pd.DataFrame:
    return pd.read_csv(Path(record.path) / FILES["rebounds"])
