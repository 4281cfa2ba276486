"""``run`` and ``sweep``: a case file (one run, with progress) or a sweep file (a grid)."""
from __future__ import annotations

import sys
import time
import tomllib
from pathlib import Path

from cpd_sweep.cli.common import add_compute, command_line, count, error
from cpd_sweep.sweep.pacing import Pacer

SWEEP_ONLY = ("dry_run", "resume", "fresh", "extend", "scheduler", "workers", "chunk_size",
              "max_points")


_COMMANDS = (
    ("run", "run a case file or a sweep file (decided by its content)",
     "Run a case file ([case]: one run, written to results/<file stem>.nc) or a sweep file "
     "([sweep]: a grid of runs, written to results/<sweep name>.nc). The sweep options apply "
     "to sweep files only.", "TOML file with [case] or [sweep]", "case stem or sweep name"),
    ("sweep", "run a sweep file",
     "Run a sweep file ([sweep]: a grid of runs over its [axes], on dask workers) and write "
     "one NetCDF file over the grid. Progress goes to stderr; an interrupted sweep keeps its "
     "finished points (continue with --resume).", "TOML file with a [sweep] table",
     "sweep name"),
)


def add_parsers(sub) -> None:
    """The ``run`` parser (case or sweep file) and the ``sweep`` parser (sweep files only)."""
    for name, short, description, file_help, default in _COMMANDS:
        p = sub.add_parser(name, help=short, description=description)
        p.add_argument("file", type=Path, help=file_help)
        p.add_argument("-o", "--output", type=Path, default=None,
                       help="results path, .nc (NetCDF) or .zarr (a zarr store, written as "
                            f"points finish) (default: [output] path, else results/<{default}>.nc)")
        _sweep_options(p.add_argument_group("sweep options") if name == "run" else p)
        p.add_argument("-q", "--quiet", action="store_true", help="no progress on stderr")


def _sweep_options(g) -> None:
    g.add_argument("--dry-run", action="store_true",
                   help="print grid size, cost and output size; run nothing")
    g.add_argument("--resume", action="store_true",
                   help="continue an interrupted sweep (refused if the file changed)")
    g.add_argument("--fresh", action="store_true",
                   help="discard the journal of an interrupted sweep and start over")
    g.add_argument("--extend", action="store_true",
                   help="the output holds the results of this sweep file with fewer "
                        "axis values: compute only the new points, write one file")
    add_compute(g, None)
    g.add_argument("--chunk-size", default=None, help="points per task, or auto (default)")
    g.add_argument("--max-points", type=count, default=None, metavar="N",
                   help="refuse grids of more than N points (default 1000000)")


def _peek(path: Path) -> dict:
    """The TOML document, read without the package's checks (so without its imports), or {}
    if it does not read: the checks report that."""
    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}


def _announce(args, doc: dict) -> None:
    """The first progress line of a sweep or a case, printed before the imports and the
    checks (seconds under load) and the kernel load (a minute when it must compile)."""
    if args.quiet or args.dry_run:
        return
    for kind, then in (("sweep", "starting the workers and loading the kernel"),
                       ("case", "loading the kernel (compiled on first use, about a minute)")):
        table = doc.get(kind)
        if isinstance(table, dict):
            print(f"{table.get('name', args.file.stem)}: reading {args.file}, then {then} ...",
                  file=sys.stderr, flush=True)
            return


def main(args, given) -> int:
    try:
        chunk_size = _chunk_size(args.chunk_size)  # the arguments first: no file needed
    except ValueError as exc:
        print(f"error: --chunk-size: {exc}", file=sys.stderr)
        return 2
    _announce(args, _peek(args.file))
    from cpd_sweep.config import parse_toml, read_text
    try:
        doc = parse_toml(read_text(args.file))
    except (OSError, ValueError) as exc:
        return error(args, exc)
    if "sweep" in doc or args.command == "sweep":
        return sweep(args, given, chunk_size)
    if "case" not in doc:
        print(f"error: {args.file}: needs a [case] or a [sweep] table", file=sys.stderr)
        return 2
    wrong = [f"--{k.replace('_', '-')}" for k in SWEEP_ONLY if getattr(args, k) not in
             (None, False)]
    if wrong:
        print(f"error: {args.file} is a case file; {', '.join(wrong)} apply to sweep files",
              file=sys.stderr)
        return 2
    return case(args, given)


