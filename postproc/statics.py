"""Static checks of a run that came to rest: does a pad read the weight resting on it?

From the final contact snapshot (every wall and stone-stone contact), stones are grouped into
piles (connected by stone-stone contacts).  A pile whose wall contacts are all on the given
pads rests on them alone; at rest, static equilibrium says the pads then carry exactly its
weight.  Piles that also lean on other parts are reported separately with their share.

Only a pile at rest obeys that: a stone still rocking or rolling over its corners loads the pad
with its weight minus m * a_z.  So a closed pile counts by its weight only when its fastest sphere
is slower than ``rest_speed_m_s``; one still moving is counted like an open pile, by its contact
force on the pads in the final snapshot.  Why: in the reduced test case (six C1 stones) after a
0.3 s quench two stones still rolled at 3-7 cm/s and the pads read 8.78 N for 8.88 N of stones
(8.42 N on another machine); after 0.8 s every stone was below 4 mm/s and they read 8.882 N.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from liggghts_flume.constants import GRAVITY_M_S2
from liggghts_flume.errors import check_positive

from .readers import read_dump_custom, read_dump_local, read_wall_contacts
from .run import FlumeRunResult

G = GRAVITY_M_S2


def _last_frame(df):
    return df[df["step"] == df["step"].max()] if len(df) else df


@dataclass(frozen=True)
class RestingLoad:
    pad_force_N: float          # the pads' mesh force, averaged over the last ``window_s``
    closed_weight_N: float      # weight of the piles at rest on the pads only
    open_pad_force_N: float     # pad contact force of the other piles touching the pads
    n_closed_piles: int         # at rest on the pads only
    n_open_piles: int           # also touching other parts
    n_stones_closed: int
    n_moving_piles: int         # on the pads only but not at rest (in open_pad_force_N)
    max_speed_m_s: float        # fastest sphere of the piles touching the pads (0 if none)


def resting_load(result: FlumeRunResult, pads: list[str], window_s: float = 0.05,
                 rest_speed_m_s: float = 0.01) -> RestingLoad:
    """The pads' final load against the weight at rest on them (see the module docstring)."""
    check_positive("rest_speed_m_s", rest_speed_m_s, "m/s")
    walls = _last_frame(read_wall_contacts(result.files.final_walls))
    pairs = _last_frame(read_dump_local(result.files.final_pairs))
    atoms = _last_frame(read_dump_custom(result.files.final_particles))
    pairs.columns = ["step", "a", "b", "periodic", "fx", "fy", "fz"]
    body_col = "mol" if "mol" in atoms.columns else "id"
    atom_body = dict(zip(atoms["id"].astype(int), atoms[body_col].astype(int)))
    # per-atom mass is the whole body's mass for multisphere atoms: take one atom per body
    body_mass = atoms.groupby(body_col)["mass"].first()
    bodies = np.array(sorted(body_mass.index.astype(int)))
    index = {b: i for i, b in enumerate(bodies)}

    a = np.array([index[atom_body[int(x)]] for x in pairs["a"]], dtype=int)
    b = np.array([index[atom_body[int(x)]] for x in pairs["b"]], dtype=int)
    graph = coo_matrix((np.ones(a.size), (a, b)), shape=(bodies.size, bodies.size))
    _, label = connected_components(graph, directed=False)

    pad_idx = {result.pads[p].mesh_index for p in pads}
    wall_body = np.array([index[atom_body[int(x)]] for x in walls["atom"]], dtype=int)
    mesh_of = walls["mesh"].astype(int).to_numpy()
    touches = {}
    for body, mesh in zip(wall_body, mesh_of):
        touches.setdefault(label[body], set()).add(mesh)

    speed = np.sqrt(atoms["vx"] ** 2 + atoms["vy"] ** 2 + atoms["vz"] ** 2)
    body_speed = speed.groupby(atoms[body_col].astype(int)).max()

    on_pad = np.isin(mesh_of, list(pad_idx))

    def pad_contact_force(members):
        force = 0.0
        for p in pads:
            info = result.pads[p]
            sel = on_pad & (mesh_of == info.mesh_index) & np.isin(wall_body, members)
            force += float(walls.loc[sel, ["fx", "fy", "fz"]].to_numpy().sum(axis=0) @ info.normal)
        return force

    closed_weight, open_force, n_closed, n_open, n_moving, n_stones = 0.0, 0.0, 0, 0, 0, 0
    max_speed = 0.0
    for pile, meshes in touches.items():
        if not meshes & pad_idx:
            continue
        members = np.flatnonzero(label == pile)
        pile_speed = float(body_speed.loc[bodies[members]].max())
        max_speed = max(max_speed, pile_speed)
        on_pads_only = meshes <= pad_idx
        if on_pads_only and pile_speed < rest_speed_m_s:
            n_closed += 1
            n_stones += members.size
            closed_weight += float(body_mass.loc[bodies[members]].sum()) * G
        else:
            n_moving += on_pads_only
            n_open += not on_pads_only
            open_force += pad_contact_force(members)
    t = result.forces_all["t_s"].to_numpy()
    last = t >= t[-1] - window_s
    pad_force = float(sum(result.normal_force(p, include_quench=True)[last].mean() for p in pads))
    return RestingLoad(pad_force, closed_weight, open_force, n_closed, n_open, n_stones, n_moving,
                       max_speed)
