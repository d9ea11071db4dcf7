"""The files of a run directory, named once (the reading room's base).

The deck templates write them (``liggghts_flume/inputs/templates``), the runner and the run
store add the log and the manifest; everything that reads a run directory asks
:class:`RunFiles` for a file by what it holds, instead of retyping its name.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

from liggghts_flume.errors import ReadError

MANIFEST = "manifest.json"          # the run store's record: key, parameters, files, hashes
LOG = "log.liggghts"                # LIGGGHTS' own log


@dataclass(frozen=True)
class RunFiles:
    """The files of the run directory ``path``, by what they hold."""

    path: Path

    def __post_init__(self):
        object.__setattr__(self, "path", Path(self.path))

    @property
    def manifest(self) -> Path:
        return self.path / MANIFEST

    @property
    def log(self) -> Path:
        return self.path / LOG

    @property
    def parts(self) -> Path:
        """The meshes' order, normals and the pads' cell layout (flume runs)."""
        return self.path / "parts.json"

    @property
    def forces(self) -> Path:
        """Every mesh's force series (``fix ave/time``)."""
        return self.path / "forces.txt"

    @property
    def contacts(self) -> Path:
        """The pad contact snapshots (``dump local``: point, ids, force)."""
        return self.path / "contacts.txt"

    @property
    def bodies(self) -> Path:
        """The clumps' centre-of-mass dump (multisphere runs)."""
        return self.path / "bodies.txt"

    @property
    def particles(self) -> Path:
        """The spheres' dump over the run."""
        return self.path / "particles.txt"

    @property
    def final_particles(self) -> Path:
        """The spheres at the run's end (heap, drop and the flume's statics)."""
        return self.path / "final_particles.txt"

    @property
    def final_walls(self) -> Path:
        """Stone-mesh contacts at the run's end."""
        return self.path / "final_walls.txt"

    @property
    def final_pairs(self) -> Path:
        """Stone-stone contacts at the run's end."""
        return self.path / "final_pairs.txt"

    def read_manifest(self) -> dict:
        """The manifest as a dict; ReadError naming the directory if it is missing or bad."""
        try:
            return json.loads(self.manifest.read_text())
        except FileNotFoundError:
            raise ReadError(f"{self.path}: no {MANIFEST}; not a finished run directory") from None
        except (json.JSONDecodeError, UnicodeDecodeError) as exc:
            raise ReadError(f"{self.manifest}: not JSON ({exc})") from None
