"""Command line: ``python -m cpd_sweep run CASE.toml -o OUT.nc``. Paths in, exit code out."""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="python -m cpd_sweep",
                                 description="Drill-string vibration under compound percussive "
                                             "drilling.")
    sub = ap.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="simulate one case file and write a NetCDF file")
    run.add_argument("case", type=Path, help="case file (TOML with [case] [params] [solver])")
    run.add_argument("-o", "--output", type=Path, default=None,
                     help="NetCDF path (default: results/<case file stem>.nc)")
    return ap


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    from cpd_sweep.config import load_case  # import after parsing so --help is instant
    from cpd_sweep.run import run_case
    try:
        case = load_case(args.case)
    except (OSError, ValueError) as exc:
        print(f"error: {args.case}: {exc}", file=sys.stderr)
        return 2
    out = args.output or Path("results") / f"{args.case.stem}.nc"
    start = time.perf_counter()
    ds = run_case(case, out)
    status = int(ds["status"])
    print(f"{case.name}: status {ds['status'].attrs['flag_meanings'].split()[status]}, "
          f"dt {ds.attrs['dt']:.3g} s, {ds.sizes['time']} samples, "
          f"{time.perf_counter() - start:.1f} s -> {out}", file=sys.stderr)
    return 0 if status == 0 else 1
