"""How a sweep's points reach the workers; the only place that calls dask.

Chunk sizes, the stability limits solved once in the driver, the scheduler client (a local
scheduler, a LocalCluster, or an address), and the fan-out. Tasks take small inputs:
``(index, parameter overrides)`` pairs, the preset name and the ``Solver`` / ``Output``
dataclasses, and return :class:`~cpd_sweep.sweep.records.PointRecord` lists. Finished chunks
reach the driver, the only writer, as they complete: for the local schedulers (synchronous,
threads, processes) through a dask callback that runs in the driver's thread, for
``distributed`` through ``as_completed``. Also the progress line.
"""
from __future__ import annotations

import logging
import math
import sys
import time
import uuid
from contextlib import contextmanager

from cpd_sweep.config import merged_params
from cpd_sweep.model.stability import known_limits
from cpd_sweep.sweep.drain import Drain
from cpd_sweep.sweep.grid import cost_groups, point_costs
from cpd_sweep.sweep.pacing import Pacer
from cpd_sweep.sweep.records import PointRecord, PointStatus
from cpd_sweep.sweep.sweepfile import Compute, Sweep, is_address
from cpd_sweep.sweep.tasks import _nan_summary, run_chunk

# Points per task: at most about TARGET_TASK_S of estimated compute (so a kill loses little
# and progress moves), otherwise as few tasks as workers: distributed costs about 4 ms per task
# (measured), which is 20 % of a 2 s point at 18 ms. Chunks take every n-th point (strided),
# so each holds a mix of cheap and dear points and one task per worker still balances.
TARGET_TASK_S = 2.0
# Wall time of one stability point (leading_root of the 81-node paper string: 0.1 s measured
# under load, rounded up), for chunk sizes and the dry run's estimate only
ROOT_POINT_S = 0.2


MAX_PRIMED_LIMITS = 16  # channel limits (two per string), see prime_limits


# schedulers whose tasks run in the driver's process: they share its memo of the limits
SHARED_MEMO_SCHEDULERS = ("synchronous", "threads")


def prime_limits(sweep: Sweep, todo: list, scheduler: str = "distributed") -> dict:
    """RK4 stability limits of the grid's distinct strings (one point per
    ``grid.cost_groups`` group, so the time does not grow with the points that share a
    string), solved once here in the driver, to hand to every task; each worker process would
    otherwise solve them again (about 15 ms per 81-node string: the main fixed cost of a task
    of short runs). Skipped (empty) when the grid has more than MAX_PRIMED_LIMITS / 2 distinct
    strings: those are better solved in parallel by the workers; and for a ``scheduler`` whose
    tasks share this process's memo (SHARED_MEMO_SCHEDULERS): there the first points solve
    them, in parallel (one channel each, none twice: ``stability.remembered_all``), instead of
    the driver before any point starts. ``todo`` (the points still to run) only says whether
    there is anything to prime for."""
    if not todo or scheduler in SHARED_MEMO_SCHEDULERS:
        return {}
    from cpd_sweep.model.plan import plan_point
    before = len(known_limits())
    for index in cost_groups(sweep.grid, sweep.solver)[0].tolist():  # one point per string
        p = merged_params(sweep.preset, sweep.grid.overrides(index), prefix="")
        plan_point(p, sweep.solver)  # a rejected step fails in its task, with its own message
        if len(known_limits()) - before > MAX_PRIMED_LIMITS:
            return {}
    return known_limits()


def chunk_size_for(sweep: Sweep, todo: list, workers: int) -> int:
    """Points per task for ``chunk_size = "auto"`` (see TARGET_TASK_S)."""
    if sweep.output.analysis == "stability":
        per_point = ROOT_POINT_S
    else:
        costs = point_costs(sweep.grid, sweep.preset, sweep.solver, exact=False)
        per_point = costs.seconds() / max(sweep.grid.size, 1)
    by_time = math.ceil(TARGET_TASK_S / max(per_point, 1e-6))
    return max(1, min(by_time, math.ceil(len(todo) / workers)))


def chunked(todo: list, size: int) -> list:
    """``todo`` in ceil(len / size) strided chunks of at most ``size`` points each."""
    n = math.ceil(len(todo) / size) if todo else 0
    return [todo[k::n] for k in range(n)]


class Progress(Pacer):
    """Points done of total, rate, ETA and failures on stderr (throttled: ``sweep.pacing``)."""

    def __init__(self, name: str, total: int, done: int, failed: int, quiet: bool, stream=None):
        super().__init__(stream)
        self.name, self.total, self.done, self.quiet = name, total, done, quiet
        self.start_done, self.failed = done, failed
        self.first = self.latest = self.start

    def update(self, records) -> None:
        self.done += len(records)
        self.failed += sum(r.status != PointStatus.ok for r in records)
        now = self.latest = time.perf_counter()
        if not self.quiet and self.due(now, self.done == self.total):
            rate, eta = self.rate_eta(now, self.done - self.start_done, self.total - self.done)
            self.show(f"{self.name}: {self.done}/{self.total} points, {rate:.3g} points/s, "
                      f"ETA {_duration(eta)}, {self.failed} failed")

    def begin(self) -> None:
        """Start the rate clock (when the first task is submitted, not at cluster start)."""
        self.start = self.last = self.first = time.perf_counter()

    def close(self) -> None:
        if self.tty and not self.quiet:
            self.stream.write("\n")


