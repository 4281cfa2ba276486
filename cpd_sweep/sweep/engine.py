"""Run a sweep: the lifecycle of one run on an output file.

:func:`execute` checks the arguments and the start (:mod:`cpd_sweep.sweep.preflight`), takes
the output's lock, creates or continues the journal only once the scheduler answers, fans the
points out (:mod:`cpd_sweep.sweep.schedule`; each task is
:func:`~cpd_sweep.sweep.tasks.run_chunk`), streams finished records into the journal, and
writes the results file atomically. Every scheduler runs the same function on the same inputs,
so the numbers are identical bit for bit (no fast-math in the kernels; BLAS, used by the
stability limit, held to one thread so its rounding cannot depend on the scheduler).
"""
from __future__ import annotations

import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

from cpd_sweep.io import clear_temporaries, open_results, refuse_input_as_output
from cpd_sweep.lock import output_lock
from cpd_sweep.model.dataset import GitQuery
from cpd_sweep.model.outputs import TRACE_NAMES
from cpd_sweep.sweep import store
from cpd_sweep.sweep.audit import audit
from cpd_sweep.sweep.journal import Journal, check_resumable, journal_path
from cpd_sweep.sweep.records import PointStatus
from cpd_sweep.sweep.continuation import line_segments, run_segment, segment_size
from cpd_sweep.sweep.extend import prior_points, provenance, stored_points
from cpd_sweep.sweep.preflight import check_sweep
from cpd_sweep.sweep.schedule import (
    Progress,
    _fan_out,
    chunk_size_for,
    chunked,
    cluster_threads,
    prime_limits,
    scheduler_client,
    starting_line,
)
from cpd_sweep.sweep.sweepfile import Compute, Sweep, is_chunk_size, load_sweep
from cpd_sweep.sweep.tasks import root_chunk, run_chunk, single_threaded_blas, warm_up


class IncompleteSweep(RuntimeError):
    """The fan-out ended with points neither computed nor failed; the journal is kept (and
    the old results file untouched), so ``--resume`` computes them."""


@dataclass
class SweepRun:
    """Outcome of :func:`execute`: the Dataset written, point counts, the points not ok as
    ``(grid description, status name, message)``, and timings [s]."""

    dataset: object
    path: Path
    n_points: int
    n_on_disk_before: int
    n_computed: int
    failures: list = field(default_factory=list)
    timings: dict = field(default_factory=dict)
    skipped: int = 0  # damaged journal records passed over on resume (points recomputed)
    nothing_to_resume: bool = False  # --resume found the results file complete: untouched


@single_threaded_blas  # the synchronous and threads schedulers run the tasks in here
def execute(sweep: Sweep | str | Path, out: str | Path | None = None, *,
            scheduler: str | None = None, workers: int | None = None,
            chunk_size: int | str | None = None, resume: bool = False, fresh: bool = False,
            quiet: bool = False, command: str = "", extend: bool = False) -> SweepRun:
    """Run (or resume) a sweep and write its results file; see :func:`run_sweep`.

    Order, so that a refused or failed start changes nothing: the arguments, the output is
    not the input, the output's lock (:mod:`cpd_sweep.lock`), the journal's state, the
    scheduler answering, and only then the journal is created (or continued). ``extend``:
    the results at ``out`` were made by an earlier version of the sweep file with fewer axis
    values; only the new points are computed (:mod:`cpd_sweep.sweep.extend`)."""
    t0 = time.perf_counter()
    git = GitQuery()  # in the background while the run starts (the history line needs it)
    try:
        if not isinstance(sweep, Sweep):
            sweep = load_sweep(sweep)
        if chunk_size is not None and not is_chunk_size(chunk_size):
            raise ValueError(f"chunk_size = {chunk_size!r}: must be a whole number >= 1 or "
                             "\"auto\"")
        if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int)
                                    or workers < 1):
            raise ValueError(f"workers = {workers!r}: must be a whole number >= 1")
        if resume and fresh:
            raise ValueError("--resume and --fresh exclude each other")
        c = sweep.compute
        compute = Compute(scheduler or c.scheduler, c.workers if workers is None else workers,
                          c.chunk_size if chunk_size is None else chunk_size)
        out = Path(out) if out else default_output(sweep)
        refuse_input_as_output(out, sweep.path)
        # before the lock and the journal, so a refused start leaves nothing behind
        check_sweep(sweep, out, compute)
        with output_lock(out):
            return _execute_locked(sweep, out, compute, resume, fresh, quiet, command, t0,
                                   extend, git)
    finally:
        git.result()  # the git processes reaped, whatever happened (no second wait)


