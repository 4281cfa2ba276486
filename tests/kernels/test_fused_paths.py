"""The kernel's fast paths (issue 17, item 1) against the straightforward code they replace, bit
for bit: the fused chain pass against the two-pass ``chain_acceleration``, the impact loads
evaluated once per time against ``impact_load`` per channel, and the delay ``tau`` computed
only on recorded steps against a run that records every step."""
import math

import numpy as np
import pytest

from cpd_sweep.model.params import make_params
from cpd_sweep.model.point import run_point, run_record
from cpd_sweep.model.solver import Output, Solver
from cpd_sweep.physics.impact import impact_envelope, impact_load, impact_loads
from cpd_sweep.physics.layout import TRACE_NAMES
from cpd_sweep.physics.rhs import chain_acceleration, chain_acceleration_fused


@pytest.mark.parametrize("n", [1, 2, 3, 81])
def test_fused_chain_pass_equals_the_two_pass_chain(n):
    rng = np.random.default_rng(n)
    x, xd, inv_m, load = (rng.normal(size=n) for _ in range(4))
    k, c = rng.uniform(1e3, 1e9, n), rng.uniform(1.0, 1e5, n)
    k[-1] = c[-1] = 0.0  # element rows hold 0 in the last column (layout)
    top, bit = rng.normal(), rng.normal()
    ref = np.zeros(n)
    chain_acceleration(x, xd, inv_m, k, c, load, top, bit, np.zeros(n), ref)
    out, dx = np.full(n, np.nan), np.full(n, np.nan)
    chain_acceleration_fused(x, xd, inv_m, k, c, load, top, bit, out, dx)
    assert np.array_equal(out, ref)
    assert np.array_equal(dx, xd)


def _record(**overrides):
    values = dict(axial_impact_amplitude=5e3, torsional_impact_amplitude=1e3,
                  impact_frequency=20.0, element_length=200.0)
    values.update(overrides)
    return run_record(make_params(values), 1e-4, Solver(dt=1e-4, t_end=1.0),
                      Output(stride=0))[0]


@pytest.mark.parametrize("overrides", [
    {},  # equal phases: the torsional waveform reuses the axial one
    {"torsional_impact_phase": 0.7},
    {"axial_impact_phase": 1.1, "impact_waveform": "rectified_sine"},
    {"impact_waveform": "half_sine", "impact_start_time": 0.1, "impact_ramp_time": 0.05,
     "impact_stop_time": 0.3},
    {"axial_motion": "imposed"},
    {"torsional_motion": "imposed", "torsional_impact_phase": 0.2},
])
def test_impact_loads_equal_the_per_channel_load(overrides):
    rec = _record(**overrides)
    for t in np.linspace(0.0, 0.5, 997):
        env = impact_envelope(t, rec.impact_start, rec.impact_ramp, rec.impact_stop)
        want_a = impact_load(rec.Fa, rec.waveform, rec.omega_impact, rec.phase_a, env, t)
        want_t = impact_load(rec.Ft, rec.waveform, rec.omega_impact, rec.phase_t, env, t)
        fa, ft = impact_loads(rec, t)
        assert fa == (0.0 if rec.axial_imposed else want_a)
        assert ft == (0.0 if rec.torsional_imposed else want_t)


@pytest.mark.parametrize("overrides", [
    {},  # impacts, contact switch on the bit
    {"initial_state": "rest", "delay_rule": "deepest_cut", "deepest_cut_passes": 2},  # sticks
])
def test_recording_fewer_steps_changes_no_sample_and_no_summary(overrides):
    """``tau`` is interpolated only on recorded steps: a run traced every 7th step must give the
    same samples (tau included) as one traced at every step, and the same summaries."""
    p = make_params(dict(axial_impact_amplitude=2e4, torsional_impact_amplitude=1e3,
                         impact_frequency=20.0, element_length=200.0, **overrides))
    every = run_point(p, Solver(dt=1e-4, t_end=1.0), Output(stride=1))
    some = run_point(p, Solver(dt=1e-4, t_end=1.0), Output(stride=7))
    assert np.array_equal(some.traces, every.traces[:, ::7])
    assert np.array_equal(some.summary, every.summary, equal_nan=True)
    tau = every.traces[TRACE_NAMES.index("delay")]
    steady = 2 * math.pi / (p.blade_count * p.rotary_speed)
    assert np.all(np.isfinite(tau)) and np.ptp(tau) > 1e-3 * steady  # tau moves: not stale
