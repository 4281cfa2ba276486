"""The work of one dask task: grid points run into journal records (a failing point becomes a
record, never an exception), with BLAS held to one thread while sweep work runs, and the
kernels' warm-up. Module-level functions, so that tasks pickle by reference.
"""
from __future__ import annotations

import contextlib
import fcntl
import os
import tempfile
import threading
import time
import zlib
from pathlib import Path

import numpy as np
from threadpoolctl import ThreadpoolController

from cpd_sweep.config import merged_params
from cpd_sweep.model.metrics import SUMMARY_NAMES
from cpd_sweep.model.point import run_point
from cpd_sweep.model.root_dataset import ROOT_NAMES, leading_root
from cpd_sweep.model.solver import Output, Solver, Status
from cpd_sweep.model.stability import remember_limits
from cpd_sweep.sweep.records import PointRecord, PointStatus


class _SingleThreadedBlas(contextlib.ContextDecorator):
    """Context manager (and decorator): BLAS held to one thread in this process while any sweep
    work runs in it (the driver's :func:`execute`, a task), restored when the last one leaves. The stability
    limit's eigenvalues of small matrices are up to 10x slower multithreaded (2 cores, 81 nodes,
    under load), and the thread count could change their rounding, hence ``dt = "auto"``. The
    BLAS setting is process-wide, so overlapping users (threads) are counted, not nested."""

    def __init__(self):
        self._lock = threading.Lock()
        self._users = 0
        self._limiter = None
        self._controller = None

    def __enter__(self):
        with self._lock:
            if self._users == 0:
                if self._controller is None:  # finding the loaded libraries: once (2-5 ms)
                    self._controller = ThreadpoolController()
                self._limiter = self._controller.limit(limits=1, user_api="blas")
            self._users += 1

    def __exit__(self, *exc):
        with self._lock:
            self._users -= 1
            if self._users == 0:
                self._limiter.restore_original_limits()
                self._limiter = None


single_threaded_blas = _SingleThreadedBlas()


def run_chunk(points: list, preset: str | None, solver: Solver, output: Output,
              trace_rows: tuple, limits: dict | None = None, start_state=None,
              keep_state: bool = False) -> list:
    """Run grid points (the dask task); a failing point becomes a record, never an exception.

    Parameters
    ----------
    points : list of (flat grid index, parameter overrides), validated by the driver
    preset : str or None; solver, output : Solver, Output (trace stride in steps)
    trace_rows : rows of ``RunResult.traces`` to return as float32, besides the time row [s]
    limits : stability limits the driver solved already (``stability.known_limits``; empty
        for the threads scheduler, whose tasks share the driver's memo)
    start_state : state.State of ``[initial] from_file``, for the points with initial_state
        "file"
    keep_state : keep each ok point's final state in its record (``output.save_state``)

    Returns
    -------
    list of PointRecord
    """
    with single_threaded_blas:
        remember_limits(limits or {})
        return [_point_record(index, overrides, preset, solver, output, trace_rows,
                              start_state, keep_state) for index, overrides in points]


def _point_record(index, overrides, preset, solver, output, trace_rows,
                  start_state=None, keep_state: bool = False) -> PointRecord:
    """One grid point run into its record; a failure becomes a ``failed`` record.
    ``start_state`` is used by the points whose ``initial_state`` is ``"file"``;
    ``keep_state``: the record keeps the final state of a point that ended ok."""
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
    msg.extend(r.warnings)
    has = bool(trace_rows) and r.traces.shape[1] > 0
    return PointRecord(
        index, PointStatus.non_finite if bad else PointStatus.ok, "; ".join(msg), r.summary,
        r.traces[0].copy() if has else None,
        r.traces[list(trace_rows)].astype("float32") if has else None, r.dt, r.n_steps,
        r.n_nodes, r.history_out_of_range, time.perf_counter() - start,
        r.final_state if keep_state and not bad else None,
        r.step_choice.estimate if r.step_choice is not None else float("nan"))


def root_chunk(points: list, preset: str | None) -> list:
    """The dask task of a stability sweep (``output.analysis = "stability"``): each point's
    leading characteristic root (``model.root_dataset.leading_root``) into a record whose
    summary is ``ROOT_NAMES`` (growth rate [1/s], frequency [Hz], unstable root count); a
    failing point becomes a ``failed`` record, never an exception."""
    records = []
    with single_threaded_blas:
        for index, overrides in points:
            start = time.perf_counter()
            try:
                root = leading_root(merged_params(preset, overrides))
                status, message = PointStatus.ok, ""
                summary = np.array([float(root[k]) for k in ROOT_NAMES])
            except Exception as exc:  # any failure of one point must not stop the sweep
                status, message = PointStatus.failed, f"{type(exc).__name__}: {exc}"
                summary = _nan_summary(len(ROOT_NAMES))
            records.append(PointRecord(index, status, message, summary,
                                       elapsed=time.perf_counter() - start))
    return records


def _nan_summary(n: int = len(SUMMARY_NAMES)):
    return np.full(n, np.nan)


# in the temporary folder, one per user and numba cache folder (whose files the compiles share)
WARM_UP_LOCK = "cpd_sweep_warm_up_{uid}_{cache}.lock"


def warm_up() -> float:
    """Compile (or load from the disk cache) the kernels with one tiny run; seconds taken.

    Called in the driver before any task starts and on each distributed worker
    (``sweep.warm_plugin.WarmUp``). Concurrent first compiles of the same cached function
    race on the cache files, so the processes of one machine that share a numba cache take
    turns (an exclusive ``flock`` on a file in the temporary folder, released by the kernel
    if a holder dies).
    """
    start = time.perf_counter()
    # A 2-element pipe-only string, which no sweep uses (so no point's own work is done here):
    # the same compiled kernels as any string, and its step limit, solved for dt = "auto",
    # is a 6 x 6 eigenvalue problem (well under 1 ms). The 80-element string used before cost
    # one 160 x 160 problem (15-20 ms, 5-7 % of a 15-point grid of 2 s runs) that no point
    # needed: the grid's own strings are solved later, by the driver for processes and
    # distributed (``schedule.prime_limits``, handed to every task), by the first points for
    # threads and synchronous (which share this process's memo).
    p = merged_params(None, {"pipe_length": 50.0, "collar_length": 0.0,
                             "element_length": 25.0})
    cache = zlib.crc32(os.environ.get("NUMBA_CACHE_DIR", "").encode())
    path = Path(tempfile.gettempdir()) / WARM_UP_LOCK.format(uid=os.getuid(), cache=cache)
    with open(path, "a") as lock, single_threaded_blas:
        fcntl.flock(lock, fcntl.LOCK_EX)  # waits for the process compiling now
        try:
            run_point(p, Solver(dt="stable", t_end=0.01), Output(stride=1))
        finally:
            fcntl.flock(lock, fcntl.LOCK_UN)
    return time.perf_counter() - start
