"""``plot``: a figure of a result file (needs matplotlib: the plot extra)."""
from __future__ import annotations

import sys
from pathlib import Path


def add_parser(sub) -> None:
    p = sub.add_parser("plot", help="plot a result file to PNG (needs matplotlib: the plot extra)")
    p.add_argument("file", type=Path, help="result file of a case or a sweep (NetCDF, or a "
                                           ".zarr store, also while its sweep runs)")
    p.add_argument("-o", "--output", type=Path, default=None,
                   help="PNG path, or a directory for DIR/<result stem>.png (default: the result "
                        "file with .png)")
    p.add_argument("--time", default="analysis", metavar="analysis|all|START:END",
                   help="time span of trace plots [s]: the summaries' window (default), the "
                        "whole record, or START:END")


def _time_span(text: str):
    """``--time``: "analysis", "all", or "START:END" in seconds -> plots.time_window's form."""
    if text in ("analysis", "all"):
        return text
    parts = text.split(":")
    try:
        if len(parts) == 2:
            return float(parts[0]), float(parts[1])
    except ValueError:
        pass
    raise ValueError(f"--time {text}: must be analysis, all or START:END in seconds, "
                     "e.g. 570:600")


def main(args) -> int:
    try:
        from cpd_sweep.study.regime_plots import plot_any  # regime maps, else plots.plot_file
        out = ", ".join(map(str, plot_any(args.file, args.output, _time_span(args.time))))
    except ImportError as exc:
        print(f"error: plotting needs matplotlib (pip install -e '.[plot]'): {exc}",
              file=sys.stderr)
        return 2
    except (OSError, ValueError) as exc:
        print(f"error: {args.file}: {exc}", file=sys.stderr)
        return 2
    print(f"-> {out}", file=sys.stderr)
    return 0
