"""Table 1 of the paper: the two laboratory rock clusters.

Source: Meguid et al. (2017), Table 1 "Material Properties of the Two Rock Clusters Used in the
Experiments", and the "Experimental Study" section ("The stones ... were nearly rounded with
diameters that ranged between 3.0 and 9.0 cm"; "C_1, consisted of 53 stones (total mass = 8.0 kg),
and C_2, had 99 stones (total mass = 13.0 kg)").

Table 1 row by row::

    Cluster (kg)  Density  Number  Average diameter  Cu   Cc   Volume (m^3)
    C_1 (8)       2,600    53      5.1 cm            1.6  1.0  0.006
    C_2 (13)      2,600    99      5.3 cm            1.5  0.9  0.01

Two facts that are not in the paper but follow from it:

* The average diameter is not the volume-equivalent diameter: 53 stones of 8.0 kg at 2600 kg/m^3
  have a mean volume of 5.8e-5 m^3 (4.80 cm as equal spheres) and any spread lowers the number mean
  of d_eq below that (C2: 4.59 cm). See :mod:`.gradation` for what is matched instead.
* The tabulated volume is about twice the solid volume (8.0/2600 = 0.0031 m^3, 13.0/2600 = 0.0050
  m^3), so it is presumably the bulk (heap) volume with a porosity near 0.5.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..errors import FlumeInputError, check_choice, check_int, check_positive, check_range

TABLE_1 = "Meguid et al. (2017), Table 1 and 'Experimental Study'"


@dataclass(frozen=True)
class ClusterSpec:
    """The laboratory description of one rock cluster (all lengths in metres)."""

    name: str
    n_stones: int
    mass_kg: float
    density_kg_m3: float = 2600.0
    d_min_m: float = 0.030
    d_max_m: float = 0.090
    mean_diameter_m: float = 0.051
    cu: float = 1.6
    cc: float = 1.0
    table_volume_m3: float | None = None   # Table 1's volume (bulk, see module docstring)
    source: str = TABLE_1
    # the stones themselves (volume-equivalent diameters, m), e.g. from a scenario file's CSV:
    # then used as they are instead of generated (count, mass, Cu, Cc must be theirs)
    stone_diameters_m: tuple[float, ...] | None = None

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name:
            raise FlumeInputError("name", self.name, "a non-empty string")
        set_ = lambda k, v: object.__setattr__(self, k, v)  # noqa: E731 (frozen dataclass)
        set_("n_stones", check_int("n_stones", self.n_stones, 1))
        set_("mass_kg", check_positive("mass_kg", self.mass_kg, "kg"))
        set_("density_kg_m3", check_positive("density_kg_m3", self.density_kg_m3, "kg/m^3"))
        set_("d_min_m", check_positive("d_min_m", self.d_min_m, "m"))
        set_("d_max_m", check_range("d_max_m", self.d_max_m, self.d_min_m, None, lo_open=True, unit="m"))
        set_("mean_diameter_m", check_positive("mean_diameter_m", self.mean_diameter_m, "m"))
        set_("cu", check_range("cu", self.cu, 1.0, None, lo_open=True))
        set_("cc", check_positive("cc", self.cc))
        if self.table_volume_m3 is not None:
            set_("table_volume_m3", check_positive("table_volume_m3", self.table_volume_m3, "m^3"))
        if self.stone_diameters_m is not None:
            self._check_stones()
        d = self.mean_volume_diameter_m
        if not self.d_min_m < d < self.d_max_m:
            raise FlumeInputError(
                "mass_kg", self.mass_kg,
                f"a mass giving a mean stone of d_eq in ({self.d_min_m:g}, {self.d_max_m:g}) m for "
                f"{self.n_stones} stones at {self.density_kg_m3:g} kg/m^3 (got d_eq = {d:.4g} m)")

    def _check_stones(self) -> None:
        d = tuple(float(check_positive("stone_diameters_m", v, "m")) for v in self.stone_diameters_m)
        object.__setattr__(self, "stone_diameters_m", d)
        if len(d) != self.n_stones:
            raise FlumeInputError("n_stones", self.n_stones, f"{len(d)}: the stones given")
        mass = self.density_kg_m3 * math.pi / 6.0 * sum(v ** 3 for v in d)
        if not math.isclose(mass, self.mass_kg, rel_tol=1e-9):
            raise FlumeInputError("mass_kg", self.mass_kg, f"{mass:.6g} kg: the stones given")
        if min(d) < self.d_min_m or max(d) > self.d_max_m:
            raise FlumeInputError("stone_diameters_m", f"{min(d):g}..{max(d):g}",
                                  f"within [d_min_m, d_max_m] = [{self.d_min_m:g}, {self.d_max_m:g}] m")

    def __str__(self) -> str:
        # a Scenario's label and a deck's title name a cluster; a file's own is named by its name
        return self.name

    @property
    def solid_volume_m3(self) -> float:
        return self.mass_kg / self.density_kg_m3

    @property
    def mean_volume_diameter_m(self) -> float:
        """Diameter of the sphere with the mean stone volume (an upper bound of mean d_eq)."""
        return (6.0 * self.solid_volume_m3 / (math.pi * self.n_stones)) ** (1.0 / 3.0)


CLUSTERS: dict[str, ClusterSpec] = {
    "C1": ClusterSpec("C1", n_stones=53, mass_kg=8.0, density_kg_m3=2600.0, d_min_m=0.030,
                      d_max_m=0.090, mean_diameter_m=0.051, cu=1.6, cc=1.0, table_volume_m3=0.006),
    "C2": ClusterSpec("C2", n_stones=99, mass_kg=13.0, density_kg_m3=2600.0, d_min_m=0.030,
                      d_max_m=0.090, mean_diameter_m=0.053, cu=1.5, cc=0.9, table_volume_m3=0.01),
}


def cluster_spec(name) -> ClusterSpec:
    """Return the Table 1 spec for ``name`` ("C1" or "C2"), or pass a ClusterSpec through."""
    if isinstance(name, ClusterSpec):
        return name
    return CLUSTERS[check_choice("cluster", name, CLUSTERS)]
