"""Run a sweep: chunks of grid points fanned out on dask, results streamed into the journal.

The only place that calls dask. Tasks are :func:`run_chunk` (module-level, so it pickles by
reference) over small inputs: ``(index, parameter overrides)`` pairs, the preset name and the
``Solver`` / ``Output`` dataclasses; they return :class:`~cpd_sweep.sweep.journal.PointRecord`
lists (summaries, decimated float32 traces). Finished chunks reach the driver, the only writer, as
they complete: for the local schedulers (synchronous, threads, processes) through a dask
callback that runs in the driver's thread, for ``distributed`` (a LocalCluster, the default, or
a scheduler address) through ``as_completed``. Every scheduler runs the same function on the
same inputs, so the numbers are identical bit for bit (no fast-math in the kernels; BLAS, used
by the stability limit, held to one thread so its rounding cannot depend on the scheduler).
"""
from __future__ import annotations

import contextlib
import logging
import math
import sys
import threading
import time
import uuid
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from threadpoolctl import threadpool_limits

from cpd_sweep.config import merged_params
from cpd_sweep.io import clear_temporaries, refuse_input_as_output
from cpd_sweep.lock import output_lock
from cpd_sweep.model.dataset import git_commit
from cpd_sweep.model.metrics import SUMMARY_NAMES
from cpd_sweep.model.outputs import TRACE_NAMES
from cpd_sweep.model.point import run_point
from cpd_sweep.model.solver import Output, Solver, Status
from cpd_sweep.model.stability import known_limits, remember_limits
from cpd_sweep.sweep import store
from cpd_sweep.sweep.grid import cost_groups, point_costs
from cpd_sweep.sweep.journal import (
    Journal,
    PointRecord,
    PointStatus,
    check_resumable,
    journal_path,
)
from cpd_sweep.sweep.preflight import check_sweep
from cpd_sweep.sweep.sweepfile import Compute, Sweep, is_address, is_chunk_size, load_sweep

# Points per task: at most about TARGET_TASK_S of estimated compute (so a kill loses little
# and progress moves), otherwise as few tasks as workers: distributed costs about 4 ms per task
# (measured), which is 20 % of a 2 s point at 18 ms. Chunks take every n-th point (strided),
# so each holds a mix of cheap and dear points and one task per worker still balances.
TARGET_TASK_S = 2.0
MAX_PRIMED_LIMITS = 16  # channel limits (two per string), see prime_limits


class _SingleThreadedBlas(contextlib.ContextDecorator):
    """Context manager (and decorator): BLAS held to one thread in this process while any sweep work runs in
    it (the driver's :func:`execute`, a task), restored when the last one leaves. The stability
    limit's eigenvalues of small matrices are up to 10x slower multithreaded (2 cores, 81 nodes,
    under load), and the thread count could change their rounding, hence ``dt = "auto"``. The
    BLAS setting is process-wide, so overlapping users (threads) are counted, not nested."""

    def __init__(self):
        self._lock = threading.Lock()
        self._users = 0
        self._limiter = None

    def __enter__(self):
        with self._lock:
            if self._users == 0:
                self._limiter = threadpool_limits(limits=1, user_api="blas")
            self._users += 1

    def __exit__(self, *exc):
        with self._lock:
            self._users -= 1
            if self._users == 0:
                self._limiter.restore_original_limits()
                self._limiter = None


single_threaded_blas = _SingleThreadedBlas()


def run_chunk(points: list, preset: str | None, solver: Solver, output: Output,
              trace_rows: tuple, limits: dict | None = None, start_state=None) -> list:
    """Run grid points (the dask task); a failing point becomes a record, never an exception.

    Parameters
    ----------
    points : list of (flat grid index, parameter overrides), validated by the driver
    preset : str or None; solver, output : Solver, Output (trace stride in steps)
    trace_rows : rows of ``RunResult.traces`` to return as float32, besides the time row [s]
    limits : stability limits the driver solved already (``stability.known_limits``)
    start_state : state.State of ``[initial] from_file``, for the points with initial_state
        "file"

    Returns
    -------
    list of PointRecord
    """
    with single_threaded_blas:
        remember_limits(limits or {})
        return [_point_record(index, overrides, preset, solver, output, trace_rows,
                              start_state) for index, overrides in points]


