"""Angle-indexed delay history: exact for steady drilling, 4th order on smooth motion, and the
documented behaviour while the bit stands still or turns backwards."""
import math

import numpy as np
import pytest

from cpd_sweep.numerics.history import (H_DU, H_U, M_OUT_OF_RANGE, hermite, hermite_root,
                                        history_init, history_lookup, history_lookup_deepest,
                                        history_record, ring_size)

SECTOR = 2 * math.pi / 5


def drive(theta, u, t_grid, ring_sectors=2.0, dphi=None):
    """Record a trajectory given as functions (value, derivative) of time into a new history."""
    h = t_grid[1] - t_grid[0]
    th0, om0 = theta(t_grid[0])
    u0, v0 = u(t_grid[0])
    dphi = dphi or om0 * h
    hist, meta = np.zeros((4, ring_size(ring_sectors * SECTOR, dphi))), np.zeros(4)
    # initial history: steady motion at the initial speeds before t0
    history_init(hist, meta, dphi, th0, th0, u0, v0 / om0, t_grid[0], 1.0 / om0)
    for ta, tb in zip(t_grid[:-1], t_grid[1:]):
        (tha, oma), (ua, va) = theta(ta), u(ta)
        (thb, omb), (ub, vb) = theta(tb), u(tb)
        history_record(hist, meta, ta, h, tha, oma, ua, va, thb, omb, ub, vb)
    return hist, meta


def test_hermite_root_solves_a_cubic_segment():
    s = hermite_root(0.0, 1.0, 1.0, 1.0, 1.0, 0.3)  # straight line x = s
    assert s == pytest.approx(0.3, abs=1e-15)


@pytest.mark.parametrize("target", [0.09, 0.05, 0.1])
def test_hermite_root_of_a_non_monotone_cubic(target):
    # x(t) = c(t/h) with c(s) = s^3 - 1.5 s^2 + 0.6 s on a step h = 2 ms: it rises to 0.072 at
    # s = 0.276, falls to 0.028 at s = 0.724 and rises to 0.1 (a bit rocking inside one step).
    # The Hermite data (end values and time derivatives) reproduce the cubic exactly.
    h = 2e-3
    cubic = np.poly1d([1.0, -1.5, 0.6, 0.0])
    x1, dx0, dx1 = cubic(1.0), cubic.deriv()(0.0) / h, cubic.deriv()(1.0) / h
    s = hermite_root(0.0, dx0, x1, dx1, h, target)
    roots = [r.real for r in (cubic - target).roots
             if abs(r.imag) < 1e-9 and -1e-12 <= r.real <= 1 + 1e-12]
    assert min(abs(s - r) for r in roots) < 1e-13, (s, roots)
    if target > 0.0723:  # above the local maximum: one root only, on the last rise
        assert len(roots) == 1
    assert hermite(0.0, dx0, x1, dx1, h, s)[0] == pytest.approx(target, abs=1e-15)


def _time_at_angle(theta, target, lo, hi):
    for _ in range(200):  # bisection: theta is increasing
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if theta(mid)[0] < target else (lo, mid)
    return lo


def test_steady_drilling_is_exact():
    w, v = 12.0, 2e-3
    t = np.arange(0, 0.3, 1e-4)
    hist, meta = drive(lambda s: (w * s, w), lambda s: (1.0 + v * s, v), t)
    front = w * t[-1]
    for back in np.linspace(0.0, 0.9, 7) * SECTOR:  # now, and after turning back by `back`
        theta_now = front - back
        u_prev, t_prev = history_lookup(hist, meta, theta_now - SECTOR)
        assert t_prev == pytest.approx((theta_now - SECTOR) / w, rel=1e-11)
        assert u_prev == pytest.approx(1.0 + v * t_prev, rel=1e-14)
    assert meta[M_OUT_OF_RANGE] == 0


