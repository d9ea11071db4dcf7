"""A real package (issue 12, item 3): the wheel holds every subpackage and the package data
(deck templates, measured tables, calibration files, models), and a non-editable install
works away from the source tree.  No LIGGGHTS: ``flume --help`` and ``flume deck`` (which
reads the templates and the calibration file and writes a deck) are what is run."""

from __future__ import annotations

import shutil
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent

pytestmark = pytest.mark.slow        # a wheel build and a venv: about a minute


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    """The wheel, built from a copy of the sources (the build writes build/ and egg-info)."""
    src = tmp_path_factory.mktemp("src")
    for name in ("liggghts_flume", "postproc"):
        shutil.copytree(REPO / name, src / name,
                        ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
    for name in ("pyproject.toml", "README.md"):
        shutil.copy(REPO / name, src / name)
    out = tmp_path_factory.mktemp("dist")
    subprocess.run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "-w", str(out),
                    str(src)], check=True, capture_output=True, text=True)
    (whl,) = out.glob("liggghts_flume-*.whl")
    return whl


def test_the_wheel_holds_every_subpackage_and_the_data(wheel):
    names = set(zipfile.ZipFile(wheel).namelist())
    packages = sorted(str(p.parent.relative_to(REPO)) for p in REPO.glob("liggghts_flume/**/__init__.py"))
    packages += ["postproc"]
    for pkg in packages:
        assert f"{pkg}/__init__.py" in names, pkg
    data = [str(p.relative_to(REPO)) for pattern in ("*.toml", "templates/*.j2", "measured/*.csv",
                                                     "models/*.toml")
            for p in (REPO / "liggghts_flume" / "inputs").glob(pattern)]
    assert len(data) >= 13
    for f in data:
        assert f in names, f


def test_a_non_editable_install_runs_flume_away_from_the_sources(wheel, tmp_path):
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    py = venv / "bin" / "python"
    subprocess.run([str(py), "-m", "pip", "install", "-q", "--no-deps", "--no-index", str(wheel)],
                   check=True, capture_output=True, text=True)
    # the dependencies: this environment's site-packages, after the wheel's own (a .pth file
    # adds the folder only: the editable install's finder there is not loaded)
    site = subprocess.run([str(py), "-c", "import sysconfig; print(sysconfig.get_path('purelib'))"],
                          check=True, capture_output=True, text=True).stdout.strip()
    (Path(site) / "zz_deps.pth").write_text(sysconfig.get_path("purelib") + "\n")
    work = tmp_path / "work"
    work.mkdir()

    def flume(*args):
        return subprocess.run([str(venv / "bin" / "flume"), *args], cwd=work, capture_output=True,
                              text=True, timeout=600)

    where = subprocess.run([str(py), "-c", "import liggghts_flume; print(liggghts_flume.__file__)"],
                           cwd=work, check=True, capture_output=True, text=True).stdout
    assert where.startswith(site), where                     # the installed copy, not the repo
    help_ = flume("--help")
    assert help_.returncode == 0, help_.stderr
    assert "flume deck" in help_.stdout and "campaign" in help_.stdout
    deck = flume("deck", "--shape", "spheres", "--out", "deck")
    assert deck.returncode == 0, deck.stderr
    text = (work / "deck" / "in.liggghts").read_text()
    assert "fix" in text and "coefficientRestitution" in text            # a template rendered
    assert "inputs/calibrated.toml [spheres]" in deck.stdout              # the packaged file
    assert sorted(p.name for p in work.iterdir()) == ["deck"]             # nothing else written
