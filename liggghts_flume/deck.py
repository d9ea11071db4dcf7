"""Deck text from the Jinja2 templates in ``inputs/templates`` (each LIGGGHTS keyword
sequence is written once there, in ``common.j2``)."""

from __future__ import annotations

import hashlib
from functools import lru_cache
from pathlib import Path

import jinja2

from . import __version__
from .errors import FlumeInputError
from .paths import data_path

TEMPLATE_DIR = data_path("templates")


@lru_cache(maxsize=1)
def _environment() -> jinja2.Environment:
    return jinja2.Environment(loader=jinja2.FileSystemLoader(TEMPLATE_DIR),
                              undefined=jinja2.StrictUndefined, keep_trailing_newline=True,
                              trim_blocks=False, lstrip_blocks=False)


def render(template: str, **context) -> str:
    """Render ``inputs/templates/<template>``; a missing context value is an error."""
    text = _environment().get_template(template).render(version=__version__, **context)
    # Collapse the blank lines that template control blocks leave behind.
    lines, blank = [], False
    for line in text.splitlines():
        if not line.strip():
            if not blank:
                lines.append("")
            blank = True
        else:
            lines.append(line.rstrip())
            blank = False
    return "\n".join(lines).strip() + "\n"


PACKAGE_DIR = Path(__file__).resolve().parent
# What each experiment's inputs are made of (templates, then the package's modules that write
# them): a change to any of these re-runs that experiment's runs, and nothing else does.  The
# stones (rocks/) and the contact (contact.py) are written by every experiment; the heap test
# takes the drop test's meshes and the flume's cluster insertion.
INPUT_SOURCES = {
    "flume": ("templates/common.j2", "templates/flume-settle.in.j2", "templates/flume.in.j2",
              "geometry/*.py", "rocks/*.py",
              "contact.py", "deck.py", "scenario.py", "experiments/flume.py"),
    "drop": ("templates/common.j2", "templates/drop.in.j2", "geometry/mesh2d.py",
             "geometry/meshes.py", "rocks/*.py", "contact.py", "deck.py", "experiments/drop.py"),
    "heap": ("templates/common.j2", "templates/heap.in.j2", "geometry/*.py", "rocks/*.py",
             "contact.py", "deck.py", "scenario.py", "experiments/flume.py",
             "experiments/drop.py", "experiments/heap.py"),
}


def source_files(experiment: str) -> list[Path]:
    """The files ``templates_digest(experiment)`` hashes, in the order it hashes them."""
    if experiment not in INPUT_SOURCES:
        raise FlumeInputError("experiment", experiment, "one of " + ", ".join(INPUT_SOURCES))
    files = []
    for pattern in INPUT_SOURCES[experiment]:
        base, _, rest = pattern.partition("/")
        found = (sorted(TEMPLATE_DIR.glob(rest)) if base == "templates"
                 else sorted(PACKAGE_DIR.glob(pattern)))
        if not found:
            raise FlumeInputError("INPUT_SOURCES", pattern, "a pattern that names a file")
        files += found
    return files


@lru_cache(maxsize=None)
def templates_digest(experiment: str) -> str:
    """Hash of ``experiment``'s deck templates and of the code that writes its inputs: part
    of each of its run keys, so a changed deck (or mesh, stone or contact code) is re-run."""
    h = hashlib.sha256()
    for path in source_files(experiment):
        h.update(path.name.encode() + b"\0" + path.read_bytes())
    return h.hexdigest()[:16]


def fmt(x: float) -> str:
    """Numbers for decks: full precision, no numpy repr."""
    return f"{float(x):.10g}"


def contact_context(contact, dt: float, surfaces: tuple[str, ...] = ("flume",)) -> dict:
    """The ``materials`` / ``meshes`` macro values of a ContactModel: one material per
    surface kind (atom types 2, 3, ... in ``surfaces`` order)."""
    from .contact import EPSD3_DAMPING_RATIO, EPSD3_STIFFNESS

    return dict(youngs_types=[fmt(y) for y in contact.youngs_by_surface(surfaces)],
                poisson=fmt(contact.poisson_ratio), law=contact.normal_law,
                rolling_model=contact.rolling_model,
                epsd3_stiffness=fmt(EPSD3_STIFFNESS), epsd3_damping=fmt(EPSD3_DAMPING_RATIO),
                e=fmt(contact.restitution_input),
                surfaces=[{"name": s["name"], "e": fmt(s["e"]), "mu": fmt(s["mu"])}
                          for s in contact.surfaces(surfaces)],
                mu=fmt(contact.friction),
                v_char=fmt(contact.characteristic_velocity_m_s),
                rolling=fmt(contact.rolling_friction) if contact.rolling_friction > 0 else "",
                limit_force="on" if contact.no_tension else "off", dt=fmt(dt))


def is_prime(n: int) -> bool:
    if n < 2:
        return False
    if n % 2 == 0:
        return n == 2
    f = 3
    while f * f <= n:
        if n % f == 0:
            return False
        f += 2
    return True


def prime_seed(*parts: int) -> int:
    """A prime > 10000 (LIGGGHTS requires it) derived deterministically from integers.

    Distinct inputs give well-separated starting points, so different templates and
    insertions get different seeds.
    """
    digest = hashlib.sha256(",".join(str(int(p)) for p in parts).encode()).digest()
    n = 100003 + int.from_bytes(digest[:4], "big") % 900_000_000
    while not is_prime(n):
        n += 1
    return n
