"""Rock clusters of the paper's Table 1 as LIGGGHTS particle templates.

Public API::

    CLUSTERS, ClusterSpec, cluster_spec(name)                 # Table 1 (spec.py)
    generate_stone_sizes(spec, seed) -> d_eq array (m)         # gradation.py
    gradation_coefficients(d, counts=None, masses=None) -> (Cu, Cc)
    generate_shapes(n_shapes, seed), load_shape_file(path)     # shapes.py
    pack_spheres(mesh, n_spheres, ...) -> Packing              # packing.py
    build_cluster(name, representation, seed, spheres_per_clump=12, shape_files=None) -> Cluster
    Cluster.templates_table(), .write_sphere_files(dir)
    gradation_report(cluster_or_name, seed=1) -> DataFrame     # report.py
"""

from .cluster import DEFAULT_SPHERES_PER_CLUMP, REPRESENTATIONS, Cluster, build_cluster
from .gradation import gradation_coefficients, generate_stone_sizes, passing_diameter
from .packing import Packing, pack_spheres, sphere_union
from .report import gradation_report
from .shapes import RockShape, generate_shapes, load_shape_file, normalise_mesh
from .spec import CLUSTERS, ClusterSpec, cluster_spec
from .templates import StoneTemplate

__all__ = [
    "CLUSTERS", "ClusterSpec", "cluster_spec", "generate_stone_sizes", "gradation_coefficients",
    "passing_diameter", "generate_shapes", "load_shape_file", "normalise_mesh", "RockShape",
    "pack_spheres", "sphere_union", "Packing", "StoneTemplate", "Cluster", "build_cluster",
    "gradation_report", "REPRESENTATIONS", "DEFAULT_SPHERES_PER_CLUMP",
]
