"""What the command modules share: the program name, the parser class, argument types and
the error line."""
from __future__ import annotations

import argparse
import shlex
import sys

PROG = "cpd-sweep"


class Parser(argparse.ArgumentParser):
    def error(self, message):
        """``error: <argument>: <problem>`` first (the usage after it), exit 2."""
        self.exit(2, f"error: {message}\n{self.format_usage()}")


def count(text: str) -> int:
    """A whole number >= 1 (``--max-points``, ``--workers``; also ``1e7``)."""
    try:
        value = float(text)
    except ValueError:
        value = 0.0
    if not (1 <= value < float("inf")) or value != int(value):
        raise argparse.ArgumentTypeError(f"{text!r}: must be a whole number >= 1")
    return int(value)


def add_compute(p, scheduler_default: str | None) -> None:
    """``--scheduler`` and ``--workers``, shared by the sweep and calibrate commands."""
    p.add_argument("--scheduler", default=scheduler_default,
                   help="threads (the sweep default), distributed (a LocalCluster), "
                        "synchronous, processes, or the address tcp://host:port of a running "
                        "dask scheduler")
    p.add_argument("--workers", type=count, default=None,
                   help="local workers (default 2)")


def command_line(given) -> str:
    """The command as typed, for a result file's ``history`` attribute."""
    return PROG + " " + " ".join(map(shlex.quote, map(str, given)))


def error(args, exc) -> int:
    """Print ``error: <input file>: <message>`` (``error: <message>`` for a problem with another
    path, whose message names it: a bad output path, a lock held, a full disk), and return the
    exit code of bad input, 2."""
    from cpd_sweep.io import OutputError
    from cpd_sweep.sweep.preflight import PathError
    where = "" if isinstance(exc, (PathError, OutputError)) else f"{args.file}: "
    print(f"error: {where}{exc}", file=sys.stderr)
    return 2
