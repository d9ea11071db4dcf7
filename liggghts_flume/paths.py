"""Where the package's data lives: the deck templates, the measured tables, the calibration
files and the adopted models, in ``liggghts_flume/inputs/`` (the repository's ``inputs/`` is a
link to it).  Found with :mod:`importlib.resources`, so an installed wheel finds them as an
editable install does; nothing here reads the source tree by a path of its own."""

from __future__ import annotations

from importlib.resources import files
from pathlib import Path


def data_path(*parts: str) -> Path:
    """The file or folder ``inputs/<parts>`` of the installed package, as a filesystem path
    (pip installs a package as a folder, never as a zip, so the resource is a real file)."""
    return Path(str(files("liggghts_flume").joinpath("inputs", *parts)))
