"""Command line. Paths in, exit code out.

    python -m cpd_sweep FILE.toml [options]         # a [sweep] file or a [case] file
    python -m cpd_sweep run FILE.toml [options]     # the same
    python -m cpd_sweep sweep FILE.toml [options]   # a [sweep] file only
    python -m cpd_sweep plot RESULTS.nc [-o PNG|DIR]   # a figure of a result file
    python -m cpd_sweep calibrate FILE.toml [-o DIR] [--scheduler S]   # fit free parameters
    python -m cpd_sweep compare [RESULTS_DIR] [-o FILE.md] [--robust DIR]  # vs the paper's claims
    python -m cpd_sweep compare DIR --preset paper_stickslip   # the same sweeps on a rival preset

A case file writes one run (``results/<file stem>.nc``); a sweep file writes one file over the
grid (``results/<sweep name>.nc``). Exit codes: 0 every point ok, 1 some point failed, went
non-finite or was not computed, 2 bad input (nothing was run) or the output could not be
written (another run writes it, disk full; nothing was replaced), 130 interrupted (resume
with ``--resume``).
"""
from __future__ import annotations

import argparse
import shlex
import sys
import time
from pathlib import Path

COMMANDS = ("run", "sweep", "plot", "calibrate", "compare")
SWEEP_ONLY = ("dry_run", "resume", "fresh", "extend", "scheduler", "workers", "chunk_size",
              "max_points")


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


def _count(text: str) -> int:
    """A whole number >= 1 (``--max-points``; also ``1e7``)."""
    try:
        value = float(text)
    except ValueError:
        value = 0.0
    if not (1 <= value < float("inf")) or value != int(value):
        raise argparse.ArgumentTypeError(f"{text!r}: must be a whole number >= 1")
    return int(value)


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        """``error: <argument>: <problem>`` first (the usage after it), exit 2."""
        self.exit(2, f"error: {message}\n{self.format_usage()}")


def _error(args, exc) -> int:
    """Print ``error: <input file>: <message>`` (``error: <message>`` for a problem with another
    path, whose message names it: a bad output path, a lock held, a full disk), and return the
    exit code of bad input, 2."""
    from cpd_sweep.io import OutputError
    from cpd_sweep.sweep.preflight import PathError
    where = "" if isinstance(exc, (PathError, OutputError)) else f"{args.file}: "
    print(f"error: {where}{exc}", file=sys.stderr)
    return 2


def _parser() -> argparse.ArgumentParser:
    ap = _Parser(prog="python -m cpd_sweep",
                                 description="Drill-string vibration under compound percussive "
                                             "drilling: one case, or a sweep over a grid.",
                                 epilog="`python -m cpd_sweep FILE.toml [options]` is short "
                                        "for `run FILE.toml`; see `run --help`.")
    sub = ap.add_subparsers(dest="command", required=True)
    for name, text in (("run", "run a case file or a sweep file (decided by its content)"),
                       ("sweep", "run a sweep file")):
        p = sub.add_parser(name, help=text)
        p.add_argument("file", type=Path, help="TOML file with [case] or [sweep]")
        p.add_argument("-o", "--output", type=Path, default=None,
                       help="results path, .nc (NetCDF) or .zarr (a zarr store, written as "
                            "points finish) (default: [output] path, else "
                            "results/<case stem or sweep name>.nc)")
        g = p.add_argument_group("sweep options")
        g.add_argument("--dry-run", action="store_true",
                       help="print grid size, cost and output size; run nothing")
        g.add_argument("--resume", action="store_true",
                       help="continue an interrupted sweep (refused if the file changed)")
        g.add_argument("--fresh", action="store_true",
                       help="discard the journal of an interrupted sweep and start over")
        g.add_argument("--extend", action="store_true",
                       help="the output holds the results of this sweep file with fewer "
                            "axis values: compute only the new points, write one file")
        g.add_argument("--scheduler", default=None,
                       help="distributed (default), synchronous, threads, processes, or the "
                            "address tcp://host:port of a running dask scheduler")
        g.add_argument("--workers", type=int, default=None, help="local workers (default 2)")
        g.add_argument("--chunk-size", default=None,
                       help="points per task, or auto (default)")
        g.add_argument("--max-points", type=_count, default=None, metavar="N",
                       help="refuse grids of more than N points (default 1000000)")
        g.add_argument("-q", "--quiet", action="store_true", help="no progress on stderr")
    p = sub.add_parser("plot", help="plot a result file to PNG (needs matplotlib: the plot extra)")
    p.add_argument("file", type=Path, help="NetCDF result file of a case or a sweep")
    p.add_argument("-o", "--output", type=Path, default=None,
                   help="PNG path, or a directory for DIR/<result stem>.png (default: the result "
                        "file with .png)")
    p.add_argument("--time", default="analysis", metavar="analysis|all|START:END",
                   help="time span of trace plots [s]: the summaries' window (default), the "
                        "whole record, or START:END")
    p = sub.add_parser("calibrate", help="fit free parameters to targets (docs/calibration.md)")
    p.add_argument("file", type=Path, help="TOML file with [calibration], [free.*], [[target]]")
    p.add_argument("-o", "--output", type=Path, default=Path("results"),
                   help="folder for <name>_calibration.nc and the preset <name>.toml "
                        "(default: results/)")
    p.add_argument("--scheduler", default="distributed",
                   help="distributed (default), synchronous, threads, processes, or "
                        "tcp://host:port")
    p.add_argument("--workers", type=int, default=None, help="local workers (default 2)")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress on stderr")
    p = sub.add_parser("compare", help="the paper's claims against results/figNN.nc "
                                       "(cpd_sweep/study/paper.py)")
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
    return ap


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    given = list(argv)  # as typed, for the history attribute
    if argv and argv[0] not in COMMANDS and not argv[0].startswith("-"):
        argv.insert(0, "run")  # `python -m cpd_sweep FILE.toml`
    args = _parser().parse_args(argv)
    if args.command == "plot":
        return _plot(args)
    if args.command == "calibrate":
        return _calibrate(args)
    if args.command == "compare":
        return _compare(args)
    from cpd_sweep.config import parse_toml, read_text
    try:
        doc = parse_toml(read_text(args.file))
    except (OSError, ValueError) as exc:
        return _error(args, exc)
    if "sweep" in doc or args.command == "sweep":
        return _sweep(args, given)
    if "case" not in doc:
        print(f"error: {args.file}: needs a [case] or a [sweep] table", file=sys.stderr)
        return 2
    given = [f"--{k.replace('_', '-')}" for k in SWEEP_ONLY if getattr(args, k) not in
             (None, False)]
    if given:
        print(f"error: {args.file} is a case file; {', '.join(given)} apply to sweep files",
              file=sys.stderr)
        return 2
    return _case(args)


