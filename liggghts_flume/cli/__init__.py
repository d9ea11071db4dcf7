"""``flume``: the command-line tool.  The Makefile calls only this.

    flume mesh   [scenario options] [--out meshes]     STL files of one flume
    flume stones [--cluster C1] [--shape clumps]       the cluster's templates and gradation
    flume run    [scenario options] [--out DIR]        one flume run, summary and figures
    flume init   FILE                                  a commented scenario file (the paper's case)
    flume run    FILE                                  the case of a scenario file
    flume sweep  SWEEP.toml [--out DIR]                a base scenario, values to vary, seeds
    flume chart  SWEEP_DIR [--force load-20ms|sensed|raw]  the design chart of a sweep
    flume deck   [scenario options] --out DIR          one case's inputs, without running it
    flume plot   RUN_DIR [--out DIR]                   figures of a finished run
    flume demo   [--out results/demo]                  the default case end to end
    flume campaign [--small] [--workers N] [--scheduler ADDRESS] [--seeds 3] [--out DIR]
                   [--base FILE]                       the paper's grid (Tables 2-3), resumable
    flume calibrate drop|heap [--quick] [--workers N]  drop/heap-test calibration (Tables 4-5)
                                                       -> inputs/calibrated.toml, results/calibration
    flume synthesize [--effect NAME=VALUE ...] --scenario small|paper --seed N --out FILE.csv
                     [--truth FILE.json]               measured-like data with effects planted
    flume diagnose --measured FILE.csv --scenario small|paper --out DIR [--causes a,b]
                                                       what is wrong, its cause, the gain
    flume store check|clean [--store runs] [--verify]  broken runs and stale .tmp-* entries
    flume models                                       the adopted models, their held-out error,
                                                       each shape's default (the best validated)
    flume criticize [--features FILE] [--out DIR] [--rerun [--variant CAUSE=V1,V2 ...]]
                                                       round 2: pad-model and run causes,
                                                       joint fits, forward selection (from the
                                                       committed features: seconds)
"""

from __future__ import annotations

import argparse
import errno
import logging
import shlex
import sys

from ..errors import FlumeError, Interrupted, RunsFailed, SolverFailed, SolverNotFound
from . import (adopt, calibrate, campaign, criticize, diagnose, export, mesh, run, screen, stones,
               store)
from .common import check_args


class _Parser(argparse.ArgumentParser):
    """Usage errors as one line (the usage itself is one --help away)."""

    def error(self, message):
        self.exit(2, f"flume: error: {message} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    """Every verb's parser, registered by the module that also holds the verb's ``cmd_*``; each
    sets ``func`` and the ``outputs={option: "dir" | "file"}`` and ``counts`` that
    :func:`check_args` checks before anything runs.  The order of the calls is the order of
    ``flume --help``."""
    parser = _Parser(prog="flume", description=__doc__,
                     formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True)
    mesh.add_parser(sub)
    stones.add_parser(sub)
    run.add_parsers(sub)               # run, deck, plot, demo
    campaign.add_parser(sub)
    calibrate.add_parsers(sub)         # calibrate, recalibrate
    diagnose.add_parsers(sub)          # synthesize, diagnose
    criticize.add_parser(sub)
    screen.add_parser(sub)
    export.add_parser(sub)
    adopt.add_parser(sub)
    store.add_parser(sub)
    from ..sweep.verbs import add_parsers   # init, sweep, chart (scenario files, issue 17)

    add_parsers(sub)
    return parser


# OS errors of a file the user named or a disk the run writes to: one line, not a traceback
# (any other OSError is a bug and keeps its traceback)
_FILE_ERRNOS = {errno.ENOSPC, errno.EDQUOT, errno.EROFS, errno.EACCES, errno.EPERM,
                errno.EISDIR, errno.ENOTDIR, errno.ENAMETOOLONG}


class _StderrHandler(logging.Handler):
    """Warnings of the library (a damaged run set aside) as 'flume: warning: ...' lines;
    sys.stderr is looked up when written (tests redirect it)."""

    def emit(self, record):
        print(f"flume: warning: {record.getMessage()}", file=sys.stderr)


def _setup_logging() -> None:
    log = logging.getLogger("liggghts_flume")
    if not any(isinstance(h, _StderrHandler) for h in log.handlers):
        log.addHandler(_StderrHandler(logging.WARNING))
        log.propagate = False


def main(argv: list[str] | None = None) -> int:
    """``flume ARGS``: parse, check, run the verb through :func:`handled`."""
    args = build_parser().parse_args(argv)
    command = shlex.join(["flume", *(sys.argv[1:] if argv is None else argv)])

    def call():
        check_args(args)
        return args.func(args)
    return handled(call, command)


def handled(call, command: str) -> int:
    """The one top-level handler: a project error -> its message, exit 2 (also a file that
    cannot be written: a full disk, a read-only or wrong-kind path); a LIGGGHTS failure -> its
    error line and run directory, exit 3; some runs of a study failed -> which, exit 4;
    SIGINT/SIGTERM -> what finished and how to resume, exit 130/143; anything else is a bug
    and keeps its traceback."""
    from ..interrupts import EXIT_CODES, handle_signals

    _setup_logging()
    try:
        with handle_signals():
            return call()
    except Interrupted as err:
        done = ""
        if getattr(err, "total", None) is not None:
            done = f" {err.finished} of {err.total} runs finished and are kept;"
        print(f"flume: interrupted by {err.signal_name}:{done} the run(s) in progress were "
              f"stopped; to resume, run again: {command}", file=sys.stderr)
        return EXIT_CODES.get(err.signum, 130)
    except SolverFailed as err:
        line = err.error_line or str(err).splitlines()[0]
        where = f" (run directory: {err.run_dir})" if err.run_dir is not None else ""
        print(f"flume: LIGGGHTS failed: {line}{where}", file=sys.stderr)
        return 3
    except SolverNotFound as err:
        print(f"flume: {err}", file=sys.stderr)
        return 3
    except RunsFailed as err:
        # the runs that finished are kept and their rows written; the others are listed
        print(f"flume: incomplete: {err}", file=sys.stderr)
        return 4
    except FlumeError as err:
        print(f"flume: error: {err}", file=sys.stderr)
        return 2
    except OSError as err:
        if err.errno not in _FILE_ERRNOS:
            raise
        where = err.filename if err.filename is not None else "a file"
        print(f"flume: error: {where}: {err.strerror or err} (free the space or choose "
              "another path, then run again: finished runs are kept)", file=sys.stderr)
        return 2
