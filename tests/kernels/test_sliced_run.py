"""A run in slices of simulated time (what the progress of a single run needs) is the run in
one kernel call, bit for bit: traces, summaries and the final state."""
import numpy as np
import pytest

from cpd_sweep.config import merged_params
from cpd_sweep.model import point
from cpd_sweep.model.point import run_point
from cpd_sweep.model.solver import Output, Solver


@pytest.mark.parametrize("slice_s", [0.0173, 0.05])  # slices that cut between trace samples
def test_a_sliced_run_equals_the_unsliced_run_exactly(monkeypatch, slice_s):
    p = merged_params("hard", {"axial_impact_amplitude": 5e3,
                               "torsional_impact_amplitude": 1e3,
                               "initial_bit_rotary_speed_perturbation": 0.5})
    solver, output = Solver(dt=2e-4, t_end=0.4, t_transient=0.1111), Output(stride=7)
    whole = run_point(p, solver, output)
    calls = []
    monkeypatch.setattr(point, "PROGRESS_SLICE_S", slice_s)
    sliced = run_point(p, solver, output, progress=lambda t, end: calls.append((t, end)))
    assert len(calls) == int(np.ceil(2001 / np.ceil(slice_s / 2e-4)))  # 2000 steps + the last
    assert calls[-1] == (pytest.approx(0.4), 0.4)
    assert whole.status == sliced.status and whole.status.name == "ok"
    assert np.array_equal(whole.traces, sliced.traces)
    assert np.array_equal(whole.summary, sliced.summary, equal_nan=True)
    assert np.array_equal(whole.final_state.y, sliced.final_state.y)
    assert np.array_equal(whole.final_state.hist, sliced.final_state.hist)