class RunProgress(Pacer):
    """Simulated time done of the total, speed and ETA of one run on stderr, paced as a
    sweep's progress (``sweep.pacing``: every 2 s, or 0.2 s on a terminal)."""

    def __init__(self, name: str, stream=None):
        super().__init__(stream)
        self.name, self.shown = name, False

    def __call__(self, t: float, t_end: float) -> None:
        from cpd_sweep.sweep.schedule import _duration
        now = time.perf_counter()
        if not self.due(now, t >= t_end):
            return
        rate, eta = self.rate_eta(now, t, t_end - t)  # simulated s per wall s
        self.show(f"{self.name}: t = {t:.4g} of {t_end:g} s simulated, {rate:.3g} s/s, "
                  f"ETA {_duration(eta)}")
        self.shown = True

    def close(self) -> None:
        if self.tty and self.shown:
            self.stream.write("\n")


def case(args, given) -> int:
    from cpd_sweep.config import load_case  # import after parsing so --help is instant
    from cpd_sweep.io import refuse_input_as_output
    from cpd_sweep.run import run_case
    from cpd_sweep.sweep.preflight import check_case
    out = args.output or Path("results") / f"{args.file.stem}.nc"
    try:
        case = load_case(args.file)
        refuse_input_as_output(out, args.file)  # before the suffix check: the clearer error
        check_case(case, out)  # the output path, dt, memory: before anything runs
    except (OSError, ValueError) as exc:
        return error(args, exc)
    from cpd_sweep.io import OutputError
    start = time.perf_counter()
    progress = None
    if not args.quiet:
        progress = RunProgress(case.name)
    try:
        ds = run_case(case, out, source=args.file, history=command_line(given),
                      progress=progress)
    except OutputError as exc:  # the output is the input, is being written, or the disk is full
        return error(args, exc)
    finally:
        if progress is not None:
            progress.close()
    status = int(ds["status"])
    print(f"{case.name}: status {ds['status'].attrs['flag_meanings'].split()[status]}, "
          f"dt {ds.attrs['dt']:.3g} s, {ds.sizes['time']} samples, "
          f"{time.perf_counter() - start:.1f} s -> {out}", file=sys.stderr)
    return 0 if status == 0 else 1


def _chunk_size(text: str | None):
    """``--chunk-size``: None (the file's), "auto" or a whole number >= 1, else ValueError."""
    if text is None or text == "auto":
        return text
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise ValueError(f"{text!r}: must be a whole number >= 1 (points per task) or auto")
    return value


def sweep(args, given, chunk_size) -> int:
    """A sweep file; ``chunk_size`` is ``--chunk-size`` checked (None, "auto" or int)."""
    from cpd_sweep.cli.dry_run import dry_run
    from cpd_sweep.sweep.engine import IncompleteSweep, execute
    from cpd_sweep.sweep.sweepfile import MAX_POINTS, check_scheduler, load_sweep
    try:
        if args.scheduler is not None:
            check_scheduler(args.scheduler, "--scheduler")
        sweep = load_sweep(args.file, args.max_points or MAX_POINTS)
        if args.resume and args.fresh:
            raise ValueError("--resume and --fresh exclude each other")
        if args.dry_run:
            return dry_run(sweep, args, chunk_size)
        run = execute(sweep, args.output, scheduler=args.scheduler, workers=args.workers,
                      chunk_size=chunk_size, resume=args.resume, fresh=args.fresh,
                      extend=args.extend, quiet=args.quiet, command=command_line(given))
    except IncompleteSweep as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    except (OSError, ValueError) as exc:
        return error(args, exc)
    except KeyboardInterrupt:  # possibly while still parsing: name the file, not the sweep
        print(f"\n{args.file}: interrupted; finished points are kept, continue with "
              "--resume", file=sys.stderr)
        return 130
    return _report(sweep, run)


def _report(sweep, run) -> int:
    if run.nothing_to_resume:
        print(f"nothing to resume: {run.path} is complete", file=sys.stderr)
        return 0
    n_bad = len(run.failures)
    print(f"{sweep.name}: {run.n_points} points ({run.n_on_disk_before} already on disk, "
          f"{run.n_computed} computed), {run.n_points - n_bad} ok, {n_bad} not ok, "
          f"{run.timings['total']:.1f} s -> {run.path}", file=sys.stderr)
    if run.skipped:
        print(f"warning: {run.path}.journal: {run.skipped} damaged records skipped; their "
              "points were computed again", file=sys.stderr)
    for where, status, message in run.failures[:20]:
        print(f"  {status} at {where}: {message}", file=sys.stderr)
    if n_bad > 20:
        print(f"  ... and {n_bad - 20} more (see the status and message variables)",
              file=sys.stderr)
    return 0 if n_bad == 0 else 1
