"""With dask's local pools the driver's per-task work (journal, writer, progress) runs in a
thread of its own (``drain.Drain``), so a worker's next task does not wait for it: the
results still arrive in order, all of them, before the fan-out returns; an error there (e.g.
a full disk) still stops the sweep with that error, the old results file left as it was."""
import signal
import threading
import time

import pytest
from test_sweep_files import TINY

from cpd_sweep.sweep import drain as results_drain
from cpd_sweep.sweep import schedule
from cpd_sweep.sweep.engine import execute
from cpd_sweep.sweep.journal import Journal, journal_path
from cpd_sweep.sweep.sweepfile import Compute, parse_sweep


def test_results_arrive_in_order_in_another_thread_before_close_returns():
    seen, gate = [], threading.Event()

    def on_result(records):
        gate.wait(10)  # the driver goes on while the journal is busy
        seen.append((records, threading.current_thread().name))

    drain = results_drain.Drain(on_result)
    for k in range(5):
        drain.put([k])
    assert seen == []  # (nothing written yet: the gate is closed)
    gate.set()
    drain.close()
    assert [r for r, _ in seen] == [[0], [1], [2], [3], [4]]
    assert {who for _, who in seen} == {"cpd-sweep-results"}


def test_an_error_of_the_journal_stops_the_sweep_with_that_error(tmp_path, monkeypatch):
    out = tmp_path / "tiny.nc"
    out.write_bytes(b"previous results")
    real, calls = Journal.add, []

    def fails_second(self, records, computed=True):
        calls.append(len(list(records)) if computed else 0)
        if computed and len(calls) >= 2:
            raise OSError(28, "No space left on device (test)")
        return real(self, records, computed)

    monkeypatch.setattr(Journal, "add", fails_second)
    with pytest.raises(OSError, match="No space left"):
        execute(parse_sweep(TINY), out, scheduler="threads", workers=1, chunk_size=1,
                quiet=True)
    assert out.read_bytes() == b"previous results"
    assert journal_path(out).exists()  # the points before the error: --resume continues


def _interrupt_main_thread_after(seconds: float) -> threading.Timer:
    """SIGINT to the main thread (Python raises KeyboardInterrupt there) after ``seconds``."""
    timer = threading.Timer(seconds, signal.pthread_kill,
                            (threading.main_thread().ident, signal.SIGINT))
    timer.start()
    return timer


def test_a_ctrl_c_while_closing_waits_for_every_queued_result_then_is_raised():
    # The engine closes the journal right after close() returns or raises: a result still
    # being written then would be lost (a finished point rerun by --resume, or worse).
    seen = []

    def slow_journal(records):
        time.sleep(0.05)
        seen.append(records)

    drain = results_drain.Drain(slow_journal)
    for k in range(6):
        drain.put([k])
    timer = _interrupt_main_thread_after(0.06)  # during the wait: 6 x 50 ms are queued
    with pytest.raises(KeyboardInterrupt):
        drain.close()
    timer.join()
    assert seen == [[k] for k in range(6)]
    assert not drain.thread.is_alive() or drain.done.is_set()


def test_another_failure_after_a_journal_error_keeps_the_journal_error_as_its_cause():
    journal_failed = threading.Event()

    def journal_fails(records):
        journal_failed.set()
        raise OSError(28, "No space left on device (test)")

    def task(chunk):
        if chunk == "second":  # (on the other worker) fails after the journal did
            assert journal_failed.wait(10)
            raise ValueError("the second task failed (test)")
        return [chunk]

    with pytest.raises(ValueError, match="second task") as info:
        schedule._fan_out(["first", "second"], (), Compute(scheduler="threads", workers=2),
                          journal_fails, task=task)
    assert isinstance(info.value.__cause__, OSError)
