"""``flume screen``: a two-level screening of every surface's contact parameters."""

from __future__ import annotations


def add_parser(sub) -> None:
    p = sub.add_parser("screen", help="screen every surface's friction, restitution and "
                       "stiffness: a two-level fractional design over their plausible ranges "
                       "(32 points x the configurations of one cluster), resumable")
    p.add_argument("--cluster", default="C1", help="C1 or C2 (default C1: 12 configurations)")
    p.add_argument("--shape", default="spheres", help="spheres or clumps (default spheres)")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--out", default="results/screening", help="directory of the tables")
    p.add_argument("--store", default="runs")
    p.add_argument("--workers", type=int, default=None)
    p.add_argument("--design-loads", default=None, metavar="DIR",
                   help="also the wall's design loads against the wall pad's stiffness, from "
                        "the same runs -> DIR/load_sensitivity.csv (e.g. results/design-loads)")
    p.set_defaults(func=cmd_screen, outputs={"store": "dir", "out": "dir",
                                             "design_loads": "dir"}, counts=("workers",))


def cmd_screen(a) -> int:
    from ..diagnosis.screening import screen
    from ..errors import check_choice

    check_choice("cluster", a.cluster, ("C1", "C2"))
    check_choice("shape", a.shape, ("spheres", "clumps"))
    summ = screen(a.out, cluster=a.cluster, shape=a.shape, seed=a.seed, store_root=a.store,
                  workers=a.workers)
    top = summ.head(6)
    print("largest effects (RMS over the cells, in SE of an effect): " + ", ".join(
        f"{r.factor} {r.rms_effect_se:.1f}" for r in top.itertuples()) + f"; tables in {a.out}")
    if a.design_loads:
        from ..diagnosis.screening import load_sensitivity

        eff = load_sensitivity(a.design_loads, cluster=a.cluster, shape=a.shape, seed=a.seed,
                               store_root=a.store, workers=a.workers)
        allc = eff[eff["configuration"] == "all"]
        print("wall loads at wall pad stiffness high / low: " + ", ".join(
            f"{r.load} x{r.ratio_high_over_low:.2f}" for r in allc.itertuples())
            + f"; {a.design_loads}/load_sensitivity.csv")
    return 0
