"""The layering (issue 12, item 2), written as import-linter contracts in pyproject.toml and
checked here, so every test run (and CI) enforces it: no module imports a layer above its
own, contact/geometry/rocks import nothing of the runs, postproc never imports the runner."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent


def test_import_linter_contracts_are_kept():
    lint = Path(sys.executable).parent / "lint-imports"
    assert lint.exists(), "import-linter is a test dependency: pip install -e '.[test]'"
    out = subprocess.run([str(lint), "--no-cache", "--no-logo"], cwd=REPO, capture_output=True,
                         text=True, timeout=300)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-2000:]
    assert "3 kept, 0 broken" in out.stdout, out.stdout[-2000:]


def test_contact_imports_only_the_validators_and_constants():
    tree = ast.parse((REPO / "liggghts_flume" / "contact.py").read_text())
    project = {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.level}
    assert project == {"constants", "errors"}


def test_every_postproc_module_is_in_one_of_its_three_rooms():
    """postproc's reading, analysis and figures are layers of the one contract: a module that
    is in none of them would escape it."""
    import tomllib

    cfg = tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["importlinter"]
    layers = next(c for c in cfg["contracts"] if c["id"] == "layers")["layers"]
    rooms = [{m.strip().removeprefix("postproc.") for m in layer.split(":")}
             for layer in layers if layer.startswith("postproc.")]
    assert len(rooms) == 3
    modules = {p.stem for p in (REPO / "postproc").glob("*.py") if p.stem != "__init__"}
    placed = set().union(*rooms)
    assert modules == placed, (sorted(modules - placed), sorted(placed - modules))
