"""Command line (installed as ``cpd-sweep``; ``python -m cpd_sweep`` is the same). Paths in,
exit code out; one module per command group.

    cpd-sweep FILE.toml [options]          # a [sweep] file or a [case] file (runs.py)
    cpd-sweep run FILE.toml [options]      # the same
    cpd-sweep sweep FILE.toml [options]    # a [sweep] file only
    cpd-sweep plot RESULTS.nc [-o PNG|DIR]     # a figure of a result file (plot.py)
    cpd-sweep calibrate FILE.toml [-o DIR]     # fit free parameters (calibrate.py)
    cpd-sweep compare [RESULTS_DIR] [-o FILE.md] [--robust DIR] [--preset NAME]  # compare.py
    cpd-sweep --version

A case file writes one run (``results/<file stem>.nc``); a sweep file writes one file over the
grid (``results/<sweep name>.nc``). Exit codes: 0 every point ok, 1 some point failed, went
non-finite or was not computed, 2 bad input (nothing was run) or the output could not be
written (another run writes it, disk full; nothing was replaced), 130 interrupted (resume
with ``--resume``).

The top layer: its modules may import every layer of the package, and import the heavy ones
(numba, xarray, dask) inside the commands, after the arguments are parsed, so that ``--help``,
``--version`` and a run's first line are instant.
"""
from __future__ import annotations

import sys

from cpd_sweep.cli import calibrate, compare, plot, runs
from cpd_sweep.cli.common import PROG, Parser

COMMANDS = ("run", "sweep", "plot", "calibrate", "compare")


def _parser() -> Parser:
    from cpd_sweep import __version__
    ap = Parser(prog=PROG, description="Drill-string vibration under compound percussive "
                                       "drilling: one case, or a sweep over a grid.",
                epilog=f"`{PROG} FILE.toml [options]` is short for `{PROG} run FILE.toml`; "
                       f"see `{PROG} run --help`. `python -m cpd_sweep` is the same command.")
    ap.add_argument("--version", action="version", version=f"{PROG} {__version__}")
    sub = ap.add_subparsers(dest="command", required=True)
    runs.add_parsers(sub)
    plot.add_parser(sub)
    calibrate.add_parser(sub)
    compare.add_parser(sub)
    return ap


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    given = list(argv)  # as typed, for the history attribute
    if argv and argv[0] not in COMMANDS and not argv[0].startswith("-"):
        argv.insert(0, "run")  # `cpd-sweep FILE.toml`
    args = _parser().parse_args(argv)
    command = {"plot": plot.main, "calibrate": calibrate.main, "compare": compare.main}
    if args.command in command:
        return command[args.command](args)
    return runs.main(args, given)
