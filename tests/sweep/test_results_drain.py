"""With dask's local pools the driver's per-task work (journal, writer, progress) runs in a
thread of its own (``schedule._Drain``), so a worker's next task does not wait for it: the
results still arrive in order, all of them, before the fan-out returns; an error there (e.g.
a full disk) still stops the sweep with that error, the old results file left as it was."""
import threading

import pytest
from test_sweep_files import TINY

from cpd_sweep.sweep import schedule
from cpd_sweep.sweep.engine import execute
from cpd_sweep.sweep.journal import Journal, journal_path
from cpd_sweep.sweep.sweepfile import parse_sweep


def test_results_arrive_in_order_in_another_thread_before_close_returns():
    seen, gate = [], threading.Event()

    def on_result(records):
        gate.wait(10)  # the driver goes on while the journal is busy
        seen.append((records, threading.current_thread().name))

    drain = schedule._Drain(on_result)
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