def _point_record(index, overrides, preset, solver, output, trace_rows,
                  start_state=None) -> PointRecord:
    """One grid point run into its record; a failure becomes a ``failed`` record.
    ``start_state`` is used by the points whose ``initial_state`` is ``"file"``."""
    start = time.perf_counter()
    try:
        p = merged_params(preset, overrides)
        if p.initial_state == "file":
            r = run_point(p, solver, output, start_state)
        else:
            r = run_point(p, solver, output)
    except Exception as exc:  # any failure of one point must not stop the sweep
        return PointRecord(index, PointStatus.failed, f"{type(exc).__name__}: {exc}",
                           _nan_summary(), elapsed=time.perf_counter() - start)
    bad = r.status != Status.ok
    msg = ["the state diverged (non-finite or blown up); the run stopped there"] if bad else []
    if r.history_out_of_range:
        msg.append(f"delay history clamped {r.history_out_of_range} times")
    has = bool(trace_rows) and r.traces.shape[1] > 0
    return PointRecord(
        index, PointStatus.non_finite if bad else PointStatus.ok, "; ".join(msg), r.summary,
        r.traces[0].copy() if has else None,
        r.traces[list(trace_rows)].astype("float32") if has else None, r.dt, r.n_steps,
        r.n_nodes, r.history_out_of_range, time.perf_counter() - start)


def _nan_summary():
    return np.full(len(SUMMARY_NAMES), np.nan)


def warm_up() -> float:
    """Compile (or load from the disk cache) the kernels with one tiny run; seconds taken.

    Called in the driver before any task starts, and on each distributed worker one after the
    other: concurrent first compiles of the same cached function race on the cache files.
    """
    start = time.perf_counter()
    # An 80-element pipe-only string: the size of the usual strings, so the first real point
    # does not pay the process's first eigenvalue problem of that size (LAPACK workspace, page
    # faults), yet a string no shipped sweep uses, so no point's own work is done here.
    p = merged_params(None, {"pipe_length": 2000.0, "collar_length": 0.0,
                             "element_length": 25.0})
    with single_threaded_blas:
        run_point(p, Solver(dt="auto", t_end=0.01), Output(stride=1))
    return time.perf_counter() - start


def prime_limits(sweep: Sweep, todo: list) -> dict:
    """RK4 stability limits of the grid's distinct strings (one point per
    ``grid.cost_groups`` group, so the time does not grow with the points that share a
    string), solved once here in the driver, to hand to every task; each worker would otherwise
    solve them again (about 15 ms per 81-node string: the main fixed cost of a task of short
    runs). Skipped (empty) when the grid has more than MAX_PRIMED_LIMITS / 2 distinct strings:
    those are better solved in parallel by the workers. ``todo`` (the points still to run) only
    says whether there is anything to prime for."""
    if not todo:
        return {}
    from cpd_sweep.model.chain import build_chain
    from cpd_sweep.model.point import resolve_dt
    before = len(known_limits())
    for index in cost_groups(sweep.grid, sweep.solver)[0].tolist():  # one point per string
        p = merged_params(sweep.preset, sweep.grid.overrides(index), prefix="")
        try:
            resolve_dt(p, build_chain(p), sweep.solver)
        except ValueError:  # the point fails in its task, with its own message
            pass
        if len(known_limits()) - before > MAX_PRIMED_LIMITS:
            return {}
    return known_limits()


