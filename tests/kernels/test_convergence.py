"""RK4 convergence order of the whole kernel: on the smooth linear problem against the matrix
exponential, on a smooth delay problem (bit always cutting, no switch) by self-convergence, and
in stick-slip, where RK4 steps across the switches (tests/kernels/convergence_stickslip.py has the
tables of docs/model.md)."""
import math

import numpy as np
import pytest
from conftest import trace, tridiagonal
from scipy.linalg import expm

from cpd_sweep.model.chain import build_chain, buoyancy_factor
from cpd_sweep.model.initial import initial_state
from cpd_sweep.model.params import make_params
from cpd_sweep.model.point import run_point
from cpd_sweep.model.solver import Output, Solver


def exact_linear_solution(p, times):
    """Bit axial velocity and rotary speed of the linear string (bit law off) with sine
    impacts, from the matrix exponential of the system augmented with t, 1, sin, cos."""
    chain = build_chain(p)
    n = chain.n_nodes
    y0, _ = initial_state(p, chain)
    w = 2 * math.pi * p.impact_frequency
    size = 4 * n + 4  # state, t, 1, sin(w t), cos(w t)
    it, i1, isn, ics = 4 * n, 4 * n + 1, 4 * n + 2, 4 * n + 3
    a = np.zeros((size, size))
    for block, (mass, stiff, damp, k_top, c_top, drive, amp) in enumerate((
            (chain.mass, chain.axial_stiffness, chain.axial_damping, p.top_axial_stiffness,
             p.top_axial_damping, p.feed_velocity, p.axial_impact_amplitude),
            (chain.inertia, chain.torsional_stiffness, chain.torsional_damping,
             p.top_torsional_stiffness, p.top_torsional_damping, p.rotary_speed,
             p.torsional_impact_amplitude))):
        x, v = slice(2 * block * n, (2 * block + 1) * n), slice((2 * block + 1) * n,
                                                                 (2 * block + 2) * n)
        k, c = tridiagonal(k_top, stiff), tridiagonal(c_top, damp)
        a[x, v] = np.eye(n)
        a[v, x] = -k / mass[:, None]
        a[v, v] = -c / mass[:, None]
        rows = np.arange(v.start, v.stop)
        a[rows[0], it] += k_top * drive / mass[0]  # top spring to the moving hook / table
        a[rows[0], i1] += c_top * drive / mass[0]
        a[rows[-1], isn] += amp / mass[-1]  # impact at the bit, phase 0
        if block == 0:  # buoyed weight
            a[rows, i1] += buoyancy_factor(p) * p.gravity
    a[it, i1] = 1.0
    a[isn, ics], a[ics, isn] = w, -w
    z0 = np.concatenate([y0, [0.0, 1.0, 0.0, 1.0]])
    z = np.array([expm(a * t) @ z0 for t in times])
    return z[:, 2 * n - 1], z[:, 4 * n - 1]


def test_rk4_order_on_the_linear_problem():
    p = make_params({"bit_rock_law": "none", "element_length": 200.0, "impact_frequency": 7.0,
                     "axial_impact_amplitude": 2e3, "torsional_impact_amplitude": 300.0,
                     "initial_bit_axial_velocity_perturbation": 0.01,
                     "initial_bit_rotary_speed_perturbation": 1.0})
    t_end, n_out = 1.0, 20
    times = np.linspace(0, t_end, n_out + 1)
    v_exact, w_exact = exact_linear_solution(p, times)
    errors = []
    for dt in (1e-3, 5e-4, 2.5e-4):
        stride = round(t_end / n_out / dt)
        r = run_point(p, Solver(dt=dt, t_end=t_end), Output(stride=stride))
        assert np.allclose(trace(r, "time"), times, atol=1e-12)
        errors.append(max(np.max(np.abs(trace(r, "bit_axial_velocity") - v_exact)) / 0.01,
                          np.max(np.abs(trace(r, "bit_rotary_speed") - w_exact)) / 1.0))
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all((3.8 < orders) & (orders < 4.2)), (errors, orders)


@pytest.mark.needs_jit  # minutes in pure Python (NUMBA_DISABLE_JIT)
def test_rk4_order_on_the_smooth_delay_problem():
    # soft rock, impacts small enough that no switch fires: the bit always cuts, moves down
    # and turns forward (checked below on every step through the summaries), so the law is
    # smooth along the solution and the delay history must keep RK4's order. No initial
    # perturbation: a velocity jump at t = 0 against the steady history is a derivative
    # discontinuity that the delay carries to t = tau, 2 tau, ... (order 3 there, as in any DDE)
    from cpd_sweep.model.metrics import SUMMARY_NAMES
    p = make_params({"intrinsic_specific_energy": 50e6, "contact_stress": 50e6,
                     "axial_impact_amplitude": 1e3, "torsional_impact_amplitude": 100.0,
                     "impact_frequency": 9.0})
    t_end, out_dt, dts, ref_dt = 1.0, 0.01, (2e-3, 1e-3, 5e-4), 6.25e-5
    runs = {}
    for dt in dts + (ref_dt,):
        runs[dt] = run_point(p, Solver(dt=dt, t_end=t_end), Output(stride=round(out_dt / dt)))
    ref = runs[ref_dt]
    assert ref.summary[SUMMARY_NAMES.index("bit_axial_velocity_min")] > 0
    assert ref.summary[SUMMARY_NAMES.index("bit_speed_min")] > 0
    assert trace(ref, "depth_of_cut").min() > 0
    errors = [np.max(np.abs(trace(runs[dt], "bit_rotary_speed") - trace(ref, "bit_rotary_speed")))
              / p.rotary_speed
              + np.max(np.abs(trace(runs[dt], "bit_axial_velocity")
                              - trace(ref, "bit_axial_velocity"))) / p.feed_velocity
              for dt in dts]
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(orders >= 3.5), (errors, orders)


@pytest.mark.needs_jit  # minutes in pure Python (NUMBA_DISABLE_JIT)
def test_stick_slip_summaries_converge_as_dt_halves():
    # `paper` from rest, 0-10 s: the start-up rocks the bit backwards, it sticks, slips and
    # bounces, so every switch of the law fires. RK4 stepping across a switch makes the error
    # first order (docs/model.md): S1 must shrink at every halving at about that rate; the
    # fractions (counts of samples on one side of a switch) show no clean order, so they are
    # held to their error at the default dt.
    from convergence_stickslip import CASES, METRICS, window_metrics
    dts = (2e-4, 1e-4, 5e-5, 2.5e-5, 1.25e-5)
    values = window_metrics(CASES["rest_early"], dts)
    ref = dict(zip(METRICS, values[-1]))
    assert ref["stick_fraction"] > 0.05 and ref["S2"] > 1.0 and ref["bounce_fraction"] > 0.01
    s1_errors = np.abs(values[:-1, METRICS.index("S1")] - ref["S1"])
    assert np.all(s1_errors[1:] < s1_errors[:-1]), s1_errors
    order = np.log2(s1_errors[0] / s1_errors[-1]) / (len(s1_errors) - 1)
    assert order > 0.8, (s1_errors, order)
    at_default = dict(zip(METRICS, values[dts.index(1e-4)]))
    for name in METRICS:
        assert at_default[name] == pytest.approx(ref[name], rel=5e-3), name
