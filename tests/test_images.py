"""Figures and the render compared against a small committed image cache with a tolerance
(pyvista's habit, tests/image_cache/): a broken figure or render fails here.

The cache is made on purpose, never by a passing test: ``LIGGGHTS_FLUME_RESET_IMAGES=1 pytest
tests/test_images.py`` rewrites it (then look at the images before committing them)."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.testing.compare import calculate_rms, compare_images
from PIL import Image

from postproc.figures import plot_force_history, plot_pad_map
from postproc.sensor import TactileSensor

CACHE = Path(__file__).resolve().parent / "image_cache"
RESET = os.environ.get("LIGGGHTS_FLUME_RESET_IMAGES") == "1"
# RMS colour difference allowed (0-255): fonts' anti-aliasing and software EGL vary a little
# between library builds; a missing curve, a wrong colour map or a blank render is far above it
TOL = {"force_curve": 6.0, "pad_map": 6.0, "render": 12.0}


def check_image(name: str, actual: Path) -> None:
    expected = CACHE / f"{name}.png"
    if RESET:
        CACHE.mkdir(exist_ok=True)
        expected.write_bytes(Path(actual).read_bytes())
    assert expected.exists(), (f"{expected} is missing: make it with "
                               "LIGGGHTS_FLUME_RESET_IMAGES=1 pytest tests/test_images.py")
    diff = compare_images(str(expected), str(actual), tol=TOL[name])
    assert diff is None, diff
    # the tolerance discriminates: a blank image of the same size is far outside it
    ref = np.asarray(Image.open(expected).convert("RGB")).astype(float)
    blank = np.full_like(ref, 255.0)
    assert calculate_rms(ref, blank) > 3 * TOL[name]


def test_force_curve(tmp_path):
    t = np.arange(1, 20001) / 20000.0                     # 1 s of a 20 kHz box-car series
    raw = 80.0 * np.exp(-((t - 0.42) / 0.004) ** 2) + 25.0 * np.exp(-((t - 0.6) / 0.05) ** 2)
    sensed = TactileSensor().sense(t, raw)
    out = plot_force_history(t, raw, sensed, tmp_path / "force.png", title="test pulse",
                             measured=(30.0, 5.0), raw_rate_hz=20000.0)
    check_image("force_curve", out)


def test_pad_map(tmp_path):
    n = 8
    u, v = np.meshgrid(np.linspace(-1, 1, n), np.linspace(0, 1, n), indexing="ij")
    force = (40.0 * np.exp(-(u ** 2 + (v - 0.2) ** 2) / 0.1)).ravel()
    area = np.full(n * n, (0.6 / n) * (0.3 / n))
    out = plot_pad_map(force, area, n, 0.6, 0.3, tmp_path / "pad.png", title="test load",
                       capacity_pa=345e3)
    check_image("pad_map", out)


def test_render(tmp_path):
    from liggghts_flume.geometry import Flume
    from postproc.render import render_frame

    Flume(bed="smooth").write_stl(tmp_path / "meshes")
    rng = np.random.default_rng(3)
    k = 40
    frame = pd.DataFrame({"x": rng.uniform(0.2, 0.5, k), "y": rng.uniform(-0.2, 0.2, k),
                          "z": rng.uniform(0.6, 0.8, k), "vx": rng.uniform(0, 3, k),
                          "vy": np.zeros(k), "vz": rng.uniform(-1, 0, k),
                          "radius": rng.uniform(0.015, 0.03, k)})
    out = render_frame(tmp_path, frame, tmp_path / "render.png", title="test frame",
                       window_size=(700, 450))
    check_image("render", out)