def _case(args) -> int:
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
        return _error(args, exc)
    from cpd_sweep.io import OutputError
    start = time.perf_counter()
    try:
        ds = run_case(case, out, source=args.file)
    except OutputError as exc:  # the output is the input, is being written, or the disk is full
        return _error(args, exc)
    status = int(ds["status"])
    print(f"{case.name}: status {ds['status'].attrs['flag_meanings'].split()[status]}, "
          f"dt {ds.attrs['dt']:.3g} s, {ds.sizes['time']} samples, "
          f"{time.perf_counter() - start:.1f} s -> {out}", file=sys.stderr)
    return 0 if status == 0 else 1


def _sweep(args, argv) -> int:
    from cpd_sweep.sweep.engine import IncompleteSweep, execute
    from cpd_sweep.sweep.sweepfile import MAX_POINTS, check_scheduler, load_sweep
    try:
        chunk_size = _chunk_size(args.chunk_size)
    except ValueError as exc:
        print(f"error: --chunk-size: {exc}", file=sys.stderr)
        return 2
    try:
        if args.scheduler is not None:
            check_scheduler(args.scheduler, "--scheduler")
        sweep = load_sweep(args.file, args.max_points or MAX_POINTS)
        if args.workers is not None and args.workers < 1:
            raise ValueError(f"--workers {args.workers}: must be >= 1")
        if args.resume and args.fresh:
            raise ValueError("--resume and --fresh exclude each other")
        if args.dry_run:
            return _dry_run(sweep, args)
        run = execute(sweep, args.output, scheduler=args.scheduler, workers=args.workers,
                      chunk_size=chunk_size, resume=args.resume, fresh=args.fresh,
                      extend=args.extend,
                      quiet=args.quiet,
                      command="python -m cpd_sweep " + " ".join(map(shlex.quote, argv)))
    except IncompleteSweep as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    except (OSError, ValueError) as exc:
        return _error(args, exc)
    except KeyboardInterrupt:  # possibly while still parsing: name the file, not the sweep
        print(f"\n{args.file}: interrupted; finished points are kept, continue with "
              "--resume", file=sys.stderr)
        return 130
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


