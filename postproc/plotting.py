"""Where plotting starts: the matplotlib backend and pyvista's off-screen rendering are set
here, when a figure or a render is made, never when a module is imported (importing postproc
changes nothing of the caller's matplotlib or environment)."""

from __future__ import annotations

import os


def pyplot():
    """``matplotlib.pyplot`` on the non-interactive Agg backend (figures are written to files,
    never shown), set now: the first figure a function makes."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def pyvista():
    """``pyvista`` rendering off screen with EGL (no display needed), set now: the first
    render a function makes.  A variable the caller set already is kept."""
    os.environ.setdefault("PYVISTA_OFF_SCREEN", "true")
    os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")
    import pyvista as pv

    pv.OFF_SCREEN = True
    return pv
