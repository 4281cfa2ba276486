"""Streaming slow bit speed: a moving average over one impact period, its range (``S1_slow``)
and the growth rate of its envelope (``growth_rate``); njit, no allocation.

The slow section of the accumulator array starts at an offset ``o`` chosen by
:mod:`cpd_sweep.numerics.accumulate`: :data:`N_SLOW` fixed slots, then a ring of
:func:`slow_ring_size` ``(m)`` samples. Definitions (``docs/metrics.md``, "Slow bit speed"):

* Filter. ``m`` = impact period / dt (samples, a float; 0 = no filter). The slow speed at
  window sample ``k`` is the mean over the last ``m dt`` seconds of the piecewise-linear
  interpolant of the raw speed, i.e. the trapezoid rule over the last ``L = floor(m)``
  intervals plus the fraction ``r = m - L`` of the interval before them::

      y_k = w0 + (1/m) [ S_k - (x_{k-L} + x_k) / 2 + r ((1 - r/2) x_{k-L} + (r/2) x_{k-L-1}) ]

  with ``x = w - w0`` (``w0`` the first window sample, so the running sum ``S_k`` of
  ``x_{k-L} .. x_k`` stays small and is compensated). The first slow value is at window sample
  ``L + 1``. Without a filter (``m = 0``) the slow speed is the raw speed.
* Envelope growth. The slow samples are cut into :data:`GROWTH_BLOCKS` blocks of equal sample
  count (the remainder dropped at the start); per block the RMS of the slow speed about the
  block's own mean; ``growth_rate`` is the least-squares slope of ``log RMS`` against the
  block's mid time (the mean of its first and last sample times).
"""
import math

from cpd_sweep.numerics.compensated import comp_add, comp_total
from cpd_sweep.numerics.jit import njit, njit_inline

GROWTH_BLOCKS = 8
# A block RMS below this fraction of Omega0 is rounding noise (or the filter's residue of the
# impact ripple), not an envelope: growth_rate is then NaN.
GROWTH_RMS_FLOOR = 1e-10

# Layout of the slow section, relative to its offset o. Compensated sums take two slots.
_M = 0          # filter length in samples (0: no filter)
_L = 1          # floor(m)
_R = 2          # m - floor(m)
_COUNT = 3      # window samples seen
_FILL = 4       # window samples before the first slow value (L + 1, or 0 without filter)
_SKIP = 5       # slow samples dropped before block 0
_BLOCK = 6      # slow samples per block (0: too few for a fit)
_EXPECTED = 7   # window samples announced at reset
_W0 = 8         # first raw sample (shift of the ring)
_SUM = 9        # running sum of x over the last L + 1 samples (2 slots)
_Y_MIN = 11
_Y_MAX = 12
_SLOT = 13      # ring slot of the next sample (its index modulo L + 2, counted)
_AT_BLOCK = 14  # growth block of the next slow sample in the fit (counted; GROWTH_BLOCKS: past)
_IN_BLOCK = 15  # its position inside that block (counted)
_BLOCKS = 16    # per block: shift, sum d (2), sum d**2 (2), first time, last time
_PER_BLOCK = 7
N_SLOW = _BLOCKS + _PER_BLOCK * GROWTH_BLOCKS
N_SLOW_OUT = 4  # S1_slow, growth_rate, growth_fit_start, growth_fit_end


@njit
def slow_samples(omega_impact, fa, ft, dt):
    """Filter length [samples]: one impact period ``2 pi / (omega_impact dt)`` when an impact
    load is on (``fa > 0`` N or ``ft > 0`` N m, and ``omega_impact > 0`` rad/s), else 0."""
    if omega_impact > 0.0 and (fa > 0.0 or ft > 0.0):
        return 2.0 * math.pi / (omega_impact * dt)
    return 0.0


@njit
def slow_ring_size(m):
    """Ring slots the filter of length ``m`` samples needs: ``floor(m) + 2`` (0 without)."""
    if m > 0.0:
        return int(math.floor(m)) + 2
    return 0


@njit
def slow_reset(acc, o, n_window, m):
    """Initialise the slow section at ``acc[o:]`` for ``n_window`` window samples and a filter
    of ``m`` samples (see :func:`slow_samples`); the ring must fit in ``acc``."""
    if acc.shape[0] < o + N_SLOW + slow_ring_size(m):
        raise ValueError("accumulator array too short for the slow filter (acc_length)")
    for i in range(N_SLOW):
        acc[o + i] = 0.0
    fill = 0
    if m > 0.0:
        lo = math.floor(m)
        acc[o + _L] = lo
        acc[o + _R] = m - lo
        fill = int(lo) + 1
    acc[o + _M] = m
    acc[o + _FILL] = fill
    n_slow = max(n_window - fill, 0)
    block = n_slow // GROWTH_BLOCKS
    acc[o + _BLOCK] = block
    acc[o + _SKIP] = n_slow - GROWTH_BLOCKS * block
    acc[o + _EXPECTED] = n_window
    acc[o + _Y_MIN] = math.inf
    acc[o + _Y_MAX] = -math.inf


