"""Angle-indexed delay history: exact for steady drilling, 4th order on smooth motion, and the
documented behaviour while the bit stands still or turns backwards."""
import math

import numpy as np
import pytest

from cpd_sweep.numerics.history import (M_OUT_OF_RANGE, hermite_root, history_init,
                                        history_lookup, history_record, ring_size)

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
