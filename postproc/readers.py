"""Readers for LIGGGHTS output: ``fix ave/time`` series, ``dump local`` / ``dump custom``
frames, thermo blocks in the log, and legacy-VTK mesh or particle dumps.

Column names always come from the files' own headers.  Units are those of the deck (SI).
"""

from __future__ import annotations

import io
import re
from pathlib import Path

import numpy as np
import pandas as pd

from liggghts_flume.errors import ReadError


def _clean(name: str) -> str:
    """'f_wall_pad[1]' -> 'wall_pad_1', 'v_t_release' -> 't_release', 'c_b_x[2]' -> 'b_x_2'."""
    name = re.sub(r"^[cfv]_", "", name)
    return re.sub(r"\[(\d+)\]", r"_\1", name)


def read_ave_time(path: Path | str) -> pd.DataFrame:
    """A ``fix ave/time`` file: two '#' header lines, the second naming the columns."""
    path = Path(path)
    if not path.exists():
        raise ReadError(f"{path}: no such file (fix ave/time output)")
    header = None
    with open(path) as f:
        for _ in range(3):
            line = f.readline()
            if line.startswith("# TimeStep"):
                header = line[1:].split()
                break
    if header is None:
        raise ReadError(f"{path}: no '# TimeStep ...' header line; not a fix ave/time file")
    try:
        data = np.loadtxt(path, comments="#", ndmin=2)
    except ValueError as err:                  # a row that is not numbers, or is cut short
        raise ReadError(f"{path}: malformed fix ave/time rows ({err})") from None
    if data.size and data.shape[1] != len(header):
        raise ReadError(f"{path}: {data.shape[1]} columns but the header names {len(header)}")
    return pd.DataFrame(data.reshape(-1, len(header)), columns=[_clean(h) for h in header])


def _frames(path: Path, count_item: str, rows_item: str):
    """Yield (timestep, column names, text block, rows) for each frame of a LAMMPS-style dump."""
    lines = path.read_text().split("\n")
    i, n_lines = 0, len(lines)
    while i < n_lines:
        if not lines[i].startswith("ITEM: TIMESTEP"):
            i += 1
            continue
        step = int(lines[i + 1])
        if not lines[i + 2].startswith(f"ITEM: {count_item}"):
            raise ReadError(f"{path}: expected 'ITEM: {count_item}' after step {step}")
        n = int(lines[i + 3])
        j = i + 4
        while not lines[j].startswith(f"ITEM: {rows_item}"):
            j += 1
        columns = lines[j][len(f"ITEM: {rows_item}"):].split()
        rows = lines[j + 1:j + 1 + n]
        if len(rows) < n or not all(r.strip() for r in rows):   # a cut-off last frame
            raise ReadError(f"{path}: frame at step {step} is truncated "
                            f"({sum(1 for r in rows if r.strip())} of {n} rows)")
        yield step, columns, "\n".join(rows) + "\n", n
        i = j + 1 + n


def _read_dump(path: Path | str, count_item: str, rows_item: str, what: str,
               steps=None) -> pd.DataFrame:
    path = Path(path)
    wanted = None if steps is None else {int(s) for s in steps}
    if not path.exists():
        raise ReadError(f"{path}: no such file ({what})")
    blocks, steps, columns = [], [], None
    try:
        for step, cols, block, n in _frames(path, count_item, rows_item):
            if columns is None:
                columns = cols
            elif cols != columns:
                raise ReadError(f"{path}: columns change at step {step}: {cols} vs {columns}")
            if n and (wanted is None or step in wanted):
                blocks.append(block)
                steps.append(np.full(n, step, dtype=np.int64))
    except ReadError:
        raise
    except (ValueError, IndexError) as err:  # a truncated or foreign file
        raise ReadError(f"{path}: malformed {what} ({err})") from None
    if columns is None:
        raise ReadError(f"{path}: no 'ITEM: TIMESTEP' frame; not a {what}")
    names = [_clean(c) for c in columns]
    if not blocks:
        return pd.DataFrame({"step": np.array([], dtype=np.int64),
                             **{c: np.array([]) for c in names}})
    try:
        data = np.loadtxt(io.StringIO("".join(blocks)), ndmin=2)
    except ValueError as err:                  # a row that is not numbers, or is cut short
        raise ReadError(f"{path}: malformed {what} rows ({err})") from None
    if data.shape[1] != len(names):
        raise ReadError(f"{path}: {data.shape[1]} values a row but the header names "
                        f"{len(names)} columns")
    df = pd.DataFrame(data, columns=names)
    df.insert(0, "step", np.concatenate(steps))
    return df


