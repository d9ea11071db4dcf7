"""``flume stones``: a cluster's stone templates and gradation, printed."""

from __future__ import annotations

from ..constants import MAX_SPHERES_PER_CLUMP
from ..errors import check_int
from .common import scenario_args


def add_parser(sub) -> None:
    p = sub.add_parser("stones", help="print a cluster's templates and gradation")
    scenario_args(p, ("stones",))
    p.set_defaults(func=cmd_stones)


def cmd_stones(a) -> int:
    from ..errors import check_choice
    from ..rocks import build_cluster, gradation_report
    from ..scenario import SHAPES

    from ..calibrated import resolve_stone_shape

    check_choice("shape", a.shape, SHAPES)
    # the run's bound, whatever the shape (build_cluster reads it for clumps only); None:
    # the stone shape's calibrated resolution (Scenario.clump_spheres)
    if a.spheres_per_clump is not None:
        check_int("spheres_per_clump", a.spheres_per_clump, 1, MAX_SPHERES_PER_CLUMP)
    shape = resolve_stone_shape(a.stone_shape)
    from ..scenario import Scenario

    n = Scenario(shape=a.shape, stone_shape=a.stone_shape,
                 spheres_per_clump=a.spheres_per_clump).clump_spheres
    cluster = build_cluster(a.cluster, a.shape, seed=a.seed, spheres_per_clump=n,
                            stone_shape=shape if a.shape == "clumps" else None)
    print(cluster.templates_table().to_string(index=False))
    if a.shape == "clumps":
        from ..rocks.descriptors import descriptors_table

        print()
        print(f"stone shape {a.stone_shape}: {shape.name}")
        print(descriptors_table(cluster).to_string(index=False, float_format=lambda v: f"{v:.3f}"))
    print()
    print(gradation_report(cluster).to_string())
    return 0