def completed_results(out: Path, sweep: Sweep):
    """The results file ``out`` as a Dataset if it holds every point of this very sweep file
    (same sha256, nothing pending), else None."""
    try:
        ds = open_results(out)
    except Exception:  # noqa: BLE001 (absent, torn or not NetCDF: not a complete result)
        return None
    done = (ds.attrs.get("sweep_sha256") == sweep.sha256 and "status" in ds
            and int(ds.attrs.get("n_points", -1)) == sweep.grid.size
            and not (ds["status"].values == PointStatus.pending).any())
    return ds if done else None


def _execute_locked(sweep: Sweep, out: Path, compute: Compute, resume: bool, fresh: bool,
                    quiet: bool, command: str, t0: float, extend: bool,
                    git: GitQuery) -> SweepRun:
    jpath = journal_path(out)
    header = store.header_for(sweep)
    found = None  # what a journal to continue holds
    prior = {}  # --extend: the points of the results being extended, at their new indices
    if jpath.exists():  # we hold the lock: no live run writes it, so it is an interrupted run
        if not (resume or fresh):
            raise ValueError(f"{jpath} holds an interrupted run of this sweep: continue it "
                             "with --resume, or discard it with --fresh")
        if resume:
            found = check_resumable(jpath, header)
    if extend and found is None:  # (a killed extension resumes from its journal)
        prior, more = prior_points(out, sweep)
        header = {**header, **more}
    elif resume and not jpath.exists():
        ds = completed_results(out, sweep)
        stored = stored_points(out, sweep) if ds is None else None
        if stored is not None:  # a zarr store without its journal: resume from its status
            prior, more = stored
            header = {**header, **more}
        elif ds is None:
            raise ValueError(f"--resume: no interrupted run of this sweep writes {out} (no "
                             f"journal {jpath}); run it without --resume")
        else:
            failures = [(sweep.grid.describe(i), PointStatus(s).name, m) for i, (s, m) in
                        enumerate(zip(ds["status"].values.ravel(),
                                      ds["message"].values.ravel())) if s != PointStatus.ok]
            return SweepRun(ds, out, sweep.grid.size, sweep.grid.size, 0, failures,
                            {"total": time.perf_counter() - t0}, nothing_to_resume=True)
    resumed = found is not None
    on_disk = found.points if resumed else prior
    todo = [i for i in range(sweep.grid.size) if i not in on_disk]
    stability = sweep.output.analysis == "stability"  # no kernel runs: nothing to warm up
    if todo and not quiet:
        print(starting_line(sweep.name, compute, len(todo), len(on_disk), not stability),
              file=sys.stderr, flush=True)
    writer = store.results_writer(out, sweep, git)  # NetCDF at the end, or zarr as it goes
    t_client = time.perf_counter()
    with scheduler_client(compute, warm=bool(todo) and not stability, quiet=quiet) as client:
        t_client = time.perf_counter() - t_client
        # the scheduler answered: only now the journal, so a failed start leaves none behind
        journal = (Journal.resume(jpath, header, found) if resumed
                   else Journal.create(jpath, header))
        try:
            journal.add(prior.values(), computed=False)  # --extend, --resume of a store
            clear_temporaries(out)  # a killed writer's temporary files (we hold the lock)
            before = len(journal.points)
            # the cluster's real size (an address's workers, not --workers) sets the chunks
            threads = compute.workers if client is None else cluster_threads(client)
            n_chunk = (compute.chunk_size if compute.chunk_size != "auto"
                       else chunk_size_for(sweep, todo, threads))
            if sweep.continuation is not None and compute.chunk_size == "auto":
                n_chunk = segment_size(sweep, todo)  # consecutive points of one line
            skipped = (f"; {journal.skipped} damaged journal records skipped (their points "
                       "are computed again)" if journal.skipped else "")
            kind = "extend" if extend and not resumed else "resume" if resume else "run"
            journal.event(f"{kind}: {command or 'execute'} "
                          f"({compute.scheduler}, {threads} workers, chunk_size "
                          f"{n_chunk}); {before} of {sweep.grid.size} points on disk, "
                          f"{len(todo)} to compute{skipped}; git {git.result()[0][:12]}")
            writer.begin(journal.points, provenance(journal.header, journal.history())[0])
            t_setup = time.perf_counter()
            t_warm = warm_up() if todo and not stability else 0.0
            progress = Progress(sweep.name, sweep.grid.size, before, sum(
                r.status != PointStatus.ok for r in journal.points.values()), quiet)

            def on_result(records):
                journal.add(records)
                writer.add(records)  # after the journal: the store never runs ahead of it
                progress.update(records)

            trace_rows = tuple(TRACE_NAMES.index(n) for n in sweep.output.traces)
            if sweep.continuation is None:
                chunks, after, task = [[(i, sweep.grid.overrides(i)) for i in part]
                                       for part in chunked(todo, n_chunk)], None, run_chunk
            else:  # chains of tasks along the lines, from the last point on disk
                (chunks, after), task = line_segments(sweep, journal.points, n_chunk), \
                    run_segment
            t_fan = time.perf_counter()
            if stability:  # the leading root per point: the preset is all a task needs
                task, args = root_chunk, (sweep.preset,)
            elif chunks:
                args = (sweep.preset, sweep.solver, sweep.output.kernel_output, trace_rows,
                        prime_limits(sweep, todo, compute.scheduler), sweep.start,
                        sweep.output.save_state)
            t_limits = time.perf_counter() - t_fan
            if chunks:
                _fan_out(chunks, args, compute, on_result, progress.begin, client, task, after)
        except BaseException:
            writer.close()
            journal.close()
            raise
    try:
        t_done = time.perf_counter()
        progress.close()
        pending = sweep.grid.size - len(journal.points)
        if pending:  # never report (or write) points that did not run as a result
            raise IncompleteSweep(f"{pending} of {sweep.grid.size} points of {out} were not "
                                  f"computed; {out} is left as it was, the finished points "
                                  f"are in {jpath}: continue with --resume")
        failures = [(sweep.grid.describe(i), PointStatus(r.status).name, r.message)
                    for i, r in sorted(journal.points.items()) if r.status != PointStatus.ok]
        journal.event(f"finished: {journal.computed} points computed in "
                      f"{t_done - t_fan:.1f} s, {len(failures)} of {sweep.grid.size} not ok")
        history, attrs = provenance(journal.header, journal.history())
        # the user summaries: a live zarr store has those of the points it wrote already
        ds = writer.summarised(store.build_dataset(sweep, journal.points, history, git))
        ds.attrs.update(attrs)
        ds.attrs.update(audit(sweep, journal.points, quiet))  # [output] audit_points
        t_file = time.perf_counter()
        writer.finish(ds)
        t_file = time.perf_counter() - t_file
    finally:
        writer.close()
        journal.close()
    jpath.unlink()  # only now: the complete results file is in place
    t_end = time.perf_counter()
    todo = set(todo)
    kernel = sum(r.elapsed for r in journal.points.values() if r.index in todo)
    return SweepRun(ds, out, sweep.grid.size, before, journal.computed, failures, {
        # cluster_start: from the warm-up to the first task submitted (the stability limits,
        # "limits", included); compute: first task submitted -> last point in the journal;
        # cluster_stop: teardown; scheduler_start: a cluster's start (in "setup")
        "setup": t_setup - t0, "warm_up": t_warm, "scheduler_start": t_client,
        "limits": t_limits if chunks and not stability else 0.0,
        "cluster_start": progress.first - t_fan if chunks else 0.0,
        "compute": progress.latest - progress.first if chunks else 0.0,
        "cluster_stop": t_done - progress.latest if chunks else 0.0,
        "write": t_end - t_done, "write_file": t_file, "total": t_end - t0,
        "kernel_in_workers": kernel,  # (and each point's: per_point, by grid index)
        "per_point": {r.index: r.elapsed for r in journal.points.values() if r.index in todo},
        "chunk_size": n_chunk,
        # zarr: (points, seconds) of each write while running (benchmarks/bench_store.py)
        "live_writes": list(getattr(writer, "writes", ())),
        "live_first_queued": getattr(writer, "first_queued", None)}, skipped=journal.skipped)


def default_output(sweep: Sweep) -> Path:
    """The results path when none is given: ``[output] path``, else results/<name>.nc."""
    return Path(sweep.output.path) if sweep.output.path else Path("results") / f"{sweep.name}.nc"


def run_sweep(sweep: Sweep | str | Path, out: str | Path | None = None, **options):
    """Run a sweep file (or a parsed :class:`Sweep`) and write one NetCDF file.

    Parameters
    ----------
    sweep : Sweep, or the path of a sweep file
    out : path of the results file; default ``results/<sweep name>.nc``
    **options : ``scheduler`` ("threads", the default; "distributed" = LocalCluster,
        "synchronous", "processes" or ``tcp://host:port``), ``workers``, ``chunk_size`` (int
        or "auto"),
        ``resume``, ``fresh``, ``quiet``; they override the file's ``[compute]``

    Returns
    -------
    xarray.Dataset : what was written (one dimension per axis; ``status`` per point)

    With the "processes" or "distributed" scheduler, call it under
    ``if __name__ == "__main__":`` in a script (worker processes are spawned, not forked).
    """
    return execute(sweep, out, **options).dataset