def _dry_run(sweep, args) -> int:
    from cpd_sweep.sweep.schedule import _duration
    from cpd_sweep.sweep.grid import NS_PER_STATE_STEP, point_costs
    from cpd_sweep.sweep.preflight import available_memory, check_sweep, format_bytes, sweep_memory
    from cpd_sweep.sweep.store import header_for
    from cpd_sweep.sweep.sweepfile import Compute, is_address
    grid, out = sweep.grid, sweep.output
    c = sweep.compute
    sched = args.scheduler or c.scheduler
    workers = 1 if sched == "synchronous" else args.workers or c.workers
    from cpd_sweep.sweep.engine import default_output
    target = args.output or default_output(sweep)
    compute = Compute(sched, workers, args.chunk_size or c.chunk_size)
    stability = out.analysis == "stability"
    costs = None if stability else point_costs(grid, sweep.preset, sweep.solver, exact=True)
    print(f"{sweep.name}: {sweep.description} ({args.file}, sha256 {sweep.sha256[:12]})")
    print(f"grid: {grid.size} points = " + " x ".join(f"{a.name} {len(a)}" for a in grid.axes))
    for a in grid.axes:
        print(f"  {a.name}" + (f" [{a.units}]" if a.units else "") + f": {_listed(a.values)}")
        for key, zipped in a.sets.items():
            if key != a.name:
                print(f"    {key}: {_listed(zipped)}")
    if stability:
        return _dry_run_roots(sweep, target, compute)
    s = sweep.solver
    print(f"solver: dt {s.dt} s, t_end {s.t_end} s, t_transient {s.t_transient} s")
    parallel = grid.size
    if sweep.continuation is not None:
        cont = sweep.continuation
        parallel = grid.size // len(grid.axes[grid.dims.index(cont.axis)])
        print(f"continuation: along {cont.axis}, {cont.direction}: {parallel} lines of "
              f"{grid.size // parallel} points, each point t_end from the end of the one before")
    nodes = sorted({int(n) // 4 for n in costs.n_states})
    print(f"cost: {costs.total_steps:.4g} steps, {costs.state_steps:.4g} state-steps "
          f"(steps x states summed over points; nodes {nodes[0]}"
          + (f"-{nodes[-1]}" if len(nodes) > 1 else "") + ")")
    wall = costs.seconds() / min(workers, parallel) if not is_address(sched) else None
    print(f"time: roughly {_duration(costs.seconds())} of kernel time at {NS_PER_STATE_STEP:g} ns"
          f" per state-step" + (f", {_duration(wall)} on {workers} worker(s)" if wall else ""))
    n_time = header_for(sweep)["n_time"]
    n_vars = len(out.summary) + 9 + (1 if out.reference else 0)  # + grades, status, dt...
    size = grid.size * (8 * n_vars + 4 * len(out.traces) * n_time)
    print(f"output: {target}: "
          f"{len(out.summary)} summaries, {len(out.traces)} traces x {n_time} samples, "
          f"about {size / 1e6:.3g} MB before compression")
    driver, on_workers = sweep_memory(sweep, compute)
    free = available_memory()
    print(f"memory: about {format_bytes(driver + on_workers)} (results {format_bytes(driver)}, "
          f"local workers {format_bytes(on_workers)})"
          + (f", {format_bytes(free)} available" if free is not None else ""))
    alike = "" if costs.count == 1 else f" (and {costs.count - 1} more points alike)"
    for index, msg in list(costs.errors.items())[:20]:
        print(f"will fail: {grid.describe(index)}: {msg}{alike}")
    if len(costs.errors) > 20:
        print(f"will fail: ... and {(len(costs.errors) - 20) * costs.count} more points")
    check_sweep(sweep, target, compute)  # what the run would refuse: after the report
    return 0


def _dry_run_roots(sweep, target, compute) -> int:
    """The rest of the dry run of a stability sweep: no time steps, a time per point."""
    from cpd_sweep.sweep.preflight import check_sweep
    from cpd_sweep.sweep.schedule import ROOT_POINT_S, _duration
    n = sweep.grid.size
    print("analysis: stability (the leading characteristic root of steady drilling per point)")
    print(f"time: roughly {_duration(n * ROOT_POINT_S)} at {ROOT_POINT_S:g} s per point, "
          f"{_duration(n * ROOT_POINT_S / min(compute.workers, n))} on {compute.workers} "
          "worker(s)")
    print(f"output: {target}: growth_rate, frequency, unstable_roots, about "
          f"{n * 25 / 1e6:.3g} MB before compression")
    check_sweep(sweep, target, compute)
    return 0


def _listed(values, head: int = 6, tail: int = 3) -> str:
    """Axis values for the dry run: all of them, or the first and last few of a long axis."""
    def fmt(v):
        return repr(v) if isinstance(v, str) else f"{v:g}"
    if len(values) <= head + tail + 1:
        return ", ".join(map(fmt, values))
    return (", ".join(map(fmt, values[:head])) + f", ... ({len(values) - head - tail} more), "
            + ", ".join(map(fmt, values[-tail:])))


def _calibrate(args) -> int:
    from cpd_sweep.study.calibrate import calibrate
    from cpd_sweep.study.calibration_file import load_calibration
    from cpd_sweep.sweep.sweepfile import check_scheduler
    try:
        check_scheduler(args.scheduler, "--scheduler")
        cal = load_calibration(args.file)
        if args.workers is not None and args.workers < 1:
            raise ValueError(f"--workers {args.workers}: must be >= 1")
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


def _compare(args) -> int:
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


def _plot(args) -> int:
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