def chunk_size_for(sweep: Sweep, todo: list, workers: int) -> int:
    """Points per task for ``chunk_size = "auto"`` (see TARGET_TASK_S)."""
    costs = point_costs(sweep.grid, sweep.preset, sweep.solver, exact=False)
    per_point = costs.seconds() / max(sweep.grid.size, 1)
    by_time = math.ceil(TARGET_TASK_S / max(per_point, 1e-6))
    return max(1, min(by_time, math.ceil(len(todo) / workers)))


def chunked(todo: list, size: int) -> list:
    """``todo`` in ceil(len / size) strided chunks of at most ``size`` points each."""
    n = math.ceil(len(todo) / size) if todo else 0
    return [todo[k::n] for k in range(n)]


class Progress:
    """Points done of total, rate, ETA and failures on stderr (throttled)."""

    def __init__(self, name: str, total: int, done: int, failed: int, quiet: bool, stream=None):
        self.name, self.total, self.done, self.quiet = name, total, done, quiet
        self.stream = stream or sys.stderr
        self.start_done, self.failed = done, failed
        self.start = self.last = self.first = self.latest = time.perf_counter()
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()

    def update(self, records) -> None:
        self.done += len(records)
        self.failed += sum(r.status != PointStatus.ok for r in records)
        now = self.latest = time.perf_counter()
        if not self.quiet and (now - self.last >= (0.2 if self.tty else 2.0)
                               or self.done == self.total):
            self.last = now
            rate = (self.done - self.start_done) / max(now - self.start, 1e-9)
            eta = (self.total - self.done) / rate if rate > 0 else float("inf")
            line = (f"{self.name}: {self.done}/{self.total} points, {rate:.3g} points/s, "
                    f"ETA {_duration(eta)}, {self.failed} failed")
            self.stream.write(("\r" + line if self.tty else line + "\n"))
            self.stream.flush()

    def begin(self) -> None:
        """Start the rate clock (when the first task is submitted, not at cluster start)."""
        self.start = self.last = self.first = time.perf_counter()

    def close(self) -> None:
        if self.tty and not self.quiet:
            self.stream.write("\n")


def _duration(s: float) -> str:
    if not math.isfinite(s):
        return "?"
    if s < 10:
        return f"{s:.2g} s"
    return f"{s:.0f} s" if s < 120 else f"{s / 60:.0f} min" if s < 7200 else f"{s / 3600:.1f} h"


LOCAL_SCHEDULERS = ("synchronous", "threads", "processes")
CONNECT_TIMEOUT_S = 5.0  # to reach a scheduler by address (dask's default is 30 s)


