"""The kernel's fast paths (issue 17, item 1) against the straightforward code they replace, bit
for bit: an RK4 step whose chain passes do the stage work (``chain_stage``) against the
two-pass ``chain_acceleration``, a separate drag loop and the separate stage and combine
loops, the impact loads evaluated once per time against ``impact_load`` per channel, and the
delay ``tau`` computed only on recorded steps against a run that records every step."""
import math

import numpy as np
import pytest

from cpd_sweep.model.params import make_params
from cpd_sweep.model.point import run_point, run_record
from cpd_sweep.model.solver import Output, Solver
from cpd_sweep.physics.impact import impact_envelope, impact_load, impact_loads
from cpd_sweep.physics.layout import TRACE_NAMES
from cpd_sweep.numerics.rk4 import (RK4_COMBINE, RK4_DERIV, RK4_STAGE, RK4_SUM, rk4_combine,
                                    rk4_stage)
from cpd_sweep.physics.rhs import chain_acceleration, chain_stage


def _chain(n, seed):
    rng = np.random.default_rng(seed)
    inv_m, load, drag = (rng.uniform(0.5, 2.0, n) for _ in range(3))
    k, c = rng.uniform(1e3, 1e5, n), rng.uniform(1.0, 1e2, n)
    k[-1] = c[-1] = 0.0  # element rows hold 0 in the last column (layout)
    return inv_m, k, c, load, drag, rng.normal(size=2 * n)


def _derivative(y, rows, loads, drag_on, imposed):
    """``(xd, a)`` of one channel at ``y = (x, xd)`` the plain way: the two-pass chain, then
    the drag ``-drag_i xd_i / m_i`` in its own loop."""
    n = y.size // 2
    inv_m, k, c, load, drag = rows
    out = np.zeros(2 * n)
    out[:n] = y[n:]
    if imposed:
        return out
    chain_acceleration(y[:n], y[n:], inv_m, k, c, load, *loads, np.zeros(n), out[n:])
    if drag_on:
        out[n:] -= drag * y[n:] * inv_m
    return out


@pytest.mark.parametrize("imposed", [0, 1])
@pytest.mark.parametrize("drag_on", [0, 1])
@pytest.mark.parametrize("n", [1, 2, 3, 81])
def test_rk4_step_in_the_chain_passes_equals_the_separate_loops(n, drag_on, imposed):
    """One RK4 step of a channel: four ``chain_stage`` passes (stage 1-2, sum, combine) give
    the state of ``rk4_stage`` x 3 and ``rk4_combine`` around the plain derivative, bit for
    bit, and ``RK4_DERIV`` gives the derivative itself."""
    *rows, y0 = _chain(n, 10 * n + 2 * drag_on + imposed)
    loads, h = (0.3, -0.7), 1e-3
    # the classic step
    y, stage, ks = y0.copy(), np.zeros(2 * n), []
    for i, step in enumerate((0.5 * h, 0.5 * h, h, None)):
        ks.append(_derivative(y if i == 0 else stage, rows, loads, drag_on, imposed))
        if step is not None:
            rk4_stage(stage, y, step, ks[-1])
    rk4_combine(y, h, *ks)
    # the fused passes (x is the state the pass reads; the rows as kernels.integrate uses them)
    yf, k1, k2 = y0.copy(), np.full(2 * n, np.nan), np.full(2 * n, np.nan)
    sa, sb = np.full(2 * n, np.nan), np.full(2 * n, np.nan)

    def fused(x, mode, step, ka, kb, nxt):  # kb: k_b's (displacement, velocity) rows
        chain_stage(x[:n], x[n:], *rows[:4], *loads, rows[4], drag_on, imposed, mode, step,
                    yf[:n], yf[n:], ka[:n], ka[n:], *kb, nxt[:n], nxt[n:])

    fused(yf, RK4_STAGE, 0.5 * h, k1, (k2[:n], k2[n:]), sb)
    assert np.array_equal(k1[n:], ks[0][n:])  # of k1 and k2 only the accelerations
    fused(sb, RK4_STAGE, 0.5 * h, k2, (k2[:n], k2[n:]), sa)
    assert np.array_equal(k2[n:], ks[1][n:])
    fused(sa, RK4_SUM, h, k1, (sb[n:], k2[n:]), sb)  # k2's displacement row: sb's velocity
    fused(sb, RK4_COMBINE, h / 6.0, k1, (k1[:n], k1[n:]), k1)
    assert np.array_equal(yf, y)
    dx = np.full(2 * n, np.nan)
    fused(y0, RK4_DERIV, 0.0, dx, (dx[:n], dx[n:]), dx)
    assert np.array_equal(dx, ks[0])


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


def _traced(stride, **overrides):
    p = make_params(dict(axial_impact_amplitude=2e4, torsional_impact_amplitude=1e3,
                         impact_frequency=20.0, element_length=200.0, **overrides))
    return p, run_point(p, Solver(dt=1e-4, t_end=1.0), Output(stride=stride))


@pytest.mark.needs_jit  # 4 runs of 10^4 steps
@pytest.mark.parametrize("overrides", [
    {},  # impacts, the bit turns back at times (omega_b down to -0.9 rad/s)
    {"initial_state": "rest", "delay_rule": "deepest_cut", "deepest_cut_passes": 2},  # sticks
])
def test_recording_fewer_steps_changes_no_sample_and_no_summary(overrides):
    """``tau`` is interpolated only on recorded steps: a run traced every 7th step gives the
    same samples, tau included, and the same summaries as one traced at every step."""
    _, every = _traced(1, **overrides)
    _, some = _traced(7, **overrides)
    assert np.array_equal(some.traces, every.traces[:, ::7])
    assert np.array_equal(some.summary, every.summary, equal_nan=True)


@pytest.mark.needs_jit
def test_delay_on_recorded_steps_solves_the_angle_lag():
    """At every sample ``tau`` solves its definition ``theta_b(t - tau) = theta_b(t) - 2 pi / N``,
    checked on the traced bit angle itself (linear interpolation between samples), where the
    bit passed that angle at over 0.1 Omega0 (slower, both interpolations lose accuracy)."""
    p, run = _traced(1)
    t, theta, omega, tau = (run.traces[TRACE_NAMES.index(k)] for k in
                            ("time", "bit_angle", "bit_rotary_speed", "delay"))
    back = t - tau
    used = (back >= 0.0) & (np.interp(back, t, omega) > 0.1 * p.rotary_speed)
    assert used.mean() > 0.8  # all but the first tau (0.1 s) of 1 s
    lag = theta[used] - np.interp(back[used], t, theta)
    sector = 2 * math.pi / p.blade_count
    assert np.abs(lag - sector).max() < 1e-4 * sector  # 2e-5 measured
