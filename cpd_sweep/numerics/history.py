"""Bounded history for a delay defined by an angle: values of ``u`` and ``t`` as functions of the
angle ``theta`` at which the cutting front passed, on a uniform angle grid (njit, physics-free).

Why angle, not time: the depth-of-cut delay solves ``theta(t) - theta(t - tau) = 2 pi / N``, so
what is needed is ``u`` at the moment the bit last stood at ``theta(t) - 2 pi / N``. Storing
``U(phi)`` (and the time ``T(phi)``) on a grid ``phi_j = j * dphi`` makes the memory a fixed ring
of ``M`` grid points covering ``M dphi`` radians behind the front, however long the run and
however long the bit stands still.

Record: after each accepted step the grid angles newly passed by the front (the largest angle
reached so far) are located inside the step by solving the cubic Hermite interpolant of
``theta(t)`` (built from the angle and speed at both step ends), and ``u`` is evaluated from the
Hermite interpolant of ``u(t)`` at the same instant. The slopes ``dU/dphi = v / omega`` and
``dT/dphi = 1 / omega`` are stored too.

Lookup: cubic Hermite in ``phi`` between the two grid points around the query, so the history
is fourth-order accurate and does not spoil RK4 (the grid spacing is tied to ``Omega0 * dt``).
Where a stored slope is wild compared with the cell's rise (``|S dphi| > 3 |dU|``, as when the
front crept past a grid angle at nearly zero speed) the cell falls back to linear interpolation
(Fritsch-Carlson bound); smooth data never trigger it. A query outside the stored range is
clamped to the nearest end and counted in ``meta[M_OUT_OF_RANGE]``.

Arrays: ``hist`` float64 ``(4, M)`` with ``M`` a power of two (the ring index is ``j & (M - 1)``,
which is also right for negative ``j``), rows ``H_U, H_DU, H_T, H_DT``; ``meta`` float64 ``(4,)``.
"""
import math

from cpd_sweep.numerics.jit import njit, njit_inline

H_U, H_DU, H_T, H_DT = range(4)
M_FRONT, M_J_FRONT, M_DPHI, M_OUT_OF_RANGE = range(4)


@njit
def hermite(y0, dy0, y1, dy1, h, s):
    """Cubic Hermite on ``[0, h]`` at ``x = s h``: returns ``(y, dy/ds)``."""
    s2 = s * s
    s3 = s2 * s
    y = (2 * s3 - 3 * s2 + 1) * y0 + (s3 - 2 * s2 + s) * h * dy0 \
        + (3 * s2 - 2 * s3) * y1 + (s3 - s2) * h * dy1
    dyds = (6 * s2 - 6 * s) * (y0 - y1) + (3 * s2 - 4 * s + 1) * h * dy0 + (3 * s2 - 2 * s) * h * dy1
    return y, dyds


@njit
def hermite_root(x0, dx0, x1, dx1, h, target):
    """``s`` in [0, 1] with Hermite ``x(s h) = target``, given ``x0 < target <= x1``.

    Newton's method safeguarded by bisection, so it converges even where ``x`` is not monotone.
    """
    lo, hi = 0.0, 1.0
    tol = 4e-16 * (abs(x0) + abs(x1) + abs(target))  # round-off level of x itself
    s = (target - x0) / (x1 - x0)
    for _ in range(60):
        x, dxds = hermite(x0, dx0, x1, dx1, h, s)
        f = x - target
        if abs(f) <= tol:
            return s
        if f < 0.0:
            lo = s
        else:
            hi = s
        s_new = s - f / dxds if dxds > 0.0 else -1.0
        if not (lo <= s_new <= hi):  # Newton left the bracket: bisect instead
            s_new = 0.5 * (lo + hi)
        if s_new == s:
            return s
        s = s_new
    return s


def ring_size(span: float, dphi: float) -> int:
    """Smallest power of two of grid points covering ``span`` radians at spacing ``dphi``."""
    need = math.ceil(span / dphi) + 4
    return 1 << (need - 1).bit_length()


@njit
def history_init(hist, meta, dphi, theta_front, theta_ref, u_ref, du_dphi, t_ref, dt_dphi):
    """Fill the ring with a linear initial history ``U = u_ref + du_dphi (phi - theta_ref)``,
    ``T = t_ref + dt_dphi (phi - theta_ref)`` for every grid angle up to ``theta_front``."""
    m = hist.shape[1]
    if m & (m - 1) != 0:
        raise ValueError("history ring size must be a power of two (see ring_size)")
    j_front = math.floor(theta_front / dphi)
    for j in range(j_front - m + 1, j_front + 1):
        k = j & (m - 1)
        dp = j * dphi - theta_ref
        hist[H_U, k] = u_ref + du_dphi * dp
        hist[H_DU, k] = du_dphi
        hist[H_T, k] = t_ref + dt_dphi * dp
        hist[H_DT, k] = dt_dphi
    meta[M_FRONT] = theta_front
    meta[M_J_FRONT] = j_front
    meta[M_DPHI] = dphi
    meta[M_OUT_OF_RANGE] = 0.0


