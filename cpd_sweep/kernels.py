"""The integration loop: fixed-step RK4 of the drill string with the delay history, traces and
streaming summaries, all in one njit kernel (the only module that imports both physics and
numerics).

Status codes returned by :func:`integrate` (mirrored by ``model.Status``):
0 ``ok``; 1 ``non_finite`` (the bit state became NaN, infinite or larger than ``BLOW_UP``; the
run stopped there, the remaining trace samples, but for the time row, and the summaries are
NaN).
"""
import numpy as np

from cpd_sweep.numerics.accumulate import acc_finalize, acc_reset, acc_update
from cpd_sweep.numerics.history import history_record
from cpd_sweep.numerics.jit import njit, njit_loop
from cpd_sweep.numerics.rk4 import RK4_COMBINE, RK4_STAGE, RK4_SUM
from cpd_sweep.numerics.slow import slow_samples
from cpd_sweep.physics.impact import impact_loads
from cpd_sweep.physics.layout import (D_BIT_ACC, D_DOC, D_HOOK, D_SURFACE_TORQUE, D_TAU, D_TOB,
                                      D_WOB, N_DIAG)
from cpd_sweep.physics.rhs import blade_sector, chain_rows, rhs_rk4, state_views

STATUS_OK, STATUS_NON_FINITE = 0, 1
# A bit state beyond this magnitude (SI) counts as non-finite: the run has diverged, and the
# history's angle-grid index (angle / dphi, an integer held in float64) would lose exactness.
BLOW_UP = 1e12


def work_shape(n):
    """Shape of :func:`integrate`'s ``work`` scratch for a chain of ``n`` nodes."""
    return 5, max(4 * n, n + N_DIAG)


@njit
def _record(trace, col, t, y, diag, n):
    b = n - 1
    trace[0, col] = t
    trace[1, col] = y[b]
    trace[2, col] = y[n + b]
    trace[3, col] = diag[D_BIT_ACC]  # the right-hand side's (a massless bit's: see physics.rhs)
    trace[4, col] = y[2 * n + b]
    trace[5, col] = y[3 * n + b]
    trace[6, col] = diag[D_WOB]
    trace[7, col] = diag[D_TOB]
    trace[8, col] = diag[D_DOC]
    trace[9, col] = diag[D_TAU]
    trace[10, col] = diag[D_HOOK]
    trace[11, col] = diag[D_SURFACE_TORQUE]
    trace[12, col] = y[n]
    trace[13, col] = y[3 * n]


