"""The driver's per-task work (journal record, results writer, progress) in a thread of its own
while dask's local pools run the points (used by ``schedule._fan_out``)."""
from __future__ import annotations

import queue
import threading


class Drain:
    """``on_result`` in a thread of its own, in order. dask's local schedulers hand a worker
    its next task only after the driver's callback for the last one returns, so the journal's
    work (a record flushed, an fsync at most once a second: 1-4 ms) would sit between a
    worker's tasks (19 ms in 60 s runs of 4 tasks; benchmarks/README.md, "Short sweeps,
    round 2"). An error in ``on_result`` (e.g. a full disk) is raised in the driver at the
    next finished task, which stops the fan-out, or by :meth:`close`; the results after it
    are dropped (their points are rerun by ``--resume``)."""

    def __init__(self, on_result):
        self.on_result, self.error = on_result, None
        self.queue: queue.SimpleQueue = queue.SimpleQueue()
        self.done = threading.Event()  # set when the thread has left its loop
        self.thread = threading.Thread(target=self._run, name="cpd-sweep-results",
                                       daemon=True)
        self.thread.start()

    def _run(self) -> None:
        try:
            while (records := self.queue.get()) is not None:
                if self.error is None:
                    try:
                        self.on_result(records)
                    except BaseException as exc:  # noqa: BLE001 (raised in the driver)
                        self.error = exc
        finally:
            self.done.set()

    def put(self, records) -> None:
        if self.error is not None:
            raise self.error
        self.queue.put(records)

    def close(self, reraise: bool = True) -> None:
        """Wait until every queued result went through ``on_result``. A Ctrl-C (or any
        exception a signal handler raises) while waiting is held until then and raised after:
        the queued results are finished points, a few ms of journal work each, and the caller
        closes the journal next (``Thread.join`` interrupted would return with the thread
        still writing). A second one is raised at once (a journal that hangs; the points
        not yet recorded are rerun by ``--resume``)."""
        self.queue.put(None)
        held = None
        while not self.done.is_set():
            try:
                self.done.wait(0.5)
            except BaseException as exc:  # (re-raised below)
                if held is not None:
                    raise
                held = exc
        if held is not None:
            raise held
        if reraise and self.error is not None:
            raise self.error