@contextmanager
def scheduler_client(compute: Compute, warm: bool = True):
    """The distributed Client of ``compute`` (None for dask's local schedulers), connected and
    with every worker warmed up (:func:`warm_up`, one worker at a time: no race on the numba
    cache), for the ``with`` block; an address that does not answer fails in seconds."""
    if compute.scheduler in LOCAL_SCHEDULERS:
        yield None
        return
    from distributed import Client, LocalCluster

    cluster = None
    if is_address(compute.scheduler):
        try:
            client = Client(compute.scheduler, timeout=CONNECT_TIMEOUT_S)
        except Exception as exc:  # noqa: BLE001 (refused, timed out, or not a dask scheduler)
            raise OSError(f"scheduler {compute.scheduler}: no dask scheduler answered within "
                          f"{CONNECT_TIMEOUT_S:g} s ({type(exc).__name__}: {exc})") from None
    else:
        cluster = LocalCluster(n_workers=compute.workers, threads_per_worker=1,
                               processes=True, dashboard_address=None,
                               silence_logs=logging.CRITICAL)  # no teardown chatter
        client = Client(cluster)
    try:
        if warm:
            for worker in client.nthreads():
                client.run(warm_up, workers=[worker])
        yield client
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def _fan_out(chunks, args, compute: Compute, on_result, on_start=lambda: None,
             client=None) -> None:
    """Run ``run_chunk(chunk, *args)`` for every chunk; ``on_result(records)`` in the driver
    as each finishes. A task that dies (e.g. a killed worker) fails its points, not the sweep.
    ``on_start()`` is called just before the first task is submitted. ``client``: from
    :func:`scheduler_client` (None for the local schedulers)."""
    import dask

    token = uuid.uuid4().hex[:8]
    keys = {f"cpd-chunk-{token}-{k}": c for k, c in enumerate(chunks)}
    tasks = [dask.delayed(run_chunk, pure=False)(c, *args, dask_key_name=key)
             for key, c in keys.items()]
    if client is None:
        from dask.callbacks import Callback

        class Sink(Callback):
            def _posttask(self, key, result, dsk, state, worker_id):
                if key in keys:
                    on_result(result)

        on_start()
        with Sink():  # chunksize=1: dask would otherwise hand out (and return) 6 at a time
            dask.compute(*tasks, scheduler=compute.scheduler, num_workers=compute.workers,
                         chunksize=1)
        return
    from distributed import as_completed

    on_start()
    futures = client.compute(tasks)
    chunk_of = {f.key: keys[f.key] for f in futures}
    # with_results: the result travels with the completion notice (no second round trip)
    for fut, records in as_completed(futures, with_results=True, raise_errors=False):
        if fut.status != "finished":  # the task itself died: its points failed
            exc = records[1] if isinstance(records, tuple) else records
            msg = f"task failed: {type(exc).__name__}: {exc}"
            records = [PointRecord(i, PointStatus.failed, msg, _nan_summary())
                       for i, _ in chunk_of[fut.key]]
        on_result(records)
        fut.release()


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
            quiet: bool = False, command: str = "") -> SweepRun:
    """Run (or resume) a sweep and write its results file; see :func:`run_sweep`.

    Order, so that a refused or failed start changes nothing: the arguments, the output is
    not the input, the output's lock (:mod:`cpd_sweep.lock`), the journal's state, the
    scheduler answering, and only then the journal is created (or continued)."""
    t0 = time.perf_counter()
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
    out = Path(out) if out else Path("results") / f"{sweep.name}.nc"
    refuse_input_as_output(out, sweep.path)
    # before the lock and the journal, so a refused start leaves nothing behind
    check_sweep(sweep, out, compute)
    with output_lock(out):
        return _execute_locked(sweep, out, compute, resume, fresh, quiet, command, t0)


def completed_results(out: Path, sweep: Sweep):
    """The results file ``out`` as a Dataset if it holds every point of this very sweep file
    (same sha256, nothing pending), else None."""
    import xarray as xr
    try:
        ds = xr.load_dataset(out)
    except Exception:  # noqa: BLE001 (absent, torn or not NetCDF: not a complete result)
        return None
    done = (ds.attrs.get("sweep_sha256") == sweep.sha256 and "status" in ds
            and int(ds.attrs.get("n_points", -1)) == sweep.grid.size
            and not (ds["status"].values == PointStatus.pending).any())
    return ds if done else None


