"""The driver solves the grid's stability limits before the fan-out only where the tasks run
in other processes (distributed, processes): with the threads or synchronous scheduler the
tasks share the driver's memo, and the first points solve them (``schedule.prime_limits``)."""
import pytest
from test_sweep_files import TINY

from cpd_sweep.model import stability
from cpd_sweep.sweep.schedule import prime_limits
from cpd_sweep.sweep.sweepfile import parse_sweep


@pytest.mark.parametrize("scheduler, primed", [("threads", False), ("synchronous", False),
                                               ("processes", True), ("distributed", True),
                                               ("tcp://127.0.0.1:8786", True)])
def test_limits_are_primed_only_for_other_processes(monkeypatch, scheduler, primed):
    monkeypatch.setattr(stability, "_CACHE", {})
    limits = prime_limits(parse_sweep(TINY), [0], scheduler)
    assert bool(limits) == primed  # (two channels of the grid's one string)
    assert len(stability.known_limits()) == (2 if primed else 0)  # nothing solved for threads
    if primed:
        assert len(limits) == 2
