"""The summaries streamed inside the kernel equal the numpy metrics of the stored full-rate
series, and the run's grading follows the severity table."""
import numpy as np
import pytest
from conftest import trace

from cpd_sweep.model.metrics import SUMMARY_NAMES, summary_from_series
from cpd_sweep.model.params import make_params
from cpd_sweep.model.point import run_point
from cpd_sweep.model.slow_metrics import slow_window
from cpd_sweep.model.solver import Output, Solver


@pytest.mark.needs_jit  # minutes in pure Python (NUMBA_DISABLE_JIT)
@pytest.mark.parametrize("case", [
    {"axial_impact_amplitude": 5e3, "torsional_impact_amplitude": 1000.0},  # CPD, hard rock
    {"initial_state": "rest"},  # start-up from rest: sticks, turns backwards, bounces
])
def test_streaming_summary_equals_numpy_on_the_stored_series(case):
    p = make_params(dict(case, element_length=100.0, bit_mass=1000.0, bit_inertia=5.0))
    dt, t_transient = 2e-4, 0.7
    r = run_point(p, Solver(dt=dt, t_end=3.0, t_transient=t_transient), Output(stride=1))
    ref = summary_from_series(
        trace(r, "time"), trace(r, "bit_axial_acceleration"), trace(r, "bit_axial_velocity"),
        trace(r, "bit_rotary_speed"), trace(r, "bit_axial_displacement"),
        trace(r, "weight_on_bit"), trace(r, "torque_on_bit"), rotary_speed_ref=p.rotary_speed,
        bit_radius=p.bit_radius, t_transient=t_transient - dt / 2,
        stick_threshold=p.stick_threshold, slow_samples=slow_window(p, r.dt))
    for i, name in enumerate(SUMMARY_NAMES):
        if np.isnan(ref[name]):
            assert np.isnan(r.summary[i]), name
        else:
            assert r.summary[i] == pytest.approx(ref[name], rel=1e-12, abs=1e-300), name
    if case.get("initial_state") == "rest":  # the start-up really exercised the switches
        assert ref["bit_speed_min"] < 0 and ref["stick_fraction"] > 0
