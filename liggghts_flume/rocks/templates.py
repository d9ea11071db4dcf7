"""Particle templates: one per (shape, size class), with mass and inertia for LIGGGHTS.

How LIGGGHTS-PUBLIC 3.8 uses a template's mass, inertia and centre of mass
-----------------------------------------------------------------------------
Read in CFDEMproject/LIGGGHTS-PUBLIC (tag 3.8.0, the version Debian packages; HEAD 3d5c00f only
differs by commit 62685fa, see the last point):

* ``src/fix_template_multisphere.cpp``, ``FixTemplateMultisphere::FixTemplateMultisphere``: the
  keyword ``mass`` sets ``mass_expect``; ``inertia_tensor Ixx Ixy Ixz Iyy Iyz Izz`` fills the
  symmetric tensor ``moi_`` (upper triangle mirrored). Both or neither must be given, and with them
  one of ``use_volume`` / ``use_density``.
* ``FixTemplateMultisphere::post_create`` has three branches:

  - no ``mass``: ``FixTemplateMultiplespheres::post_create`` (``src/fix_template_multiplespheres.cpp``)
    runs ``calc_center_of_mass``, a Monte-Carlo integration (``ntry`` points) of the sphere union
    that gives the volume and the centroid and then *shifts the sphere coordinates so that the
    spheres' Monte-Carlo centroid is the origin*; ``calc_inertia`` then integrates the tensor by
    Monte Carlo (off-diagonals are -sum(x*y), the usual tensor);
  - ``mass ... use_volume``: the same Monte-Carlo centroid shift and volume (density = mass /
    volume_mc), but the given tensor is used as is - i.e. about the spheres' centroid;
  - ``mass ... use_density`` (what we use): *no* centroid calculation and no shift. Only
    ``calc_bounding_sphere``, ``check_overlap``, ``calc_eigensystem`` (Jacobi diagonalisation of the
    given ``moi_``: principal moments, and principal axes expressed in the template's own
    coordinates) and ``calc_displace_xcm_x_body`` (sphere positions projected on those axes,
    "using xcm = 0/0/0"); the volume becomes mass / density.
* ``src/particleToInsert_multisphere.cpp``, ``ParticleToInsertMultisphere::check_near_set_x_v_omega``
  and ``::insert``: the body's centre of mass is put at the insertion point and sphere i at
  ``xcm + R * displace_i``; ``Multisphere::add_body`` receives the given mass and principal inertia.

So with ``use_density`` the template's coordinate origin *is* the body's centre of mass and the
tensor must be the inertia about that origin in the frame of the sphere file. Our templates
therefore hold the sphere coordinates in the frame of the stone's mesh with the mesh's centre of
mass at the origin, ``mass = rho * V_mesh`` and ``inertia = trimesh moment_inertia`` of the mesh at
``rho`` (about its centre of mass, same sign convention); ``density = rho`` makes LIGGGHTS' volume
equal ``V_mesh``. The spheres' own centroid is off the mesh centroid by
``StoneTemplate.union_centroid_m`` (measured per template, about 0.3-2 % of d_eq): harmless with
``use_density``, but it is why ``use_volume`` or no ``mass`` would move the body's centre.

Checked with Debian's ``liggghts`` 3.8.0 on template C1_size3_shape2 (seed 1): inserted with
``orientation template``, the body given ``mass ... inertia_tensor ... use_density`` had its centre
(``compute multisphere property xcm``) at the origin of the sphere file to 0.5 um, and logged exactly
the given mass and the tensor's eigenvalues. The same sphere file without ``mass`` got its centre
at (-0.545, 0.197, -0.098) mm in file coordinates - the spheres' centroid, which manifold3d gives as
(-0.553, 0.200, -0.101) mm (``union_centroid_m``) - a Monte-Carlo mass 0.05 % low and principal
moments 0.1-1.7 % high: the sphere union is not the stone.

Further points found there: ``spheres file F scale s`` (``scale`` is required after ``file``) scales
positions and radii but not the given mass or tensor: our files are in metres, use ``scale 1.0``. In 3.8.0,
``FixTemplateMultisphere::calc_inertia`` (the Monte-Carlo path) symmetrises ``moi_[2][1]`` with
``moi_[2][0]`` instead of ``moi_[1][2]``, corrupting Iyz of asymmetric templates; upstream fixed that
in 62685fa "Inertial tensor fix" (2021), after 3.8.0 - one more reason to pass the tensor.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import trimesh


def _frozen_array(a, shape=None) -> np.ndarray:
    out = np.array(a, dtype=float)
    if shape is not None:
        out = out.reshape(shape)
    out.setflags(write=False)
    return out


@dataclass(frozen=True, eq=False)
class StoneTemplate:
    """One LIGGGHTS particle template, used by ``count`` stones of the cluster.

    ``spheres`` (n, 4) are x y z r in metres in the template frame, whose origin is the stone's
    centre of mass (see module docstring); ``mass_kg`` and ``inertia_kg_m2`` (about that origin,
    same frame) come from the shape mesh, or are analytic for a sphere template.
    """

    name: str
    shape_id: int
    spheres: np.ndarray
    mass_kg: float
    inertia_kg_m2: np.ndarray
    volume_m3: float
    sphere_union_volume_m3: float
    count: int
    mesh: trimesh.Trimesh | None = None
    size_class: int = 1
    d_eq_m: float = 0.0
    axes_m: np.ndarray = field(default_factory=lambda: np.zeros(3))   # a >= b >= c
    union_centroid_m: np.ndarray = field(default_factory=lambda: np.zeros(3))
    max_protrusion_m: float = 0.0
    shape_error: float = 0.0         # vol(spheres XOR mesh) / vol(mesh)
    inscribed_union_volume_m3: float | None = None   # before the radius offset (packing.py)

    def __post_init__(self):
        object.__setattr__(self, "spheres", _frozen_array(self.spheres).reshape(-1, 4))
        object.__setattr__(self, "inertia_kg_m2", _frozen_array(self.inertia_kg_m2, (3, 3)))
        object.__setattr__(self, "axes_m", _frozen_array(self.axes_m, (3,)))
        object.__setattr__(self, "union_centroid_m", _frozen_array(self.union_centroid_m, (3,)))

    @property
    def n_spheres(self) -> int:
        return len(self.spheres)

    @property
    def volume_error(self) -> float:
        """Sphere-union volume relative to the mesh volume, minus 1."""
        return self.sphere_union_volume_m3 / self.volume_m3 - 1.0

    @property
    def inscribed_volume_error(self) -> float:
        """Volume error of the purely inscribed packing (before matching the volume)."""
        v = self.sphere_union_volume_m3 if self.inscribed_union_volume_m3 is None else self.inscribed_union_volume_m3
        return v / self.volume_m3 - 1.0

    @property
    def caliper_m(self) -> float:
        """Plan-view diameter (a + b) / 2 of the stone (d_eq for a sphere template)."""
        return float(self.axes_m[0] + self.axes_m[1]) / 2.0

    def liggghts_mass_inertia(self) -> str:
        """``mass M inertia_tensor Ixx Ixy Ixz Iyy Iyz Izz use_density`` for
        ``fix particletemplate/multisphere`` (give ``density constant RHO`` in the same fix)."""
        i = self.inertia_kg_m2
        comps = (i[0, 0], i[0, 1], i[0, 2], i[1, 1], i[1, 2], i[2, 2])
        return ("mass %.10e inertia_tensor " % self.mass_kg + " ".join("%.10e" % c for c in comps)
                + " use_density")

    def __eq__(self, other):
        if not isinstance(other, StoneTemplate):
            return NotImplemented
        return (self.name == other.name and self.shape_id == other.shape_id and self.count == other.count
                and self.size_class == other.size_class and self.mass_kg == other.mass_kg
                and self.volume_m3 == other.volume_m3
                and self.sphere_union_volume_m3 == other.sphere_union_volume_m3
                and np.array_equal(self.spheres, other.spheres)
                and np.array_equal(self.inertia_kg_m2, other.inertia_kg_m2))

    __hash__ = None


def principal_frame_inertia(tensor) -> np.ndarray:
    """``tensor`` (kg m^2, of a mesh already turned to its principal axes) with its off-diagonal
    round-off set to zero.

    After ``shapes.normalise_mesh`` the off-diagonals are 1e-17 of the diagonal: round-off whose
    bits depend on the CPU's BLAS/LAPACK code path (two Xeon machines, same wheels, gave
    -3.6e-21 and -1.9e-21 kg m^2 for one Ixy). LIGGGHTS diagonalises the tensor it is given, so
    those bits turn each body's axes by ~1e-17 rad, and made the same case's deck (and so its run
    key) differ between machines.
    Entries below 1e-12 of the trace are that noise; a real product of inertia is far above it.
    """
    t = np.array(tensor, dtype=float)
    t = 0.5 * (t + t.T)
    noise = np.abs(t) < 1e-12 * np.trace(t)
    off = ~np.eye(3, dtype=bool)
    t[noise & off] = 0.0
    return t


def mesh_template(name, shape_id, size_class, count, unit_mesh, unit_packing, d_eq, density) -> StoneTemplate:
    """Template for a normalised shape (d_eq = 1, COM at 0) scaled to ``d_eq``."""
    mesh = unit_mesh.copy()
    mesh.apply_scale(d_eq)
    mesh.density = density
    pk = unit_packing.scaled(d_eq)
    return StoneTemplate(
        name=name, shape_id=shape_id, spheres=pk.spheres, mass_kg=float(mesh.mass),
        inertia_kg_m2=principal_frame_inertia(mesh.moment_inertia), volume_m3=float(mesh.volume),
        sphere_union_volume_m3=pk.union_volume, count=count, mesh=mesh, size_class=size_class,
        d_eq_m=d_eq, axes_m=np.sort(mesh.extents)[::-1], union_centroid_m=pk.union_centroid,
        max_protrusion_m=pk.max_protrusion, shape_error=pk.symmetric_difference,
        inscribed_union_volume_m3=pk.inscribed_union_volume)


def sphere_template(name, shape_id, size_class, count, d_eq, density) -> StoneTemplate:
    """One sphere of diameter ``d_eq``: analytic mass and inertia (2/5 m r^2)."""
    r = d_eq / 2.0
    vol = math.pi / 6.0 * d_eq ** 3
    mass = density * vol
    return StoneTemplate(
        name=name, shape_id=shape_id, spheres=[[0.0, 0.0, 0.0, r]], mass_kg=mass,
        inertia_kg_m2=np.eye(3) * 0.4 * mass * r * r, volume_m3=vol, sphere_union_volume_m3=vol,
        count=count, mesh=None, size_class=size_class, d_eq_m=d_eq, axes_m=[d_eq] * 3)
