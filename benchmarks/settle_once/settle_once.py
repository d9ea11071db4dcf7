"""Settle once, release many: can Debian's LIGGGHTS continue a flume run from a saved settled
state exactly?  (issue 14 item 1, a study; docs/settle-once.md has the findings.)

    python benchmarks/settle_once/settle_once.py RUN_DIR OUT_DIR [--variants U,W,S,R,...]

RUN_DIR is a finished flume run (its in.liggghts, meshes/ and templates/); OUT_DIR gets one
directory per deck variant, each run with /usr/bin/liggghts:

  U   the run's own deck, uninterrupted, with high-precision probes added after the settling
  W   U plus ``write_restart`` at the split (does writing a restart perturb the run?)
  S   the deck up to the split (FLUME_SETTLED), then ``write_restart`` -- the settling alone
  R   ``read_restart`` of S's file, the per-run set-up re-declared (materials, pair, meshes,
      wall, multisphere fix, computes), then the release part of the deck unchanged
  Rt  R, also re-declaring the clump templates (fix particletemplate/multisphere)
  Sd  the settling, then ``write_data``;  D: ``read_data`` of it + the set-up + the release
  S5  the settling with only the release box's meshes (bed sheet sidewalls box door);
  R5  a release from S5's restart declaring every mesh (the downstream ones new: from STL)
  U@other, R@other, R5@other   U, R, R5 with the meshes of --other DIR (another wall offset;
      its deck is the same but for the title): R@other shows that a mesh in the restart keeps
      the restart's geometry, R5@other that one settled state serves every offset exactly

Each *@other variant is compared with U@other; the others with U (OUT_DIR/result.json).
The study case and its decks: case.toml and decks.py next to this file.

The probes (identical in every variant, added at the start of the release): a per-sphere dump
of id, body, position, velocity, angular velocity every 274 steps at %.17g, and a per-step
print of the wall pad's force at %.20g.  ``compare`` reads them and writes OUT_DIR/result.json.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import resource
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

SPLIT = 'print           "FLUME_SETTLED'
RELEASE = "# Release: t = 0 when the door starts to open"
PROBES = """
# --- settle-once probes (identical in every variant) ---
dump            hp all custom 274 hp.txt id {body} x y z vx vy vz omegax omegay omegaz
dump_modify     hp sort id format "%d %d %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g"
fix             hpf all print 1 "$(step) $(f_wall_pad[1]) $(f_wall_pad[2]) $(f_wall_pad[3]) $(atoms)" file hpforce.txt screen no
"""
# set-up commands a deck read from a restart declares again (the restart keeps atoms, box,
# units, atom style, time step, groups and the per-atom/global state of fixes of the same ID)
REDECLARE = re.compile(r"^(newton|communicate|hard_particles|neighbor|neigh_modify|timestep|pair_style|"
                       r"pair_coeff|thermo |thermo_modify|fix\s+m\d+ |fix\s+gravity |"
                       r"fix\s+\S+\s+all\s+mesh/surface|fix\s+walls |fix\s+ms |fix\s+integrate |"
                       r"compute\s+(contacts|pairs|vmax|ke) |variable\s+speed )")
TEMPLATE = re.compile(r"^fix\s+(pts|pdd)\d+ ")


def _split(deck: str) -> tuple[list[str], list[str]]:
    lines = deck.splitlines()
    i = next(k for k, l in enumerate(lines) if l.startswith(SPLIT))
    j = next(k for k, l in enumerate(lines) if l.startswith(RELEASE))
    return lines[:i + 1], lines[j:]


BOX_MESHES = ("bed", "sheet", "sidewalls", "box", "door")


def _box_only(pre: list[str]) -> list[str]:
    """``pre`` with only the release box's meshes and the wall fix over them."""
    out = []
    for l in pre:
        m = re.match(r"^fix\s+(\S+)\s+all\s+mesh/surface", l)
        if m and m.group(1) not in BOX_MESHES:
            continue
        if l.startswith("fix             walls "):
            l = re.sub(r"mesh n_meshes \d+ meshes .*? limitForce",
                       f"mesh n_meshes {len(BOX_MESHES)} meshes {' '.join(BOX_MESHES)} limitForce", l)
        out.append(l)
    return out


