"""The toe wedge and the far wall of every finished run of the paper's set-up in a store, as
one table (``python -m liggghts_flume.diagnosis.mechanisms STORE OUT.csv``): the criticism's
run list read with :func:`postproc.mechanisms.mechanisms_table`."""

from __future__ import annotations

from postproc.mechanisms import mechanisms_table
from postproc.run import FlumeRunResult

from .variants import finished_flume_runs


def main(argv=None) -> int:
    """The table of every finished run of the paper's set-up in STORE at the toe wedge (60 deg, x = 0) and the far wall (x = 0.60 m)."""
    import argparse

    p = argparse.ArgumentParser(description=main.__doc__)
    p.add_argument("store")
    p.add_argument("out")
    a = p.parse_args(argv)
    runs = []
    for d in finished_flume_runs(a.store, paper_only=True):
        f = FlumeRunResult(d).flume
        if (f.slope_angle_deg == 60.0 and f.wall_offset_m == 0.0) or f.wall_offset_m == 0.6:
            runs.append(d)
    table = mechanisms_table(runs)
    table.to_csv(a.out, index=False, float_format="%.5g")
    print(f"{len(table)} runs -> {a.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