@njit_loop
def integrate(p, chain, y, hist, meta, work, trace, acc, summary, first, stop):
    """Integrate steps ``first <= step < stop`` of one run in place; return a status code.
    The whole run is ``first, stop = 0, n_steps + 1``; consecutive slices ``[0, s1), [s1, s2),
    ..., [sk, n_steps + 1)`` with the same arrays give that run bit for bit (``y``, ``hist``,
    ``meta`` and ``acc`` carry it between slices; the slice with ``first = 0`` resets the
    accumulators, the one reaching ``n_steps`` finalises ``summary``). After a non-finite
    slice, do not call it again.

    Parameters
    ----------
    p : record of ``layout.RUN_DTYPE`` (``dt`` s, ``n_steps``, ``stride``, ``n_transient`` ...)
    chain : (N_CHAIN_ROWS, n) float64 chain table
    y : (4 n,) float64 initial state, overwritten with the final state
    hist, meta : delay history (``numerics.history``), initialised
    work : :func:`work_shape` ``(n)`` float64 scratch (rows 0-1: k1 (then k1 + 2 (k2 + k3))
        and k2, of which only the acceleration blocks are written until the sum; rows 2-3:
        the stage states, each written by the pass before the one that reads it (the chain
        passes do the RK4 stage work, ``numerics.rk4.rk4_node``); row 4: unused for the first
        n, then diagnostics)
    trace : (N_TRACES, n_out) float64, filled at every step ``k`` with ``step0 + k`` a multiple
        of ``stride`` (n_out may be 0); step ``k`` is at ``t = t0 + (step0 + k) dt``
    acc : (acc_length(slow_samples(omega_impact, Fa, Ft, dt)),) float64 accumulator scratch
    summary : (N_SUMMARY,) float64 output
    first, stop : the slice of steps (int)
    Window for the summaries: every step ``n_transient <= step <= n_steps`` (both ends).
    """
    n = chain.shape[1]
    b = n - 1
    k1 = work[0]
    diag = work[4, n:n + N_DIAG]
    # views made once: the step loop must create none (each costs reference counting)
    rows = chain_rows(chain)
    y_v, k1_v, k2_v = state_views(y, n), state_views(k1, n), state_views(work[1], n)
    stage_a, stage_b = state_views(work[2], n), state_views(work[3], n)
    # k2 for the sum: its displacement rows are the velocity rows of the state call 2 read
    k2_sum = (stage_b[1], k2_v[1], stage_b[3], k2_v[3])
    # run constants, read once (the record's fields are memory the loop's stores may alias)
    dt, half = p.dt, 0.5 * p.dt
    sixth = dt / 6.0
    t0, step0, stride, n_transient = p.t0, p.step0, p.stride, p.n_transient
    omega0, stick_threshold = p.Omega0, p.stick_threshold
    sector = blade_sector(p)
    n_out = trace.shape[1]
    col = 0  # trace columns filled by the steps before ``first``
    next_record = -1  # the first step k >= first with step0 + k a multiple of stride
    if stride > 0:
        if first > 0:
            col = min((step0 + first - 1) // stride - (step0 + stride - 1) // stride + 1, n_out)
        next_record = first + (-(step0 + first)) % stride
    status = STATUS_OK
    if first == 0:
        acc_reset(acc, max(p.n_steps - p.n_transient + 1, 0),
                  slow_samples(p.omega_impact, p.Fa, p.Ft, dt))
    for step in range(first, min(stop, p.n_steps + 1)):
        t = t0 + (step0 + step) * dt  # a restart continues the step count exactly
        # a step is recorded when step0 + step is a multiple of stride (counted, not divided)
        recorded = step == next_record and col < n_out
        # the impact loads once per distinct time of the step (t, t + dt/2, t + dt)
        fa, ft = impact_loads(p, t)
        # k1, and the stage state y + dt/2 k1 in the same chain passes
        rhs_rk4(t, y_v, p, rows, hist, meta, diag, fa, ft, sector, True, recorded, RK4_STAGE,
                half, y_v, k1_v, k2_v, stage_b)
        if recorded:
            _record(trace, col, t, y, diag, n)
            col += 1
        if step == next_record:
            next_record += stride
        if step >= n_transient:
            acc_update(acc, t, diag[D_BIT_ACC], y[n + b], y[3 * n + b], y[b], diag[D_WOB],
                       diag[D_TOB], omega0, stick_threshold)
        if step == p.n_steps:
            break
        t_half = t + half
        fa, ft = impact_loads(p, t_half)
        rhs_rk4(t_half, stage_b, p, rows, hist, meta, diag, fa, ft, sector, False, False,
                RK4_STAGE, half, y_v, k2_v, k2_v, stage_a)  # k2; y + dt/2 k2
        rhs_rk4(t_half, stage_a, p, rows, hist, meta, diag, fa, ft, sector, False, False,
                RK4_SUM, dt, y_v, k1_v, k2_sum, stage_b)  # k3; k1 + 2 (k2 + k3); y + dt k3
        t_end = t + dt
        fa, ft = impact_loads(p, t_end)
        th0, om0, u0, v0 = y[2 * n + b], y[3 * n + b], y[b], y[n + b]
        rhs_rk4(t_end, stage_b, p, rows, hist, meta, diag, fa, ft, sector, False, False,
                RK4_COMBINE, sixth, y_v, k1_v, k1_v, k1_v)  # k4; y += dt/6 (k1 + 2 (k2 + k3) + k4)
        if not (abs(y[b]) < BLOW_UP and abs(y[n + b]) < BLOW_UP
                and abs(y[2 * n + b]) < BLOW_UP and abs(y[3 * n + b]) < BLOW_UP):
            status = STATUS_NON_FINITE
            break
        history_record(hist, meta, t, dt, th0, om0, u0, v0, y[2 * n + b], y[3 * n + b], y[b],
                       y[n + b])
    if status == STATUS_OK:
        if stop > p.n_steps:
            acc_finalize(acc, omega0, p.a, summary)
    else:  # the time row stays the sample times: a sweep's shared time axis may come from here
        for c in range(col, n_out):
            trace[0, c] = c * p.stride * dt
        trace[1:, col:] = np.nan
        summary[:] = np.nan
    return status
