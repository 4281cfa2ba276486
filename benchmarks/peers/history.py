"""The bit's past for the peers: step segments searched by angle (plain Python and numpy).

After each accepted step the integrator hands over an interpolant of ``(theta_b(t), u_b(t))``
on the step: a cubic Hermite from the step ends (fixed-step RK4) or the solver's own dense
output (``solve_ivp``). Only steps that carry the front (the largest angle reached so far)
further are kept, so the kept segments' end angles increase and a lookup of the angle ``phi``
is a bisection over them followed by a root solve of ``theta_b(t) = phi`` inside the segment;
``u_b`` is then evaluated at that instant. Before the first segment the linear initial history
of ``cpd_sweep.model.initial.initial_state`` applies. Segments more than ``span`` radians behind
the front are dropped, so memory stays bounded like the kernel's ring.
"""
from __future__ import annotations

import bisect

from scipy.optimize import brentq


def hermite(y0, dy0, y1, dy1, h, s):
    """Cubic Hermite on ``[0, h]`` at ``x = s h``."""
    s2 = s * s
    s3 = s2 * s
    return ((2 * s3 - 3 * s2 + 1) * y0 + (s3 - 2 * s2 + s) * h * dy0
            + (3 * s2 - 2 * s3) * y1 + (s3 - s2) * h * dy1)


class HermiteSegment:
    """``(theta_b, u_b)`` on one fixed step from the states and rates at both ends."""

    __slots__ = ("t0", "t1", "h", "th", "u")

    def __init__(self, t0, h, th0, om0, u0, v0, th1, om1, u1, v1):
        self.t0, self.t1, self.h = t0, t0 + h, h
        self.th = (th0, om0, th1, om1)
        self.u = (u0, v0, u1, v1)

    def theta(self, t):
        return hermite(*self.th[:2], *self.th[2:], self.h, (t - self.t0) / self.h)

    def u_at(self, t):
        return hermite(*self.u[:2], *self.u[2:], self.h, (t - self.t0) / self.h)


class DenseSegment:
    """``(theta_b, u_b)`` on one adaptive step from a scipy ``DenseOutput`` of that step.

    RK45/RK23 (``Q``) and DOP853 (``F``) interpolants are reduced to the two bit rows and
    evaluated as scalar polynomials; any other interpolant is called whole.
    """

    __slots__ = ("t0", "t1", "_th", "_u")

    def __init__(self, dense, i_theta, i_u):
        self.t0, self.t1 = dense.t_old, dense.t
        h, y_old = dense.t - dense.t_old, dense.y_old
        if hasattr(dense, "Q"):    # RkDenseOutput: y = y_old + h sum_j Q[:, j] x^(j+1)
            self._th = _power(y_old[i_theta], h * dense.Q[i_theta], self.t0, h)
            self._u = _power(y_old[i_u], h * dense.Q[i_u], self.t0, h)
        elif hasattr(dense, "F"):  # Dop853DenseOutput: nested x / (1 - x) form
            self._th = _nested(y_old[i_theta], dense.F[:, i_theta], self.t0, h)
            self._u = _nested(y_old[i_u], dense.F[:, i_u], self.t0, h)
        else:
            self._th = lambda t: float(dense(t)[i_theta])
            self._u = lambda t: float(dense(t)[i_u])

    def theta(self, t):
        return self._th(t)

    def u_at(self, t):
        return self._u(t)


def _power(y0, coef, t0, h):
    coef = [float(c) for c in coef[::-1]]

    def f(t):
        x = (t - t0) / h
        acc = 0.0
        for c in coef:
            acc = (acc + c) * x
        return y0 + acc
    return f


def _nested(y0, coef, t0, h):
    coef = [float(c) for c in coef[::-1]]

    def f(t):
        x = (t - t0) / h
        acc = 0.0
        for i, c in enumerate(coef):
            acc = (acc + c) * (x if i % 2 == 0 else 1.0 - x)
        return y0 + acc
    return f


class AngleHistory:
    """Angle-searched history of the bit; ``hist0`` is ``initial_state``'s linear history."""

    def __init__(self, hist0, theta_front, span):
        self.theta_ref, self.u_ref, self.du_dphi, self.t_ref, self.dt_dphi = hist0
        self.front = self.start = theta_front
        self.span = span
        self.ends, self.segs = [], []
        self.pruned = False
        self.out_of_range = 0
        self._next_prune = 4096

    def add(self, theta_end, segment):
        """Keep ``segment`` if it carries the front beyond its present angle."""
        if theta_end <= self.front:
            return
        self.ends.append(theta_end)
        self.segs.append(segment)
        self.front = theta_end
        if len(self.ends) > self._next_prune:  # drop what lies more than span behind
            k = bisect.bisect_left(self.ends, self.front - self.span)
            if k > 0:
                self.start = self.ends[k - 1]
                self.pruned = True
                del self.ends[:k], self.segs[:k]
            self._next_prune = 2 * len(self.ends) + 4096

    def lookup(self, phi):
        """``(u_b, t)`` at the instant the front passed the angle ``phi``."""
        if phi <= self.start or not self.segs:
            if not self.pruned:  # before t = 0: the linear initial history
                d = phi - self.theta_ref
                return self.u_ref + self.du_dphi * d, self.t_ref + self.dt_dphi * d
            self.out_of_range += 1  # older than what is kept: clamp
            phi = self.ends[0]
        if phi > self.front:
            self.out_of_range += 1
            phi = self.front
        seg = self.segs[bisect.bisect_left(self.ends, phi)]
        f0 = seg.theta(seg.t0) - phi
        if f0 >= 0.0:  # the front sits exactly at the segment start
            t = seg.t0
        else:
            t = brentq(lambda s: seg.theta(s) - phi, seg.t0, seg.t1, xtol=1e-15, rtol=8.9e-16)
        return seg.u_at(t), t