def test_fourth_order_on_smooth_motion():
    w0, amp, nu = 10.0, 2.0, 9.0  # rotation with a strong speed ripple, always forward
    theta = lambda s: (w0 * s + amp * math.sin(nu * s), w0 + amp * nu * math.cos(nu * s))
    u = lambda s: (math.cos(7 * s), -7 * math.sin(7 * s))
    errors = []
    for h in (1e-2, 5e-3, 2.5e-3, 1.25e-3):
        t = np.arange(0, 1.0 + h / 2, h)
        hist, meta = drive(theta, u, t)
        worst = 0.0
        for frac in np.linspace(0.0, 0.5, 41):  # queries spread over half a sector
            target = theta(t[-1])[0] - (1 + frac) * SECTOR
            s_exact = _time_at_angle(theta, target, 0.0, t[-1])
            u_prev, t_prev = history_lookup(hist, meta, target)
            worst = max(worst, abs(u_prev - u(s_exact)[0]), abs(t_prev - s_exact))
        errors.append(worst)
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(orders > 3.5) and orders[-1] > 3.8, (errors, orders)  # tends to 4


def test_standing_still_keeps_the_previous_blade_path():
    # forward at w until t1, then the bit stops turning while it keeps moving down
    w, v, t1 = 12.0, 2e-3, 0.2
    theta = lambda s: (w * min(s, t1), w if s < t1 else 0.0)
    u = lambda s: (v * s, v)
    t = np.arange(0, 0.6, 1e-4)
    hist, meta = drive(theta, u, t)
    u_prev, t_prev = history_lookup(hist, meta, w * t1 - SECTOR)
    assert t_prev == pytest.approx(t1 - SECTOR / w, rel=1e-9)  # tau grows as t - t_prev
    assert u_prev == pytest.approx(v * (t1 - SECTOR / w), rel=1e-9)
    assert meta[M_OUT_OF_RANGE] == 0


def test_backward_rotation_reads_the_first_forward_pass():
    # forward to t1, then backward at w/2 for 0.1 s (less than one sector), then stop
    w, t1, t2 = 12.0, 0.3, 0.4
    def theta(s):
        if s < t1:
            return w * s, w
        if s < t2:
            return w * t1 - 0.5 * w * (s - t1), -0.5 * w
        return w * t1 - 0.5 * w * (t2 - t1), 0.0
    u = lambda s: (math.sin(5 * s), 5 * math.cos(5 * s))
    t = np.arange(0, 0.5, 1e-4)
    hist, meta = drive(theta, u, t)
    th_now = theta(0.45)[0]
    u_prev, t_prev = history_lookup(hist, meta, th_now - SECTOR)
    t_pass = (th_now - SECTOR) / w  # the front passed this angle going forward at t_pass
    assert t_prev == pytest.approx(t_pass, rel=1e-9)
    assert u_prev == pytest.approx(math.sin(5 * t_pass), rel=1e-9)
    assert meta[M_OUT_OF_RANGE] == 0


def test_backward_beyond_the_ring_is_clamped_and_counted():
    w = 12.0
    t = np.arange(0, 0.5, 1e-4)
    hist, meta = drive(lambda s: (w * s, w), lambda s: (s, 1.0), t, ring_sectors=1.5)
    history_lookup(hist, meta, w * t[-1] - 3 * SECTOR)
    assert meta[M_OUT_OF_RANGE] == 1


def test_deepest_cut_reads_through_a_bounce_of_the_previous_blade():
    # steady drilling, except that the bit was lifted by 5 tau V0 while the previous blade passed
    # the query angle: the paper's rule sees that shallow path, the deepest-cut rule the older,
    # deeper one
    from cpd_sweep.numerics.history import history_lookup_deepest
    w, v = 12.0, 2e-3
    tau = SECTOR / w
    t_now = 0.5
    lift = lambda s: 5 * tau * v * math.exp(-((s - (t_now - tau)) / 0.01) ** 2)
    dlift = lambda s: lift(s) * (-2 * (s - (t_now - tau)) / 0.01 ** 2)
    t = np.arange(0, t_now + 1e-9, 1e-4)
    hist, meta = drive(lambda s: (w * s, w), lambda s: (v * s - lift(s), v - dlift(s)), t,
                       ring_sectors=4.0)
    theta = w * t_now
    u1, t1 = history_lookup_deepest(hist, meta, theta, SECTOR, 1)
    assert u1 == pytest.approx(v * (t_now - tau) - lift(t_now - tau), rel=1e-7)
    assert t1 == pytest.approx(t_now - tau, rel=1e-9)
    u3, t3 = history_lookup_deepest(hist, meta, theta, SECTOR, 3)
    assert u3 == pytest.approx(v * (t_now - 2 * tau), rel=1e-7)  # the pass before: deepest
    assert t3 == pytest.approx(t_now - 2 * tau, rel=1e-9)
    assert meta[M_OUT_OF_RANGE] == 0