def _with_probes(post: list[str], multisphere: bool) -> list[str]:
    # after the door's move/mesh fix (f_wall_pad exists from the start)
    k = next(i for i, l in enumerate(post) if l.startswith("fix             opendoor"))
    body = "mol" if multisphere else "id"        # a sphere is its own body
    return post[:k + 1] + PROBES.format(body=body).splitlines() + post[k + 1:]


def decks(deck: str) -> dict[str, str]:
    pre, post = _split(deck)
    middle = deck.splitlines()[len(pre):deck.splitlines().index(post[0])]
    post = _with_probes(post, any(l.startswith("fix             ms ") for l in pre))
    setup = [l for l in pre if REDECLARE.match(l)]
    templates = [l for l in pre if TEMPLATE.match(l)]
    # in the set-up, the templates come before ``fix ms`` (as in the original deck)
    ims = next(i for i, l in enumerate(setup) if l.startswith(("fix             ms ",
                                                                "fix             integrate ")))
    restart_head = ["atom_modify     map array", "read_restart    ../S/settled.restart"]
    head = pre[:next(i for i, l in enumerate(pre) if l.startswith("region          domain"))]
    release_vars = ["variable        t_release equal 0.0"]
    out = {
        "U": pre + middle + post,
        "W": pre + ["write_restart   settled_w.restart"] + middle + post,
        "S": pre + ["write_restart   settled.restart"],
        "R": restart_head + setup + release_vars + post,
        "Rt": restart_head + setup[:ims] + templates + setup[ims:] + release_vars + post,
        "D": head + ["read_data       ../Sd/settled.data"] + setup + release_vars + post,
        "Sd": pre + ["write_data      settled.data"],
        # the settling with only the release box's meshes (the same at every wall offset) ...
        "S5": _box_only(pre) + ["write_restart   settled5.restart"],
        # ... and a release from it: the offset's own meshes are new to the restart (read
        # from their STL files), the box's are restored from it
        "R5": [restart_head[0], "read_restart    ../S5/settled5.restart"] + setup + release_vars
              + post,
    }
    # at another wall offset (--other DIR: its meshes): the same decks, other STL files
    for v in ("U", "R", "R5"):
        out[v + "@other"] = out[v]
    return {k: "\n".join(v) + "\n" for k, v in out.items()}


def run(variant: str, text: str, run_dir: Path, out: Path) -> dict:
    d = out / variant.replace("@", "_at_")
    d.mkdir(parents=True, exist_ok=True)
    for sub in ("meshes", "templates"):
        link = d / sub
        if not link.exists():
            link.symlink_to((run_dir / sub).resolve())
    (d / "in.liggghts").write_text(text)
    t0, c0 = time.monotonic(), resource.getrusage(resource.RUSAGE_CHILDREN)
    p = subprocess.run(["stdbuf", "-o0", "liggghts", "-in", "in.liggghts", "-log", "log.liggghts"],
                       cwd=d, capture_output=True, text=True)
    wall = time.monotonic() - t0
    c1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (c1.ru_utime - c0.ru_utime) + (c1.ru_stime - c0.ru_stime)   # load-independent
    (d / "screen.txt").write_text(p.stdout + p.stderr)
    errors = [l for l in (p.stdout + p.stderr).splitlines() if "ERROR" in l]
    loop = [float(m.group(1)) for m in re.finditer(r"Loop time of ([0-9.e+-]+)", p.stdout)]
    return {"rc": p.returncode, "wallclock_s": round(wall, 2), "loop_s": round(sum(loop), 2),
            "cpu_s": round(cpu, 2),
            "errors": errors[:5]}


def _hp(path: Path) -> dict[int, np.ndarray]:
    """step -> rows (id, mol, x, y, z, vx, vy, vz, wx, wy, wz) sorted by id."""
    out, lines, i = {}, path.read_text().splitlines(), 0
    while i < len(lines):
        if lines[i].startswith("ITEM: TIMESTEP"):
            step, n = int(lines[i + 1]), int(lines[i + 3])
            rows = np.array([[float(v) for v in l.split()] for l in lines[i + 9:i + 9 + n]])
            out[step] = rows.reshape(n, 11)
            i += 9 + n
        else:
            i += 1
    return out


