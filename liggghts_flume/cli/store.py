"""``flume store check|clean``: a run store's broken runs and stale .tmp-* entries."""

from __future__ import annotations

from pathlib import Path

from ..errors import FlumeInputError


def add_parser(sub) -> None:
    p = sub.add_parser("store", help="list (check) or remove (clean) broken runs and stale "
                       ".tmp-* entries of a run store")
    p.add_argument("action", choices=("check", "clean"))
    p.add_argument("--store", default="runs", help="the run store (default runs)")
    p.add_argument("--verify", action="store_true",
                   help="re-hash every file (default: where size or mtime changed)")
    p.set_defaults(func=cmd_store)


def cmd_store(a) -> int:
    from ..runstore import clean, scan

    root = Path(a.store)
    if not root.is_dir():
        raise FlumeInputError("--store", a.store, "an existing run store directory")
    entries = scan(root, verify=a.verify)
    bad = [e for e in entries if e.status != "ok"]
    for e in bad:
        print(f"{e.status:10s} {e.name}  {e.detail}")
    counts = {}
    for e in entries:
        counts[e.status] = counts.get(e.status, 0) + 1
    summary = ", ".join(f"{n} {k}" for k, n in sorted(counts.items())) or "empty"
    if a.action == "clean":
        removed = clean(root, entries)
        print(f"{root}: {summary}; removed {len(removed)} (runs in progress and finished runs "
              "are kept)")
        return 0
    n_removable = sum(e.removable for e in entries)
    print(f"{root}: {summary}" + (f"; flume store clean removes {n_removable}" if n_removable
                                  else ""))
    return 1 if n_removable else 0