def starting_line(name: str, compute: Compute, n_todo: int, n_on_disk: int,
                  kernel: bool = True) -> str:
    """The first progress line of a sweep, printed before the workers start: what is done
    while they start and load (or compile) the kernel, which takes seconds to a minute."""
    if compute.scheduler == "synchronous":
        where = "running in this process"
    elif is_address(compute.scheduler):
        where = f"connecting to the dask scheduler at {compute.scheduler}"
    else:
        where = f"starting {compute.workers} {compute.scheduler} worker(s)"
    load = (", loading the compiled kernel (compiled once per source version, about a minute "
            "the first time)") if kernel else ""
    return f"{name}: {n_todo} points to compute ({n_on_disk} on disk); {where}{load} ..."


def _duration(s: float) -> str:
    if not math.isfinite(s):
        return "?"
    if s < 10:
        return f"{s:.2g} s"
    return f"{s:.0f} s" if s < 120 else f"{s / 60:.0f} min" if s < 7200 else f"{s / 3600:.1f} h"


LOCAL_SCHEDULERS = ("synchronous", "threads", "processes")


CONNECT_TIMEOUT_S = 5.0  # to reach a scheduler by address (dask's default is 30 s)


def cluster_threads(client) -> int:
    """Threads of the cluster behind ``client`` right now (the real size, whatever
    ``--workers`` says); at least 1."""
    return max(1, sum(client.nthreads().values()))


def dashboard_line(client) -> str:
    """Where the cluster's dask dashboard is, for the start of a run."""
    if "dashboard" not in client.scheduler_info().get("services", {}):
        return "dask dashboard: not served by this scheduler"
    return f"dask dashboard: {client.dashboard_link}"


@contextmanager
def scheduler_client(compute: Compute, warm: bool = True, quiet: bool = True):
    """The distributed Client of ``compute`` (None for dask's local schedulers), connected and,
    with ``warm``, with the :class:`~cpd_sweep.sweep.warm_plugin.WarmUp` plugin registered: every
    worker, and every worker that joins later, warms the kernels up before it takes tasks
    (taking turns on one machine: no race on the numba cache). A LocalCluster serves its
    dashboard on a free port (two sweeps at once do not fight over 8787); the link goes to
    stderr unless ``quiet``. An address that does not answer fails in seconds. On a cluster
    given by address the plugin is removed again at the end."""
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
                               processes=True, dashboard_address=":0",  # a free port
                               silence_logs=logging.CRITICAL)  # no teardown chatter
        client = Client(cluster)
    registered = False
    try:
        if not quiet:
            print(dashboard_line(client), file=sys.stderr, flush=True)
        if warm:
            from cpd_sweep.sweep.warm_plugin import WarmUp
            client.register_plugin(WarmUp())  # waits for the workers there now
            registered = True
        yield client
    finally:
        if registered and cluster is None:  # leave a shared cluster as it was
            try:
                client.unregister_worker_plugin(WarmUp.name)
            except Exception:  # noqa: BLE001 (the cluster may be gone; nothing to undo)
                pass
        client.close()
        if cluster is not None:
            cluster.close()


def _fan_out(chunks, args, compute: Compute, on_result, on_start=lambda: None,
             client=None, task=run_chunk, after=None) -> None:
    """Run ``task(chunk, *args)`` for every chunk; ``on_result(records)`` in the driver
    as each finishes. A task that dies (e.g. a killed worker) fails its points, not the sweep.
    ``on_start()`` is called just before the first task is submitted. ``client``: from
    :func:`scheduler_client` (None for the local schedulers). With ``after`` (continuation
    sweeps, ``continuation.line_segments``) a task is ``task(chunk, previous, *args)``:
    ``previous`` is the result of chunk number ``after[k]`` (it waits for it), or
    ``after[k]`` itself if that is None or a list of records."""
    import dask

    token = uuid.uuid4().hex[:8]
    keys = {f"cpd-chunk-{token}-{k}": c for k, c in enumerate(chunks)}
    tasks = []
    for k, (key, c) in enumerate(keys.items()):
        if after is None:
            tasks.append(dask.delayed(task, pure=False)(c, *args, dask_key_name=key))
            continue
        prev = after[k]
        prev = tasks[prev] if isinstance(prev, int) else dask.delayed(prev, traverse=False)
        tasks.append(dask.delayed(task, pure=False)(c, prev, *args, dask_key_name=key))
    if client is None:
        from dask.callbacks import Callback

        drain = Drain(on_result) if compute.scheduler != "synchronous" else None

        class Sink(Callback):
            def _posttask(self, key, result, dsk, state, worker_id):
                if key in keys:
                    (drain.put if drain else on_result)(result)

        on_start()
        try:
            with Sink():  # chunksize=1: dask would otherwise hand out (and return) 6 at a time
                dask.compute(*tasks, scheduler=compute.scheduler,
                             num_workers=compute.workers, chunksize=1)
            if drain:
                drain.close()  # (inside the try: a Ctrl-C here still waits for the journal)
        except BaseException as exc:
            if drain:
                drain.close(reraise=False)  # the points finished so far still reach the journal
                if drain.error is not None and drain.error is not exc:
                    raise exc from drain.error  # (the journal's error is not hidden)
            raise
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
