"""The project's error family.

Every error subclasses a built-in so callers can catch ``ValueError`` or
``RuntimeError`` without knowing this module.
"""

from __future__ import annotations

import math
from pathlib import Path


class FlumeError(Exception):
    """Base of every error the project raises on purpose (bad input, unreadable file, failed
    solver run).  The CLI prints its message as one line; any other exception is a bug."""


class FlumeInputError(FlumeError, ValueError):
    """A parameter is out of its allowed range or malformed.

    The message names the parameter, the value given and what is allowed.
    """

    def __init__(self, parameter: str, value, allowed: str):
        self.parameter = parameter
        self.value = value
        self.allowed = allowed
        super().__init__(f"{parameter}={value!r} is not allowed: {allowed}")


class ReadError(FlumeError, ValueError):
    """An output or data file could not be parsed."""


class DamagedRun(ReadError):
    """A run directory's files no longer match its manifest (or it has none): never read."""

    def __init__(self, run_dir: Path, problem: str):
        self.run_dir, self.problem = Path(run_dir), problem
        super().__init__(f"{run_dir}: {problem}")


class NotMeasurable(FlumeError, ValueError):
    """A finished run's output holds nothing to measure (a heap without a flank, no sphere in
    the sector): the measure is NaN and the reason recorded.  Not a ReadError: a file that
    cannot be read raises that, and it is never turned into NaN."""


class NotBracketed(FlumeError, ArithmeticError):
    """A calibration sweep's outputs do not cross the target, so no input can be read off."""


class MeshError(FlumeError, RuntimeError):
    """A mesh could not be built as asked (a geometry the mesher cannot honour)."""


class SolverNotFound(FlumeError, RuntimeError):
    """The LIGGGHTS binary is missing."""


class Interrupted(KeyboardInterrupt):
    """SIGINT or SIGTERM: stop, kill the LIGGGHTS processes, keep what finished.  A
    KeyboardInterrupt, so that no ``except Exception`` on the way swallows it."""

    def __init__(self, signum: int):
        import signal

        self.signum = signum
        self.signal_name = signal.Signals(signum).name
        super().__init__(self.signal_name)


class SolverFailed(FlumeError, RuntimeError):
    """A LIGGGHTS run failed; carries the error line and the run directory."""

    def __init__(self, message: str, run_dir: Path | None = None, error_line: str | None = None,
                 log_tail: str = ""):
        self.run_dir = run_dir
        self.error_line = error_line
        self.log_tail = log_tail
        text = message
        if error_line:
            text += f"\n  LIGGGHTS: {error_line}"
        if run_dir is not None:
            text += f"\n  run directory: {run_dir}"
        super().__init__(text)


class StonesLost(SolverFailed):
    """Stones left the simulation domain (or were never inserted)."""


class RunsFailed(FlumeError, RuntimeError):
    """Some runs of a study (a sweep) failed; the others' results were written.  ``failures``
    holds what each failed run was and why."""

    def __init__(self, message: str, failures: list):
        self.failures = failures
        super().__init__(message)


class CampaignFailed(RunsFailed):
    """Some runs of a campaign failed; the others' results were written."""

    def __init__(self, failures: list, out: Path):
        lines = [f"  {k['cluster']} {k['shape']} {k['angle_deg']:g} deg x={k['offset_m']:g} m "
                 f"seed {k['seed']}: {type(e).__name__}: {str(e).splitlines()[0]}"
                 for k, e in failures]
        super().__init__(f"{len(failures)} run(s) failed (results of the others in {out}):\n"
                         + "\n".join(lines), failures)


# --- validators: each returns the value (as float/int) or raises FlumeInputError ---

def check_range(name: str, value, lo: float | None = None, hi: float | None = None, *,
                lo_open: bool = False, hi_open: bool = False, unit: str = "") -> float:
    """Return ``float(value)`` if it is finite and within [lo, hi] (open ends as asked)."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise FlumeInputError(name, value, f"a number{_span(lo, hi, lo_open, hi_open, unit)}") from None
    if not math.isfinite(v):
        raise FlumeInputError(name, value, f"a finite number{_span(lo, hi, lo_open, hi_open, unit)}")
    bad = ((lo is not None and (v < lo or (lo_open and v == lo)))
           or (hi is not None and (v > hi or (hi_open and v == hi))))
    if bad:
        raise FlumeInputError(name, value, f"a number{_span(lo, hi, lo_open, hi_open, unit)}")
    return v


def check_positive(name: str, value, unit: str = "") -> float:
    return check_range(name, value, 0.0, None, lo_open=True, unit=unit)


def check_int(name: str, value, lo: int | None = None, hi: int | None = None) -> int:
    if isinstance(value, bool) or not isinstance(value, (int,)) and not (
            isinstance(value, float) and value.is_integer()):
        raise FlumeInputError(name, value, f"an integer{_span(lo, hi, False, False, '')}")
    v = int(value)
    if (lo is not None and v < lo) or (hi is not None and v > hi):
        raise FlumeInputError(name, value, f"an integer{_span(lo, hi, False, False, '')}")
    return v


def check_choice(name: str, value, choices) -> object:
    choices = tuple(choices)
    if value not in choices:
        raise FlumeInputError(name, value, "one of " + ", ".join(repr(c) for c in choices))
    return value


NAME_ALLOWED = ("a name of letters, digits, '.', '_' and '-' (no path separator, no '..'; "
                "it becomes a file name)")


def check_name(name: str, value) -> str:
    """``value`` if it can be a file name of its own: a name that becomes a path (a model's,
    a variant's) may not climb out of its directory or name a subdirectory."""
    import re

    if (not isinstance(value, str) or not re.fullmatch(r"[A-Za-z0-9][A-Za-z0-9._-]*", value)
            or ".." in value):
        raise FlumeInputError(name, value, NAME_ALLOWED)
    return value


def check_nonempty(name: str, value) -> str:
    """An option given an empty value is an error, never "the default" or "all"."""
    if isinstance(value, str) and not value.strip():
        raise FlumeInputError(name, value, "a non-empty value (leave the option out for its "
                              "default)")
    return value


def check_writable(name: str, path, kind: str = "dir") -> Path:
    """``path`` if a directory (``kind="dir"``) or a file (``"file"``) can be made or written
    there: its nearest existing ancestor is a writable directory.  Nothing is created."""
    import os

    p = Path(path).absolute()
    what = "a writable directory" if kind == "dir" else "a writable file path"
    if p.exists():
        if (kind == "dir") != p.is_dir():
            raise FlumeInputError(name, str(path), f"{what} ({p} is a "
                                  f"{'directory' if p.is_dir() else 'file'})")
        target = p if kind == "dir" else p.parent
    else:
        target = p.parent
        while not target.exists():
            target = target.parent
        if not target.is_dir():
            raise FlumeInputError(name, str(path), f"{what} ({target} is a file)")
    if not os.access(target, os.W_OK | os.X_OK):
        raise FlumeInputError(name, str(path), f"{what} ({target} is not writable)")
    return p


def _span(lo, hi, lo_open, hi_open, unit) -> str:
    u = f" {unit}" if unit else ""
    if lo is not None and hi is not None:
        return f" in {'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}{u}"
    if lo is not None:
        return f" {'>' if lo_open else '>='} {lo:g}{u}"
    if hi is not None:
        return f" {'<' if hi_open else '<='} {hi:g}{u}"
    return ""
