"""Shape descriptors of a stone mesh and of its clump (issue 26's table).

All are computed on the normalised mesh (any scale: every descriptor is dimensionless):

* ``b_over_a``, ``c_over_b``: the principal-frame bounding box a >= b >= c (the axes a
  caliper measures on a stone laid on its flattest face, approximately);
* ``zingg_class``: Zingg (1935): spheroid (b/a > 2/3, c/b > 2/3), disc (b/a > 2/3, c/b <= 2/3),
  rod (b/a <= 2/3, c/b > 2/3), blade (both <= 2/3);
* ``wadell_sphericity``: Wadell's (1932) true sphericity, the surface area of the sphere of the
  same volume over the stone's area, pi^(1/3) (6 V)^(2/3) / A (1 for a sphere, 0.806 a cube);
* ``krumbein_sphericity``: the intercept sphericity (b c / a^2)^(1/3) (Krumbein 1941);
* ``corey_shape_factor``: c / sqrt(a b);
* ``convexity``: volume over the convex hull's volume (1 for a convex stone);
* ``edge_angularity_deg``: the angularity of the surface, the edge-length weighted mean of the
  angle between the normals of the two faces meeting at an edge, over the edges sharper than
  ``SHARP_EDGE_DEG`` (a facet edge), and ``sharp_edge_fraction`` their share of the length of
  the edges that bend at all (> 0.5 deg; a face's own diagonals are not edges): a roundness measure in the sense of Wadell (corners and edges against smooth surface)
  computable on a mesh; a finely tessellated smooth stone has none (fraction ~0), a cube 90 deg
  and fraction 1;
* clump: ``spheres``, ``volume_error`` and ``shape_error`` (vol(union XOR mesh) / vol(mesh),
  how closely the spheres follow the surface) and ``bumpiness``, the union's surface area over
  the mesh's minus 1 (the dimples between spheres).

Blott & Pye (2008, Sedimentology 55:31-63) review these measures.
"""

from __future__ import annotations

import math

import numpy as np
import trimesh

SHARP_EDGE_DEG = 20.0


def zingg_class(b_over_a: float, c_over_b: float) -> str:
    if b_over_a > 2 / 3:
        return "spheroid" if c_over_b > 2 / 3 else "disc"
    return "rod" if c_over_b > 2 / 3 else "blade"


def mesh_descriptors(mesh: trimesh.Trimesh) -> dict:
    """The shape descriptors of a closed mesh (see the module docstring)."""
    a, b, c = np.sort(mesh.extents)[::-1]
    v, area = float(mesh.volume), float(mesh.area)
    angles = np.degrees(mesh.face_adjacency_angles)
    lengths = np.linalg.norm(np.diff(mesh.vertices[mesh.face_adjacency_edges], axis=1)[:, 0], axis=1)
    sharp = angles > SHARP_EDGE_DEG
    total = float(lengths[angles > 0.5].sum())   # coplanar triangles' shared edges are no edges
    return {
        "a": float(a), "b": float(b), "c": float(c),
        "b_over_a": float(b / a), "c_over_b": float(c / b),
        "zingg_class": zingg_class(b / a, c / b),
        "wadell_sphericity": math.pi ** (1 / 3) * (6 * v) ** (2 / 3) / area,
        "krumbein_sphericity": float((b * c / a ** 2) ** (1 / 3)),
        "corey_shape_factor": float(c / math.sqrt(a * b)),
        "convexity": v / float(mesh.convex_hull.volume),
        "faces": int(len(mesh.faces)),
        "edge_angularity_deg": float(np.sum(angles[sharp] * lengths[sharp]) / lengths[sharp].sum())
        if sharp.any() else 0.0,
        "sharp_edge_fraction": float(lengths[sharp].sum() / total) if total > 0 else 0.0,
    }


def clump_descriptors(template) -> dict:
    """Descriptors of a clump template (a StoneTemplate with its mesh) and of its mesh."""
    from .packing import sphere_union

    out = mesh_descriptors(template.mesh)
    _, union = sphere_union(template.spheres)
    # manifold3d's surface_area (older releases: get_properties().surface_area)
    area = (union.surface_area() if hasattr(union, "surface_area")
            else union.get_properties().surface_area)
    out.update(spheres=int(template.n_spheres), volume_error=float(template.volume_error),
               shape_error=float(template.shape_error),
               bumpiness=float(area / template.mesh.area - 1.0))
    return out


def descriptors_table(cluster):
    """One row per shape of a clump cluster: its descriptors and its clump's (the largest
    size class's template of the shape; every size of a shape has the same packing)."""
    import pandas as pd

    rows, seen = [], set()
    for t in sorted(cluster.templates, key=lambda t: (t.shape_id, -t.d_eq_m)):
        if t.shape_id in seen or t.mesh is None:
            continue
        seen.add(t.shape_id)
        rows.append({"shape": t.shape_id, **clump_descriptors(t)})
    return pd.DataFrame(rows).drop(columns=["a", "b", "c"])