def test_deepest_cut_finds_the_oldest_pass_searched():
    # steady drilling, except that the bit was lifted while each of the last two blades passed
    # the query angle: with three passes searched, the third (the oldest) is the hole bottom
    w, v = 12.0, 2e-3
    tau = SECTOR / w
    t_now = 0.6
    bumps = (t_now - tau, t_now - 2 * tau)
    lift = lambda s: sum(5 * tau * v * math.exp(-((s - b) / 0.01) ** 2) for b in bumps)
    dlift = lambda s: sum(-2 * (s - b) / 0.01 ** 2 * 5 * tau * v * math.exp(-((s - b) / 0.01) ** 2)
                          for b in bumps)
    t = np.arange(0, t_now + 1e-9, 1e-4)
    hist, meta = drive(lambda s: (w * s, w), lambda s: (v * s - lift(s), v - dlift(s)), t,
                       ring_sectors=5.0)
    u2, _ = history_lookup_deepest(hist, meta, w * t_now, SECTOR, 2)
    u3, t3 = history_lookup_deepest(hist, meta, w * t_now, SECTOR, 3)
    assert u2 < v * (t_now - 3 * tau)  # both lifted passes lie above the third one
    assert u3 == pytest.approx(v * (t_now - 3 * tau), rel=1e-7)
    assert t3 == pytest.approx(t_now - 3 * tau, rel=1e-9)
    assert meta[M_OUT_OF_RANGE] == 0


def limiter_cell(slope_over_rise):
    """A history of U(phi) = phi (T likewise) whose grid point 10 carries the slope
    ``slope_over_rise`` times the cell's rise per dphi (as after a pass at nearly zero speed)."""
    dphi, m = 0.01, 64
    hist, meta = np.zeros((4, m)), np.zeros(4)
    history_init(hist, meta, dphi, 40 * dphi, 0.0, 0.0, 1.0, 0.0, 1.0)
    hist[H_DU, 10] = slope_over_rise  # rise per cell is dphi: slope * dphi = ratio * rise
    return hist, meta, dphi


@pytest.mark.parametrize("ratio", [3.5, 50.0, -4.0])
def test_a_wild_stored_slope_makes_the_lookup_linear(ratio):
    hist, meta, dphi = limiter_cell(ratio)
    s = 0.3
    u, _ = history_lookup(hist, meta, (10 + s) * dphi)
    assert u == pytest.approx((10 + s) * dphi, rel=1e-15)  # linear between the grid values
    hermite_value, _ = hermite(10 * dphi, ratio, 11 * dphi, 1.0, dphi, s)
    assert abs(hermite_value - (10 + s) * dphi) > 0.05 * dphi  # the limiter decided


@pytest.mark.parametrize("ratio", [2.9, -2.9])
def test_a_moderate_stored_slope_keeps_the_hermite_value(ratio):
    hist, meta, dphi = limiter_cell(ratio)
    s = 0.3
    u, _ = history_lookup(hist, meta, (10 + s) * dphi)
    hermite_value, _ = hermite(10 * dphi, ratio, 11 * dphi, 1.0, dphi, s)
    assert u == pytest.approx(hermite_value, rel=1e-15)
    assert abs(u - (10 + s) * dphi) > 0.05 * dphi


def test_a_ring_that_is_not_a_power_of_two_is_refused():
    # the look-ups wrap the grid index with a bit mask (j & (m - 1)): any other size would
    # read the wrong slots silently
    with pytest.raises(ValueError, match="power of two"):
        history_init(np.zeros((4, 48)), np.zeros(4), 1e-3, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0)