def _force(path: Path) -> dict[int, np.ndarray]:
    out = {}
    for l in path.read_text().splitlines():
        if l.strip() and not l.startswith("#"):
            v = [float(x) for x in l.split()]
            out[int(v[0])] = np.array(v[1:])
    return out


def _first_contact(force: dict[int, np.ndarray]) -> int | None:
    """The first step with a force on the wall pad (the per-step probe)."""
    return next((s for s in sorted(force) if np.any(force[s][:3] != 0.0)), None)


def compare(a: Path, b: Path) -> dict:
    ha, hb = _hp(a / "hp.txt"), _hp(b / "hp.txt")
    fa, fb = _force(a / "hpforce.txt"), _force(b / "hpforce.txt")
    steps = sorted(set(ha) & set(hb))
    pos = [float(np.abs(ha[s][:, 2:5] - hb[s][:, 2:5]).max()) if ha[s].shape == hb[s].shape
           else float("inf") for s in steps]
    same_ids = all(ha[s].shape == hb[s].shape and (ha[s][:, :2] == hb[s][:, :2]).all()
                   for s in steps)
    fsteps = sorted(set(fa) & set(fb))
    fdiff = np.array([np.abs(fa[s][:3] - fb[s][:3]).max() for s in fsteps])
    ident = [s for s, d in zip(fsteps, fdiff) if d == 0.0]
    first_diff = next((s for s, d in zip(fsteps, fdiff) if d != 0.0), None)
    peak = lambda f: max(abs(v[0]) for v in f.values())
    return {
        "probe_steps": len(steps), "first_probe_step": steps[0] if steps else None,
        "same_sphere_ids_and_bodies": bool(same_ids),
        "n_spheres": int(ha[steps[0]].shape[0]) if steps else 0,
        "n_bodies": int(len(np.unique(ha[steps[0]][:, 1]))) if steps else 0,
        "max_pos_diff_m_at_split": pos[0] if pos else None,
        "max_pos_diff_m_over_time": [(s, p) for s, p in zip(steps, pos)][:: max(1, len(steps) // 12)],
        "max_pos_diff_m_end": pos[-1] if pos else None,
        "force_steps": len(fsteps), "force_steps_identical": len(ident),
        "first_force_step_differing": first_diff,
        "wall_pad_peak_fx_N": [peak(fa), peak(fb)],
        "first_wall_pad_contact_step": [_first_contact(fa), _first_contact(fb)],
    }


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("run_dir", type=Path)
    p.add_argument("out", type=Path)
    p.add_argument("--variants", default="U,W,S,R")
    p.add_argument("--compare-only", action="store_true")
    p.add_argument("--other", type=Path, default=None,
                   help="a deck directory at another wall offset (meshes/ for the *@other variants)")
    a = p.parse_args(argv)
    texts = decks((a.run_dir / "in.liggghts").read_text())
    res_path = a.out / "result.json"
    result = json.loads(res_path.read_text()) if res_path.exists() else {"runs": {}, "vs_U": {}}
    for v in a.variants.split(","):
        src = a.other if v.endswith("@other") else a.run_dir
        d = a.out / v.replace("@", "_at_")
        ref = a.out / ("U_at_other" if v.endswith("@other") else "U")
        if not a.compare_only:
            result["runs"][v] = run(v, texts[v], src, a.out)
            print(v, result["runs"][v], flush=True)
        if d != ref and (d / "hp.txt").exists() and (ref / "hp.txt").exists():
            result["vs_U"][v] = compare(ref, d)
            print(v, "vs", ref.name, json.dumps(result["vs_U"][v]), flush=True)
        if v.endswith("@other") and v != "U@other" and (d / "hp.txt").exists() \
                and (a.out / "U" / "hp.txt").exists():
            result["vs_U"][v + " vs U(this offset)"] = compare(a.out / "U", d)
    a.out.mkdir(parents=True, exist_ok=True)
    res_path.write_text(json.dumps(result, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
