"""Streaming summary accumulators for the bit response (njit, no allocation).

The kernel owns one float64 array ``acc`` of length :func:`acc_length` per run, calls
:func:`acc_reset` once, :func:`acc_update` once per integration step inside the analysis
window (``t >= t_transient``; fixed step, so every sample has equal weight), and
:func:`acc_finalize` once at the end. The metrics, their order and their units are declared in
:mod:`cpd_sweep.model.metrics` (``SUMMARY_NAMES``);
:func:`cpd_sweep.model.metrics.summary_from_series` is the numpy reference that this module must
reproduce to 1e-12 relative.

Accuracy: a 60 s run at 1e-4 s is 6e5 samples, so naive running sums lose up to ~1e-11
relative. Every sum therefore uses Neumaier (compensated) summation, and the two standard
deviations are computed from sums of the signal *shifted by its first sample in the window*, so
``E[d**2] - E[d]**2`` does not cancel catastrophically when the mean (e.g. 24 kN of WOB) is
much larger than the fluctuation.
"""
import math

from cpd_sweep.numerics.compensated import comp_add as _add
from cpd_sweep.numerics.compensated import comp_total as _total
from cpd_sweep.numerics.jit import njit, njit_inline
from cpd_sweep.numerics.slow import (N_SLOW, slow_finalize, slow_reset, slow_ring_size,
                                     slow_update)

G0 = 9.80665  # m s-2, standard gravity (exact, CGPM 1901)
RAD_S_TO_RPM = 60.0 / (2.0 * math.pi)
# Stick-slip cycle detector: a cycle is counted at an upward crossing of rotary_speed_ref
# (Omega0) that follows a dip below (1 - CROSSING_BAND) * Omega0. The band keeps the 20 Hz
# ripple of CPD (about +-6 % of Omega0) and noise from counting as cycles; only oscillations
# whose trough reaches half the surface speed (S1 >~ 0.5 for a symmetric swing) count.
CROSSING_BAND = 0.5
# Reversals of the bit's axial speed are sign changes counted with this hysteresis [m/s]: a
# reversal is a change of side between samples beyond +REVERSAL_TOL and -REVERSAL_TOL, so the
# round-off left on a bit held at rest (about 1e-17 m/s) is not counted, and any motion of a
# nanometre per second or more is.
REVERSAL_TOL = 1e-9

# Layout of acc. Each compensated sum occupies two slots: [sum, compensation].
_N = 0            # number of samples
_A2 = 1           # sum of a**2                      (2 slots)
_W = 3            # sum of omega                     (2 slots)
_V = 5            # sum of axial velocity            (2 slots)
_P = 7            # sum of TOB * omega               (2 slots)
_WOB = 9          # sum of (WOB - WOB_first)         (2 slots)
_WOB2 = 11        # sum of (WOB - WOB_first)**2      (2 slots)
_TOB = 13         # sum of (TOB - TOB_first)         (2 slots)
_TOB2 = 15        # sum of (TOB - TOB_first)**2      (2 slots)
_N_NEG = 17       # samples with omega < 0
_N_STICK = 18     # samples with |omega| < stick_threshold
_N_BOUNCE = 19    # samples with WOB <= 0
_W_MIN = 20
_W_MAX = 21
_V_MIN = 22
_V_MAX = 23
_X_FIRST = 24     # bit axial displacement at the first sample of the window
_X_LAST = 25
_WOB_FIRST = 26   # shift for the WOB variance
_TOB_FIRST = 27
_ARMED = 28       # 1.0 once omega dipped below the lower band edge since the last crossing
_N_CROSS = 29
_T_CROSS_FIRST = 30
_T_CROSS_LAST = 31
_T_PREV = 32      # previous sample, for interpolating the crossing time
_W_PREV = 33
_V_SIDE = 34      # side of 0 of the last axial velocity beyond REVERSAL_TOL (+1, -1; 0 none)
_N_REV = 35       # reversals of the axial velocity
_T_FIRST = 36     # time of the first sample of the window
_SLOW = 37        # the slow bit speed's section (``numerics.slow``), then its ring
N_ACC = _SLOW + N_SLOW  # without the ring: see acc_length


@njit
def acc_length(slow_m):
    """Length of ``acc`` for a slow filter of ``slow_m`` samples
    (``numerics.slow.slow_samples``; 0 = no filter)."""
    return N_ACC + slow_ring_size(slow_m)