@njit_inline
def slow_update(acc, o, t, w):
    """Add the raw bit speed ``w`` [rad/s] at time ``t`` [s] (one window sample)."""
    i = int(acc[o + _COUNT])
    acc[o + _COUNT] = i + 1
    m = acc[o + _M]
    if m == 0.0:
        y = w
    else:
        if i == 0:
            acc[o + _W0] = w
        x = w - acc[o + _W0]
        lo = int(acc[o + _L])
        ring = o + N_SLOW
        size = lo + 2
        k = int(acc[o + _SLOT])  # the ring slot of sample i, i % size (counted, not divided)
        acc[o + _SLOT] = k + 1 if k + 1 < size else 0
        acc[ring + k] = x
        comp_add(acc, o + _SUM, x)
        if i < lo + 1:
            return
        # samples i - L - 1 and i - L: slots (i + 1) % size and (i + 2) % size, as size = L + 2
        k_out = k + 1 if k + 1 < size else 0
        k_l = k_out + 1 if k_out + 1 < size else 0
        x_out = acc[ring + k_out]
        comp_add(acc, o + _SUM, -x_out)  # the sum now holds samples i - L .. i
        x_l = acc[ring + k_l]
        r = acc[o + _R]
        y = acc[o + _W0] + (comp_total(acc, o + _SUM) - 0.5 * (x_l + x)
                            + r * ((1.0 - 0.5 * r) * x_l + 0.5 * r * x_out)) / m
    if y < acc[o + _Y_MIN]:
        acc[o + _Y_MIN] = y
    if y > acc[o + _Y_MAX]:
        acc[o + _Y_MAX] = y
    block = int(acc[o + _BLOCK])
    # slow sample s = i - fill - skip of the fit is in block s // block at s % block; both
    # are counted from s = 0 (no integer division per sample)
    if block == 0 or i < int(acc[o + _FILL]) + int(acc[o + _SKIP]):
        return
    q = int(acc[o + _AT_BLOCK])
    if q >= GROWTH_BLOCKS:
        return
    r = int(acc[o + _IN_BLOCK])
    b = o + _BLOCKS + _PER_BLOCK * q
    if r == 0:
        acc[b] = y
        acc[b + 5] = t
    d = y - acc[b]
    comp_add(acc, b + 1, d)
    comp_add(acc, b + 3, d * d)
    acc[b + 6] = t
    if r + 1 == block:
        acc[o + _AT_BLOCK] = q + 1
        acc[o + _IN_BLOCK] = 0
    else:
        acc[o + _IN_BLOCK] = r + 1


@njit
def _block_log_rms(acc, b, block, floor):
    """log of the RMS about its mean of the block at ``acc[b:]`` of ``block`` samples; NaN
    at or below ``floor``."""
    m1 = comp_total(acc, b + 1) / block
    var = comp_total(acc, b + 3) / block - m1 * m1
    if not var > floor * floor:
        return math.nan
    return 0.5 * math.log(var)


@njit
def slow_finalize(acc, o, rotary_speed_ref, out, j):
    """Write ``S1_slow``, ``growth_rate`` [1/s], ``growth_fit_start`` and ``growth_fit_end``
    [s] into ``out[j:j + 4]``. NaN: S1_slow without slow samples (window shorter than the
    filter) or with ``rotary_speed_ref <= 0``; the growth fit with fewer slow samples than
    blocks, with another number of samples than announced, or with a block RMS at or below
    ``GROWTH_RMS_FLOOR * rotary_speed_ref``."""
    for k in range(N_SLOW_OUT):
        out[j + k] = math.nan
    if acc[o + _COUNT] <= acc[o + _FILL]:
        return
    if rotary_speed_ref > 0.0:
        out[j] = (acc[o + _Y_MAX] - acc[o + _Y_MIN]) / (2.0 * rotary_speed_ref)
    block = acc[o + _BLOCK]
    if block == 0.0 or acc[o + _COUNT] != acc[o + _EXPECTED]:
        return
    first = o + _BLOCKS
    last = first + _PER_BLOCK * (GROWTH_BLOCKS - 1)
    out[j + 2] = acc[first + 5]
    out[j + 3] = acc[last + 6]
    floor = GROWTH_RMS_FLOOR * max(rotary_speed_ref, 0.0)
    t_mean = 0.0
    z_mean = 0.0
    for k in range(GROWTH_BLOCKS):
        b = first + _PER_BLOCK * k
        z = _block_log_rms(acc, b, block, floor)
        if math.isnan(z):
            return
        t_mean += 0.5 * (acc[b + 5] + acc[b + 6])
        z_mean += z
    t_mean /= GROWTH_BLOCKS
    z_mean /= GROWTH_BLOCKS
    num = 0.0
    den = 0.0
    for k in range(GROWTH_BLOCKS):
        b = first + _PER_BLOCK * k
        dt = 0.5 * (acc[b + 5] + acc[b + 6]) - t_mean
        num += dt * (_block_log_rms(acc, b, block, floor) - z_mean)
        den += dt * dt
    out[j + 1] = num / den
