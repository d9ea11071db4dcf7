"""How the stones travel down the slope: sliding, rolling or bouncing, per body and sample.

The paper (Results and Discussions) explains its shape effect by the travel mode: "rolling
and bouncing" on slopes of 45 degrees or less, "rapid sliding" at 60 degrees.  This module
measures that from a run's body kinematics.

For one body at one instant, with n the bed's unit normal (out of the bed), x the centre of
mass, v its velocity, w the angular velocity and c the body's lowest point (the point of the
body nearest the bed plane, where it touches the bed when in contact):

* ``gap = (c - p0) . n`` is the height of the lowest point above the bed plane (p0 on it);
* ``r_c = c - x`` is the arm from the centre to that point, ``v_c = v + w x r_c`` the
  velocity of the body's material point there, ``slip = v_c - (v_c . n) n`` its part along
  the bed, ``v_t = v - (v . n) n`` the centre's velocity along the bed.

The sample is

* ``rest``      when |v| < ``rest_speed_m_s`` (not counted in the fractions);
* ``carried``   when off the bed (``gap > gap_tol_m``), not striking or leaving it, and
  touching another stone (a sphere of another body within ``gap_tol_m``): riding on the flow;
* ``bouncing``  when ``gap > gap_tol_m`` (airborne) or ``|v . n| > normal_speed_m_s``
  (leaving or striking the bed), and not carried;
* ``rolling``   when in contact and ``|slip| < roll_slip_ratio * |v_t|`` (the contact point
  nearly at rest: rolling without slipping);
* ``sliding``   otherwise (in contact, the contact point moving with the body).

The lowest point of a sphere is ``x - R n``.  A clump's is its lowest sphere's, from the
particle dump (sphere centres and radii, ``mol`` = body id), at the particle dump's rate;
the body sample nearest in time gives v and w, its centre moved by ``v dt`` to the particle
frame's time.  Only samples after the door starts to open with the body's centre upstream of
the toe (x < 0: on the slope, the release box included) are classified.

Stone-stone contact is told from geometry (pair contacts are not dumped): spheres from the body
dump (spheres) or the particle dump (clumps) of two bodies closer than the sum of their radii
plus ``gap_tol_m``.  Before this class existed, 65 % of the C1 45-degree demo's moving on-slope
samples counted as "bouncing" (the cluster is several stones deep when the door opens).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from liggghts_flume.errors import FlumeInputError, ReadError

MODES = ("sliding", "rolling", "bouncing", "carried")
REST = "rest"


@dataclass(frozen=True)
class TravelModeCriteria:
    """Thresholds of the classification (assumptions: stones of 2-7 cm moving at ~1-5 m/s)."""

    gap_tol_m: float = 0.003          # lowest point higher above the bed than this: airborne
    normal_speed_m_s: float = 0.25    # |v . n| above this: striking or leaving the bed
    roll_slip_ratio: float = 0.3      # contact-point slip below this fraction of |v_t|: rolling
    rest_speed_m_s: float = 0.05      # slower than this: at rest (the flume run's rest speed)


def classify(v_cm, omega, r_c, gap_m, normal, criteria: TravelModeCriteria | None = None,
             touching=None) -> np.ndarray:
    """Label each sample ``sliding``, ``rolling``, ``bouncing``, ``carried`` or ``rest``.

    ``v_cm``, ``omega``, ``r_c`` (arm from the centre to the lowest point): (N, 3) in m/s,
    rad/s, m; ``gap_m``: (N,) lowest point's height above the bed (m); ``normal``: the bed's
    unit normal, (3,) or (N, 3); ``touching``: (N,) bool, in contact with another stone
    (None: unknown, nothing is ``carried``).
    """
    c = criteria or TravelModeCriteria()
    v = np.atleast_2d(np.asarray(v_cm, float))
    w = np.atleast_2d(np.asarray(omega, float))
    r = np.atleast_2d(np.asarray(r_c, float))
    gap = np.atleast_1d(np.asarray(gap_m, float))
    n = np.broadcast_to(np.asarray(normal, float), v.shape)
    if not (v.shape == w.shape == r.shape and gap.shape == (v.shape[0],)):
        raise FlumeInputError("classify: v_cm, omega, r_c, gap_m shapes",
                              f"{v.shape}, {w.shape}, {r.shape}, {gap.shape}",
                              "(N, 3), (N, 3), (N, 3), (N,)")
    vn = np.einsum("ij,ij->i", v, n)
    v_t = v - vn[:, None] * n
    v_c = v + np.cross(w, r)
    slip = v_c - np.einsum("ij,ij->i", v_c, n)[:, None] * n
    speed_t = np.linalg.norm(v_t, axis=1)
    labels = np.where(np.linalg.norm(slip, axis=1) < c.roll_slip_ratio * speed_t,
                      "rolling", "sliding").astype(object)
    airborne = (gap > c.gap_tol_m) | (np.abs(vn) > c.normal_speed_m_s)
    labels[airborne] = "bouncing"
    if touching is not None:
        touching = np.atleast_1d(np.asarray(touching, bool))
        if touching.shape != gap.shape:
            raise FlumeInputError("classify: touching shape", touching.shape, f"{gap.shape}, as gap_m")
        carried = (gap > c.gap_tol_m) & (np.abs(vn) <= c.normal_speed_m_s) & touching
        labels[carried] = "carried"
    labels[np.linalg.norm(v, axis=1) < c.rest_speed_m_s] = REST
    return labels


def fractions(labels) -> dict[str, float]:
    """Fraction of the moving samples in each mode (NaN when none moved); rest excluded."""
    labels = np.asarray(labels, dtype=object)
    moving = labels[labels != REST]
    if moving.size == 0:
        return {m: float("nan") for m in MODES}
    return {m: float(np.mean(moving == m)) for m in MODES}


# --- from a run directory ----------------------------------------------------------------

def slope_plane(result) -> tuple[np.ndarray, float]:
    """(unit normal, offset d) of the slope's running surface {p : p . n = d}: the top of
    the perforated sheet, or of the bed where there is no sheet."""
    import trimesh

    meshes = {m["name"]: m for m in result.parts["meshes"]}
    name = "sheet" if "sheet" in meshes else "bed"
    if name not in meshes or meshes[name].get("normal") is None:
        raise ReadError(f"{result.path}: no flat 'sheet' or 'bed' part in parts.json")
    n = np.asarray(meshes[name]["normal"], float)
    n = n / np.linalg.norm(n)
    mesh = trimesh.load(Path(result.path) / meshes[name]["file"], force="mesh")
    return n, float(np.max(np.asarray(mesh.vertices) @ n))


def _touching(spheres: pd.DataFrame, body: str, tol: float) -> pd.Series:
    """Per sphere row: does a sphere of another body lie within the sum of radii + ``tol``?"""
    from scipy.spatial import cKDTree

    out = pd.Series(False, index=spheres.index)
    r_max = float(spheres["radius"].max()) if len(spheres) else 0.0
    for _, g in spheres.groupby("step"):
        x = g[["x", "y", "z"]].to_numpy()
        if len(x) < 2:
            continue
        r = g["radius"].to_numpy()
        mol = g[body].to_numpy()
        pairs = cKDTree(x).query_pairs(2.0 * r_max + tol, output_type="ndarray")
        if not len(pairs):
            continue
        i, j = pairs[:, 0], pairs[:, 1]
        dist = np.linalg.norm(x[i] - x[j], axis=1)
        hit = (dist < r[i] + r[j] + tol) & (mol[i] != mol[j])
        idx = g.index.to_numpy()
        out.loc[idx[i[hit]]] = True
        out.loc[idx[j[hit]]] = True
    return out


def body_samples(result, criteria: TravelModeCriteria | None = None) -> pd.DataFrame:
    """Per body and sample on the slope: t_s, id, v (vx..), w (wx..), arm r_c (rx..), gap_m,
    touching (another stone within ``gap_tol_m``)."""
    tol = (criteria or TravelModeCriteria()).gap_tol_m
    n, d = slope_plane(result)
    b = result.bodies
    b = b[(b["t_s"] >= 0.0) & (b["x"] < 0.0)]
    if result.params["shape"] == "spheres":
        touch = _touching(result.bodies, "id", tol)
        b = b.assign(touching=touch.loc[b.index].to_numpy())
        x = b[["x", "y", "z"]].to_numpy()
        radius = b["radius"].to_numpy()
        out = b[["t_s", "id", "vx", "vy", "vz", "wx", "wy", "wz"]].copy()
        out[["rx", "ry", "rz"]] = -radius[:, None] * n
        out["gap_m"] = x @ n - d - radius
        out["touching"] = b["touching"].to_numpy()
        return out.reset_index(drop=True)
    # clumps: the lowest sphere of each body in each particle frame
    p = result.particles
    p = p[p["t_s"] >= 0.0]
    h = p[["x", "y", "z"]].to_numpy() @ n - d - p["radius"].to_numpy()
    p = p.assign(h=h, touch=_touching(p, "mol", tol).to_numpy())
    touch_body = p.groupby(["step", "mol"])["touch"].any()
    low = p.loc[p.groupby(["step", "mol"])["h"].idxmin()]
    low = low.assign(touching=touch_body.loc[list(zip(low["step"], low["mol"]))].to_numpy())
    low = low.assign(id=low["mol"].astype(float)).sort_values("step")
    bodies = b.assign(id=b["id"].astype(float)).sort_values("step")
    m = pd.merge_asof(low[["step", "t_s", "id", "x", "y", "z", "radius", "h", "touching"]],
                      bodies[["step", "id", "x", "y", "z", "vx", "vy", "vz", "wx", "wy", "wz",
                              "t_s"]].rename(columns={"step": "bstep", "x": "bx", "y": "by",
                                                      "z": "bz", "t_s": "bt"}),
                      left_on="step", right_on="bstep", by="id", direction="nearest")
    m = m.dropna(subset=["bx"])
    m = m[m["bx"] < 0.0]
    dt = (m["t_s"] - m["bt"]).to_numpy()[:, None]
    v = m[["vx", "vy", "vz"]].to_numpy()
    centre = m[["bx", "by", "bz"]].to_numpy() + v * dt
    lowest = m[["x", "y", "z"]].to_numpy() - m["radius"].to_numpy()[:, None] * n
    out = m[["t_s", "id", "vx", "vy", "vz", "wx", "wy", "wz"]].copy()
    out[["rx", "ry", "rz"]] = lowest - centre
    out["gap_m"] = m["h"].to_numpy()
    out["touching"] = m["touching"].to_numpy(bool)
    return out.reset_index(drop=True)


def run_travel_modes(result, criteria: TravelModeCriteria | None = None) -> dict:
    """Fractions of the moving on-slope body samples per mode, and how many were counted."""
    n, _ = slope_plane(result)
    s = body_samples(result, criteria)
    labels = classify(s[["vx", "vy", "vz"]].to_numpy(), s[["wx", "wy", "wz"]].to_numpy(),
                      s[["rx", "ry", "rz"]].to_numpy(), s["gap_m"].to_numpy(), n, criteria,
                      touching=s["touching"].to_numpy(bool))
    out = {f"{m}_fraction": round(v, 4) for m, v in fractions(labels).items()}
    out["travel_samples"] = int(np.sum(labels != REST))
    return out