@njit
def acc_reset(acc, n_window, slow_m):
    """Initialise ``acc`` (length :func:`acc_length` ``(slow_m)``) for ``n_window`` window
    samples: sums and counts 0, min +inf, max -inf; the slow filter spans ``slow_m`` samples."""
    for i in range(_SLOW):
        acc[i] = 0.0
    acc[_W_MIN] = math.inf
    acc[_V_MIN] = math.inf
    acc[_W_MAX] = -math.inf
    acc[_V_MAX] = -math.inf
    for i in (_T_CROSS_FIRST, _T_CROSS_LAST, _T_PREV, _W_PREV, _T_FIRST):
        acc[i] = math.nan
    slow_reset(acc, _SLOW, n_window, slow_m)


@njit_inline
def acc_update(acc, t, bit_axial_acceleration, bit_axial_velocity, bit_rotary_speed,
               bit_axial_displacement, weight_on_bit, torque_on_bit, rotary_speed_ref,
               stick_threshold):
    """Add one sample of the bit state to ``acc``.

    Parameters
    ----------
    acc : ndarray of float64, shape (acc_length(slow_m),)
        Accumulator, initialised by :func:`acc_reset`; updated in place.
    t : float
        Time of the sample, s.
    bit_axial_acceleration : float
        m s-2.
    bit_axial_velocity : float
        m s-1, positive downhole (drilling).
    bit_rotary_speed : float
        rad s-1, positive in the drilling direction.
    bit_axial_displacement : float
        m, positive downhole.
    weight_on_bit : float
        N, positive in compression; <= 0 means off bottom.
    torque_on_bit : float
        N m.
    rotary_speed_ref : float
        Surface speed Omega0, rad s-1 (reference of the crossing detector).
    stick_threshold : float
        rad s-1; a sample with ``|omega| < stick_threshold`` counts as stuck.
    """
    w = bit_rotary_speed
    v = bit_axial_velocity
    first = acc[_N] == 0.0
    if first:
        acc[_X_FIRST] = bit_axial_displacement
        acc[_WOB_FIRST] = weight_on_bit
        acc[_TOB_FIRST] = torque_on_bit
        acc[_T_FIRST] = t
    acc[_N] += 1.0
    _add(acc, _A2, bit_axial_acceleration * bit_axial_acceleration)
    _add(acc, _W, w)
    _add(acc, _V, v)
    _add(acc, _P, torque_on_bit * w)
    d = weight_on_bit - acc[_WOB_FIRST]
    _add(acc, _WOB, d)
    _add(acc, _WOB2, d * d)
    d = torque_on_bit - acc[_TOB_FIRST]
    _add(acc, _TOB, d)
    _add(acc, _TOB2, d * d)
    if w < 0.0:
        acc[_N_NEG] += 1.0
    if abs(w) < stick_threshold:
        acc[_N_STICK] += 1.0
    if weight_on_bit <= 0.0:
        acc[_N_BOUNCE] += 1.0
    # Written as explicit comparisons so that NaN never replaces a finite extreme silently;
    # a NaN sample still poisons the sums (and hence the means), which is the intended alarm.
    if w < acc[_W_MIN]:
        acc[_W_MIN] = w
    if w > acc[_W_MAX]:
        acc[_W_MAX] = w
    if v < acc[_V_MIN]:
        acc[_V_MIN] = v
    if v > acc[_V_MAX]:
        acc[_V_MAX] = v
    acc[_X_LAST] = bit_axial_displacement
    side = 1.0 if v > REVERSAL_TOL else (-1.0 if v < -REVERSAL_TOL else 0.0)
    if side != 0.0:
        if acc[_V_SIDE] != 0.0 and side != acc[_V_SIDE]:
            acc[_N_REV] += 1.0
        acc[_V_SIDE] = side
    if rotary_speed_ref > 0.0:
        if w < (1.0 - CROSSING_BAND) * rotary_speed_ref:
            acc[_ARMED] = 1.0
        elif w >= rotary_speed_ref and acc[_ARMED] == 1.0:
            # Armed implies an earlier sample below Omega0, so the previous one exists and
            # w_prev < Omega0 <= w: linear interpolation is well defined.
            wp = acc[_W_PREV]
            tp = acc[_T_PREV]
            tc = tp + (rotary_speed_ref - wp) * (t - tp) / (w - wp)
            if acc[_N_CROSS] == 0.0:
                acc[_T_CROSS_FIRST] = tc
            acc[_T_CROSS_LAST] = tc
            acc[_N_CROSS] += 1.0
            acc[_ARMED] = 0.0
    acc[_T_PREV] = t
    acc[_W_PREV] = w
    slow_update(acc, _SLOW, t, w)