def read_dump_local(path: Path | str) -> pd.DataFrame:
    """All frames of a ``dump local`` file, one row per entry, with a ``step`` column."""
    return _read_dump(path, "NUMBER OF ENTRIES", "ENTRIES", "dump local file")


# ``compute wall/gran/local`` dumps: 'id force' (runs before 2026-12-21) or the contact point
# first ('pos id force', of which the deck dumps the point, the ids and the force)
WALL_CONTACT_COLUMNS = {
    6: ["mesh", "triangle", "atom", "fx", "fy", "fz"],
    9: ["px", "py", "pz", "mesh", "triangle", "atom", "fx", "fy", "fz"],
}


def read_wall_contacts(path: Path | str) -> pd.DataFrame:
    """A dump of wall contacts: step, [contact point px py pz (m),] mesh, triangle, atom and
    the force on the stone fx fy fz (N)."""
    df = read_dump_local(path)
    n = df.shape[1] - 1
    if n not in WALL_CONTACT_COLUMNS:
        raise ReadError(f"{path}: {n} columns a contact; a wall contact dump has "
                        f"{' or '.join(map(str, WALL_CONTACT_COLUMNS))}")
    df.columns = ["step"] + WALL_CONTACT_COLUMNS[n]
    return df


def read_dump_custom(path: Path | str, steps=None) -> pd.DataFrame:
    """The frames of a ``dump custom`` file (all, or those at ``steps``), one row per atom,
    with a ``step`` column."""
    return _read_dump(path, "NUMBER OF ATOMS", "ATOMS", "dump custom file", steps)


def dump_steps(path: Path | str) -> list[int]:
    """The timesteps of a dump's frames, without parsing its rows."""
    text = Path(path).read_text()
    return [int(m.group(1)) for m in re.finditer(r"ITEM: TIMESTEP\n(\d+)", text)]


def read_thermo(log: Path | str) -> list[pd.DataFrame]:
    """Thermo blocks of a LIGGGHTS log, one DataFrame per ``run`` (headers drop c_/f_/v_)."""
    log = Path(log)
    if not log.exists():
        raise ReadError(f"{log}: no such file (LIGGGHTS log)")
    blocks, cols, rows = [], None, []
    for line in log.read_text(errors="replace").splitlines():
        words = line.split()
        if words[:1] == ["Step"]:
            cols, rows = words, []
            continue
        if cols is not None:
            if len(words) == len(cols) and re.fullmatch(r"\d+", words[0]):
                rows.append([float(w) for w in words])
                continue
            if rows:
                blocks.append(pd.DataFrame(rows, columns=cols))
            cols, rows = None, []
    if cols is not None and rows:
        blocks.append(pd.DataFrame(rows, columns=cols))
    return blocks


def read_vtk(path: Path | str):
    """A legacy VTK file written by LIGGGHTS (``dump mesh/vtk``, ``dump custom/vtk``).

    pyvista reads these; meshio 5.3 does not (it calls ``sys.exit`` on them).
    """
    import pyvista as pv

    path = Path(path)
    if not path.exists():
        raise ReadError(f"{path}: no such file (VTK)")
    try:
        return pv.read(path)
    except (ValueError, TypeError, KeyError, IndexError, AttributeError, OSError,
            RuntimeError) as err:      # what pyvista/VTK raise for an unreadable file
        raise ReadError(f"{path}: not a readable VTK file ({err})") from err
