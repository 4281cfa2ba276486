"""``calibrate``: fit free parameters of a preset to targets (docs/calibration.md)."""
from __future__ import annotations

import sys
import time
from pathlib import Path

from cpd_sweep.cli.common import PROG, add_compute

SHIPPED = "sweeps/calibration/"  # the calibration files shipped with the repository


def add_parser(sub) -> None:
    p = sub.add_parser(
        "calibrate", help="fit free parameters to targets (docs/calibration.md)",
        description="Fit the free parameters of a calibration file ([calibration], [free.*], "
                    "[[target]]) to its targets by rounds of sweeps, and write the fitted "
                    "preset. The shipped calibration files are in the repository's "
                    f"{SHIPPED} folder: paper_steady.toml (made the preset `paper`), "
                    "paper_steady_long.toml (made the rival preset `paper_stickslip`) and "
                    "paper_rest.toml (the same search from rest); the file format is in "
                    "docs/calibration.md.",
        epilog=f"example: {PROG} calibrate {SHIPPED}paper_steady.toml -o results/")
    p.add_argument("file", type=Path, help="TOML file with [calibration], [free.*], [[target]] "
                                           f"(e.g. {SHIPPED}paper_steady.toml)")
    p.add_argument("-o", "--output", type=Path, default=Path("results"),
                   help="folder for <name>_calibration.nc and the preset <name>.toml "
                        "(default: results/)")
    add_compute(p, None)  # the sweeps' default (threads): no cluster to start per round
    p.add_argument("-q", "--quiet", action="store_true", help="no progress on stderr")


def main(args) -> int:
    from cpd_sweep.study.calibrate import calibrate
    from cpd_sweep.study.calibration_file import load_calibration
    from cpd_sweep.sweep.sweepfile import check_scheduler
    try:
        if args.scheduler is not None:
            check_scheduler(args.scheduler, "--scheduler")
        cal = load_calibration(args.file)
        start = time.perf_counter()
        res = calibrate(cal, args.output, scheduler=args.scheduler, workers=args.workers,
                        quiet=args.quiet)
    except (OSError, ValueError) as exc:
        print(f"error: {args.file}: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"\n{args.file}: interrupted; nothing written", file=sys.stderr)
        return 130
    print(f"{cal.name}: {cal.rounds} rounds x {cal.points_per_round} points, best "
          f"{res.dataset.attrs['best_candidate']} (loss {res.best_loss:.4g}), "
          f"{time.perf_counter() - start:.1f} s")
    for name, value in res.best.items():
        print(f"  {name} = {value:.6g}")
    print(res.table())
    print(f"-> {res.nc_path}\n-> {res.preset_path}")
    return 0 if res.within.all() else 1
