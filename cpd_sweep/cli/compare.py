"""``compare``: the paper's claims against the figure studies' result files."""
from __future__ import annotations

import sys
from pathlib import Path


def add_parser(sub) -> None:
    p = sub.add_parser("compare", help="the paper's claims against results/figNN.nc (or "
                                       "figNN.zarr) (docs/validation.md)")
    p.add_argument("folder", type=Path, nargs="?", default=Path("results"),
                   help="folder of the figure studies' results (default: results/)")
    p.add_argument("-o", "--output", type=Path, default=None,
                   help="also write the markdown table to this file")
    p.add_argument("--robust", type=Path, action="append", default=[], metavar="FOLDER",
                   help="results of the same studies at another setting (dt/2, an earlier "
                        "window); a verdict that changes there is marked not robust "
                        "(repeatable)")
    p.add_argument("--preset", default=None, metavar="NAME",
                   help="the results are the shipped sweeps run on this preset instead of "
                        "their own (e.g. paper_stickslip)")


def main(args) -> int:
    from cpd_sweep.study import paper
    for folder in (args.folder, *args.robust):
        if not folder.is_dir():
            print(f"error: {folder}: not a folder", file=sys.stderr)
            return 2
    try:
        table = paper.markdown(paper.report(args.folder, others=tuple(args.robust),
                                             preset=args.preset))
    except ValueError as exc:  # a file that is not its study's sweep, or unreadable
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(table)
    if args.output:
        args.output.write_text(table + "\n")
        print(f"-> {args.output}", file=sys.stderr)
    return 0