@njit
def acc_finalize(acc, rotary_speed_ref, bit_radius, out):
    """Write the metrics, in the order of ``cpd_sweep.model.metrics.SUMMARY_NAMES``, into ``out``.

    Parameters
    ----------
    acc : ndarray of float64, shape (acc_length(slow_m),)
        Accumulator after the last :func:`acc_update`.
    rotary_speed_ref : float
        Surface speed Omega0, rad s-1 (denominator of S1).
    bit_radius : float
        m; bit face area is ``pi * bit_radius**2`` (MSE).
    out : ndarray of float64, shape (len(SUMMARY_NAMES),)
        Filled in place. An empty window gives NaN everywhere.
    """
    n = acc[_N]
    if n == 0.0:
        for i in range(out.shape[0]):
            out[i] = math.nan
        return
    w_mean = _total(acc, _W) / n
    v_mean = _total(acc, _V) / n
    m1 = _total(acc, _WOB) / n
    wob_mean = acc[_WOB_FIRST] + m1
    wob_std = math.sqrt(max(_total(acc, _WOB2) / n - m1 * m1, 0.0))
    m1 = _total(acc, _TOB) / n
    tob_mean = acc[_TOB_FIRST] + m1
    tob_std = math.sqrt(max(_total(acc, _TOB2) / n - m1 * m1, 0.0))
    power_mean = _total(acc, _P) / n
    area = math.pi * bit_radius * bit_radius
    if rotary_speed_ref > 0.0:
        s1 = (acc[_W_MAX] - acc[_W_MIN]) / (2.0 * rotary_speed_ref)
    else:
        s1 = math.nan
    if acc[_N_CROSS] >= 2.0:
        freq = (acc[_N_CROSS] - 1.0) / (acc[_T_CROSS_LAST] - acc[_T_CROSS_FIRST])
    else:
        freq = math.nan
    if v_mean > 0.0:
        mse = wob_mean / area + power_mean / (area * v_mean)
    else:
        mse = math.nan
    out[0] = math.sqrt(_total(acc, _A2) / n) / G0            # Sa
    out[1] = s1                                               # S1
    out[2] = 100.0 * acc[_N_NEG] / n                          # S2
    out[3] = acc[_N_STICK] / n                                # stick_fraction
    out[4] = freq                                             # stick_slip_frequency
    out[5] = acc[_W_MAX]                                      # bit_speed_max
    out[6] = acc[_W_MIN]                                      # bit_speed_min
    out[7] = w_mean                                           # bit_speed_mean
    out[8] = acc[_W_MAX] * RAD_S_TO_RPM                       # bit_speed_max_rpm
    out[9] = acc[_W_MIN] * RAD_S_TO_RPM                       # bit_speed_min_rpm
    out[10] = w_mean * RAD_S_TO_RPM                           # bit_speed_mean_rpm
    out[11] = acc[_V_MAX]                                     # bit_axial_velocity_max
    out[12] = acc[_V_MIN]                                     # bit_axial_velocity_min
    out[13] = v_mean                                          # bit_axial_velocity_mean
    out[14] = v_mean                                          # rop
    out[15] = v_mean * 3600.0                                 # rop_m_per_h
    out[16] = acc[_X_LAST] - acc[_X_FIRST]                    # penetration
    out[17] = acc[_N_BOUNCE] / n                              # bounce_fraction
    out[18] = wob_mean                                        # wob_mean
    out[19] = tob_mean                                        # tob_mean
    out[20] = wob_std                                         # wob_rms_fluctuation
    out[21] = tob_std                                         # tob_rms_fluctuation
    out[22] = mse                                             # mse
    slow_finalize(acc, _SLOW, rotary_speed_ref, out, 23)      # S1_slow ... growth_fit_end
    span = acc[_T_PREV] - acc[_T_FIRST]
    out[27] = acc[_N_REV] / span if span > 0.0 else math.nan  # bit_axial_reversal_rate