def _execute_locked(sweep: Sweep, out: Path, compute: Compute, resume: bool, fresh: bool,
                    quiet: bool, command: str, t0: float) -> SweepRun:
    jpath = journal_path(out)
    header = store.header_for(sweep)
    found = None  # what a journal to continue holds
    if jpath.exists():  # we hold the lock: no live run writes it, so it is an interrupted run
        if not (resume or fresh):
            raise ValueError(f"{jpath} holds an interrupted run of this sweep: continue it "
                             "with --resume, or discard it with --fresh")
        if resume:
            found = check_resumable(jpath, header)
    elif resume:
        ds = completed_results(out, sweep)
        if ds is None:
            raise ValueError(f"--resume: no interrupted run of this sweep writes {out} (no "
                             f"journal {jpath}); run it without --resume")
        failures = [(sweep.grid.describe(i), PointStatus(s).name, m) for i, (s, m) in
                    enumerate(zip(ds["status"].values.ravel(), ds["message"].values.ravel()))
                    if s != PointStatus.ok]
        return SweepRun(ds, out, sweep.grid.size, sweep.grid.size, 0, failures,
                        {"total": time.perf_counter() - t0}, nothing_to_resume=True)
    resumed = found is not None
    on_disk = found.points if resumed else {}
    todo = [i for i in range(sweep.grid.size) if i not in on_disk]
    with scheduler_client(compute, warm=bool(todo)) as client:
        # the scheduler answered: only now the journal, so a failed start leaves none behind
        journal = (Journal.resume(jpath, header, found) if resumed
                   else Journal.create(jpath, header))
        try:
            clear_temporaries(out)  # a killed writer's temporary files (we hold the lock)
            before = len(journal.points)
            n_chunk = (compute.chunk_size if compute.chunk_size != "auto"
                       else chunk_size_for(sweep, todo, compute.workers))
            skipped = (f"; {journal.skipped} damaged journal records skipped (their points "
                       "are computed again)" if journal.skipped else "")
            journal.event(f"{'resume' if resumed else 'run'}: {command or 'execute'} "
                          f"({compute.scheduler}, {compute.workers} workers, chunk_size "
                          f"{n_chunk}); {before} of {sweep.grid.size} points on disk, "
                          f"{len(todo)} to compute{skipped}; git {git_commit()[:12]}")
            t_setup = time.perf_counter()
            t_warm = warm_up() if todo else 0.0
            progress = Progress(sweep.name, sweep.grid.size, before, sum(
                r.status != PointStatus.ok for r in journal.points.values()), quiet)

            def on_result(records):
                journal.add(records)
                progress.update(records)

            trace_rows = tuple(TRACE_NAMES.index(n) for n in sweep.output.traces)
            chunks = [[(i, sweep.grid.overrides(i)) for i in part]
                      for part in chunked(todo, n_chunk)]
            t_fan = time.perf_counter()
            if chunks:
                _fan_out(chunks, (sweep.preset, sweep.solver, sweep.output.kernel_output,
                                  trace_rows, prime_limits(sweep, todo), sweep.start),
                         compute, on_result, progress.begin, client)
        except BaseException:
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
        ds = store.build_dataset(sweep, journal.points, journal.history())
        store.write_results(ds, out)
    finally:
        journal.close()
    jpath.unlink()  # only now: the complete results file is in place
    t_end = time.perf_counter()
    todo = set(todo)
    kernel = sum(r.elapsed for r in journal.points.values() if r.index in todo)
    return SweepRun(ds, out, sweep.grid.size, before, journal.computed, failures, {
        # cluster_start: imports, cluster and worker warm-up until the first task is submitted;
        # compute: first task submitted -> last point in the journal; cluster_stop: teardown
        "setup": t_setup - t0, "warm_up": t_warm,
        "cluster_start": progress.first - t_fan if chunks else 0.0,
        "compute": progress.latest - progress.first if chunks else 0.0,
        "cluster_stop": t_done - progress.latest if chunks else 0.0,
        "write": t_end - t_done, "total": t_end - t0, "kernel_in_workers": kernel,
        "chunk_size": n_chunk}, skipped=journal.skipped)


def run_sweep(sweep: Sweep | str | Path, out: str | Path | None = None, **options):
    """Run a sweep file (or a parsed :class:`Sweep`) and write one NetCDF file.

    Parameters
    ----------
    sweep : Sweep, or the path of a sweep file
    out : path of the results file; default ``results/<sweep name>.nc``
    **options : ``scheduler`` ("distributed" = LocalCluster, "synchronous", "threads",
        "processes" or ``tcp://host:port``), ``workers``, ``chunk_size`` (int or "auto"),
        ``resume``, ``fresh``, ``quiet``; they override the file's ``[compute]``

    Returns
    -------
    xarray.Dataset : what was written (one dimension per axis; ``status`` per point)

    With the "processes" or "distributed" scheduler, call it under
    ``if __name__ == "__main__":`` in a script (worker processes are spawned, not forked).
    """
    return execute(sweep, out, **options).dataset