@njit_inline
def history_record(hist, meta, t0, h, th0, om0, u0, v0, th1, om1, u1, v1):
    """Record the grid angles that the front passes during the step ``[t0, t0 + h]``."""
    if th1 <= meta[M_FRONT]:
        return
    m = hist.shape[1]
    dphi = meta[M_DPHI]
    if th1 - meta[M_FRONT] > m * dphi:
        # the front jumped past the whole ring in one step: only a diverging run does that;
        # record nothing (and count it) rather than loop over an unbounded angle
        meta[M_OUT_OF_RANGE] += 1.0
        return
    j = int(meta[M_J_FRONT]) + 1
    while j * dphi <= th1:
        s = hermite_root(th0, om0, th1, om1, h, j * dphi)
        _, dth_ds = hermite(th0, om0, th1, om1, h, s)
        u, du_ds = hermite(u0, v0, u1, v1, h, s)
        k = j & (m - 1)
        hist[H_U, k] = u
        hist[H_T, k] = t0 + s * h
        if dth_ds > 0.0:
            hist[H_DU, k] = du_ds / dth_ds
            hist[H_DT, k] = h / dth_ds
        else:  # passing at zero speed: no finite slope; the lookup limiter then goes linear
            hist[H_DU, k] = 0.0
            hist[H_DT, k] = 0.0
        j += 1
    meta[M_J_FRONT] = j - 1
    meta[M_FRONT] = th1


@njit
def _cell(y0, dy0, y1, dy1, dphi, s):
    rise = abs(y1 - y0)
    if abs(dy0) * dphi > 3.0 * rise or abs(dy1) * dphi > 3.0 * rise:
        return y0 + s * (y1 - y0)
    y, _ = hermite(y0, dy0, y1, dy1, dphi, s)
    return y


@njit_inline
def history_cell(meta, m, theta):
    """``(k0, k1, s)``: the ring slots of the grid cell around ``theta`` and the position
    ``s`` in [0, 1] inside it; a query outside the stored range is clamped to the nearest end
    and counted in ``meta[M_OUT_OF_RANGE]``."""
    dphi = meta[M_DPHI]
    j_front = int(meta[M_J_FRONT])
    x = theta / dphi
    j = math.floor(x)
    s = x - j
    if j < j_front - m + 1:
        j, s = j_front - m + 1, 0.0
        meta[M_OUT_OF_RANGE] += 1.0
    elif j + 1 > j_front:
        j, s = j_front - 1, 1.0
        meta[M_OUT_OF_RANGE] += 1.0
    return j & (m - 1), (j + 1) & (m - 1), s


@njit_inline
def history_time(hist, meta, k0, k1, s):
    """``T`` [s] in the cell ``(k0, k1, s)`` of :func:`history_cell`: the time at which the
    front passed that angle (needed for the delay ``tau`` only, so only on recorded steps)."""
    return _cell(hist[H_T, k0], hist[H_DT, k0], hist[H_T, k1], hist[H_DT, k1], meta[M_DPHI], s)


@njit_inline
def history_lookup(hist, meta, theta):
    """``(U(theta), T(theta))``: position and time at which the front passed ``theta``."""
    k0, k1, s = history_cell(meta, hist.shape[1], theta)
    u = _cell(hist[H_U, k0], hist[H_DU, k0], hist[H_U, k1], hist[H_DU, k1], meta[M_DPHI], s)
    return u, history_time(hist, meta, k0, k1, s)


@njit_inline
def history_deepest_cell(hist, meta, theta, sector, passes):
    """The deepest (largest) ``U`` among the last ``passes`` passes at ``theta``,
    ``max_k U(theta - k sector)`` for ``k = 1 .. passes``, and its cell ``(k0, k1, s)`` for
    :func:`history_time`; the ring must span ``passes + 1`` sectors."""
    m = hist.shape[1]
    dphi = meta[M_DPHI]
    k0, k1, s = history_cell(meta, m, theta - sector)
    u_best = _cell(hist[H_U, k0], hist[H_DU, k0], hist[H_U, k1], hist[H_DU, k1], dphi, s)
    for k in range(2, passes + 1):
        c0, c1, sk = history_cell(meta, m, theta - k * sector)
        u = _cell(hist[H_U, c0], hist[H_DU, c0], hist[H_U, c1], hist[H_DU, c1], dphi, sk)
        if u > u_best:
            u_best, k0, k1, s = u, c0, c1, sk
    return u_best, k0, k1, s


@njit_inline
def history_lookup_deepest(hist, meta, theta, sector, passes):
    """:func:`history_deepest_cell` with its ``T``: ``(U, T)`` of the deepest of the last
    ``passes`` passes at ``theta`` (with one pass, :func:`history_lookup` at
    ``theta - sector``)."""
    u, k0, k1, s = history_deepest_cell(hist, meta, theta, sector, passes)
    return u, history_time(hist, meta, k0, k1, s)
