"""Smoke tests of the benchmark peers (benchmarks/peers): they implement the same equations
as the kernel, so on the smooth case they must agree with it; and the batched prototype must
reproduce the per-point layout exactly."""
import os
import sys

import numpy as np
import pytest

BENCH = os.path.join(os.path.dirname(__file__), "..", "..", "benchmarks")
sys.path.insert(0, os.path.abspath(BENCH))

bench_peers = pytest.importorskip("bench_peers")


def _ours(dt, t_end):
    s, _ = bench_peers.ours_samples(bench_peers.SMOOTH_CASE, 81, dt, t_end=t_end, repeats=1)
    return s


def test_numpy_rk4_peer_matches_the_kernel_step_for_step():
    from common import SMOOTH_CASE, make_problem
    from peers import rk4_numpy
    ours = _ours(1e-3, 0.3)
    r = rk4_numpy.integrate(make_problem(SMOOTH_CASE, 81), 1e-3, 300, stride=10)
    # same method, same step: only the delay-history discretisation differs
    assert bench_peers.error(r["samples"], ours) < 1e-6


def test_solve_ivp_peer_converges_to_the_kernel_solution():
    from common import SMOOTH_CASE, make_problem
    from peers import scipy_ivp
    ref = _ours(1e-4, 0.3)
    r = scipy_ivp.integrate(make_problem(SMOOTH_CASE, 81), 0.3, 1e-9, t_eval=ref[0])
    assert bench_peers.error(r["samples"], ref) < 1e-5


def test_smooth_case_fires_no_switch():
    ref = _ours(1e-4, 1.0)
    m = bench_peers.smooth_margins(ref)
    assert m["v_b_min"] > 0 and m["omega_b_min"] > 0


def test_batched_prototype_reproduces_per_point_layout():
    import batched
    e = batched.ensemble(81, 4)
    _, yp = batched.run_point_layout(e, 1e-4, 50)
    _, yb = batched.run_batch_layout(e, 1e-4, 50)
    np.testing.assert_array_equal(yp, yb)


def test_step_counts():
    from bench_limits import step_counts
    c = step_counts()
    assert (c["loads"], c["stores"], c["bytes"], c["flops"]) == (22.5, 6, 228, 28)
