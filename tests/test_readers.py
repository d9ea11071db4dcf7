"""The output readers on tiny handwritten files (meshio's habit): what they return, and the
error each malformed file gets -- always a ReadError naming the file, never a bare ValueError
or a silently short table."""

from __future__ import annotations

import numpy as np
import pytest

from liggghts_flume.errors import ReadError
from postproc.readers import (dump_steps, read_ave_time, read_dump_custom, read_dump_local,
                              read_thermo, read_vtk)

def frame(step: int, rows: list[str], columns="id x y z c_ke[1]", count="NUMBER OF ATOMS",
          item="ATOMS") -> str:
    """One frame of a LAMMPS-style dump, written by hand."""
    return (f"ITEM: TIMESTEP\n{step}\nITEM: {count}\n{len(rows)}\nITEM: BOX BOUNDS ff ff ff\n"
            "0 1\n0 1\n0 1\n" + f"ITEM: {item} {columns}\n" + "".join(r + "\n" for r in rows))


CUSTOM = (frame(100, ["1 0.1 0.2 0.3 4.0", "2 0.5 0.6 0.7 5.0"])
          + frame(200, ["1 0.15 0.25 0.35 6.0"]))
LOCAL = frame(5, ["1.5 2.5", "3.5 4.5"], "f_pad[1] f_pad[2]", "NUMBER OF ENTRIES", "ENTRIES")



def write(tmp_path, text, name="dump.txt"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_a_custom_dump_gives_one_row_per_atom_and_frame(tmp_path):
    df = read_dump_custom(write(tmp_path, CUSTOM))
    assert list(df.columns) == ["step", "id", "x", "y", "z", "ke_1"]
    assert df["step"].tolist() == [100, 100, 200]
    np.testing.assert_allclose(df["z"], [0.3, 0.7, 0.35])
    only = read_dump_custom(tmp_path / "dump.txt", steps=[200])
    assert only["step"].tolist() == [200] and only["ke_1"].tolist() == [6.0]
    assert dump_steps(tmp_path / "dump.txt") == [100, 200]


def test_a_frame_without_atoms_and_a_local_dump(tmp_path):
    empty = CUSTOM.replace("NUMBER OF ATOMS\n1\n", "NUMBER OF ATOMS\n0\n").replace(
        "1 0.15 0.25 0.35 6.0\n", "")
    df = read_dump_custom(write(tmp_path, empty))
    assert df["step"].tolist() == [100, 100]
    loc = read_dump_local(write(tmp_path, LOCAL, "local.txt"))
    assert list(loc.columns) == ["step", "pad_1", "pad_2"] and loc["pad_2"].tolist() == [2.5, 4.5]


@pytest.mark.parametrize("case,text,message", [
    ("truncated", CUSTOM[:CUSTOM.rindex("1 0.15")], "frame at step 200 is truncated"),
    ("not a dump", "hello\nworld\n", "no 'ITEM: TIMESTEP' frame"),
    ("columns change", CUSTOM.replace("ITEM: ATOMS id x y z c_ke[1]\n1 0.15",
                                      "ITEM: ATOMS id x y z\n1 0.15"), "columns change at step 200"),
    ("wrong count item", CUSTOM.replace("NUMBER OF ATOMS", "NUMBER OF ENTRIES", 1),
     "expected 'ITEM: NUMBER OF ATOMS' after step 100"),
    ("a word for a number", CUSTOM.replace("0.5 0.6 0.7", "0.5 oops 0.7"), "malformed dump custom"),
    ("a short row", CUSTOM.replace("2 0.5 0.6 0.7 5.0", "2 0.5 0.6 0.7"), "malformed dump custom"),
    ("a bad step", CUSTOM.replace("100", "ten", 1), "malformed dump custom file"),
])
def test_a_malformed_dump_is_a_read_error_naming_the_file(tmp_path, case, text, message):
    path = write(tmp_path, text)
    with pytest.raises(ReadError, match=message) as err:
        read_dump_custom(path)
    assert str(path) in str(err.value)


def test_missing_files_are_read_errors(tmp_path):
    for reader in (read_dump_custom, read_dump_local, read_ave_time, read_thermo, read_vtk):
        with pytest.raises(ReadError, match="no such file"):
            reader(tmp_path / "absent")


def test_a_fix_ave_time_file_and_its_errors(tmp_path):
    good = "# Time-averaged data\n# TimeStep f_wall[1] v_t_release\n10 1.5 0.0\n20 2.5 0.1\n"
    df = read_ave_time(write(tmp_path, good, "f.txt"))
    assert list(df.columns) == ["TimeStep", "wall_1", "t_release"]
    assert df["wall_1"].tolist() == [1.5, 2.5]
    with pytest.raises(ReadError, match="no '# TimeStep"):
        read_ave_time(write(tmp_path, "1 2 3\n", "g.txt"))
    with pytest.raises(ReadError, match="3 columns but the header names 2"):
        read_ave_time(write(tmp_path, "# x\n# TimeStep f_a\n1 2 3\n", "h.txt"))
    with pytest.raises(ReadError, match="malformed fix ave/time rows"):
        read_ave_time(write(tmp_path, "# x\n# TimeStep f_a\n1 2\n3 x\n", "i.txt"))


def test_thermo_blocks_of_a_log(tmp_path):
    log = ("LIGGGHTS (Version LIGGGHTS-PUBLIC 3.8.0)\nStep Atoms v_t\n0 10 0.0\n100 10 0.5\n"
           "Loop time of 1.0\nsetting up\nStep Atoms v_t\n100 10 0.5\n200 9 1.0\nLoop time\n")
    blocks = read_thermo(write(tmp_path, log, "log"))
    assert len(blocks) == 2 and blocks[1]["Atoms"].tolist() == [10.0, 9.0]
    assert list(blocks[0].columns) == ["Step", "Atoms", "v_t"]


def test_an_unreadable_vtk_file_is_a_read_error(tmp_path):
    with pytest.raises(ReadError, match="not a readable VTK file"):
        read_vtk(write(tmp_path, "not vtk at all\n", "x.vtk"))


def test_the_readers_names_of_a_run_s_files_are_the_ones_the_decks_write():
    """postproc.run_files names what the deck templates dump (experiments' FILES, which the
    readers may not import): the two tables cannot drift apart."""
    from liggghts_flume.experiments import flume, heap
    from postproc.run_files import RunFiles

    files = RunFiles("run")
    for table in (flume.FILES, heap.FILES):
        for what, name in table.items():
            if hasattr(RunFiles, what):
                assert getattr(files, what).name == name, what
    assert set(flume.FILES) <= {n for n in dir(RunFiles) if not n.startswith("_")}


def test_a_run_directory_without_a_manifest_is_refused_by_name(tmp_path):
    from postproc.run_files import RunFiles

    with pytest.raises(ReadError, match="no manifest.json"):
        RunFiles(tmp_path).read_manifest()
    (tmp_path / "manifest.json").write_text("{not json")
    with pytest.raises(ReadError, match="not JSON"):
        RunFiles(tmp_path).read_manifest()
