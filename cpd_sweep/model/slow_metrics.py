"""The slow bit speed and its metrics from a stored series (numpy reference of
:mod:`cpd_sweep.numerics.slow`, which streams the same definitions inside the kernel).

``slow`` is the raw bit rotary speed low-passed below the impact frequency by a moving average
over exactly one impact period (``docs/metrics.md``, "Slow bit speed"); ``S1_slow`` is its
range over twice the surface speed and ``growth_rate`` the fitted exponential growth (+) or
decay (-) of its envelope.
"""
from __future__ import annotations

import math

import numpy as np

from cpd_sweep.numerics.slow import GROWTH_BLOCKS, GROWTH_RMS_FLOOR, slow_samples

__all__ = ["GROWTH_BLOCKS", "slow_bit_speed", "slow_metrics", "slow_samples", "slow_window"]


def slow_window(p, dt: float) -> float:
    """Filter length of a run [samples]: one impact period over ``dt`` [s] when an impact
    load is on, else 0 (as the kernel computes it from its run record)."""
    return float(slow_samples(2.0 * math.pi * p.impact_frequency, p.axial_impact_amplitude,
                              p.torsional_impact_amplitude, dt))


def _weights(m: float) -> np.ndarray:
    """Trapezoid weights (oldest sample first) of the mean over ``m`` samples of the
    piecewise-linear interpolant, times ``m``: they sum to ``m``."""
    lo = math.floor(m)
    r = m - lo
    w = np.zeros(lo + 2)
    w[1:] = 1.0          # the running sum of samples k - L .. k
    w[1] -= 0.5          # trapezoid ends
    w[-1] -= 0.5
    w[1] += r * (1.0 - 0.5 * r)   # the fraction r of the interval before them
    w[0] += 0.5 * r * r
    return w


def slow_bit_speed(bit_rotary_speed, m: float) -> np.ndarray:
    """Slow bit speed [rad/s] of equally spaced samples: the mean over the last ``m`` sample
    intervals (``m = slow_samples(...)``, a float) of the linear interpolant, one value per
    sample from sample ``floor(m) + 1`` on; the raw speed itself for ``m = 0``."""
    w = np.asarray(bit_rotary_speed, dtype=np.float64)
    if m == 0.0:
        return w.copy()
    if not m > 0.0:
        raise ValueError(f"m = {m!r}: the filter length must be >= 0 samples")
    wts = _weights(m)
    if w.size < wts.size:
        return np.empty(0)
    x = w - w[0]  # as the kernel: shifted by the first sample, so the sums stay small
    return w[0] + np.correlate(x, wts, "valid") / m


def slow_metrics(t, bit_rotary_speed, m: float, rotary_speed_ref: float) -> dict:
    """``S1_slow``, ``growth_rate`` [1/s], ``growth_fit_start`` and ``growth_fit_end`` [s] of
    the window samples ``t`` [s], ``bit_rotary_speed`` [rad/s] (equally spaced), for a filter
    of ``m`` samples and the surface speed ``rotary_speed_ref`` [rad/s]; NaN where
    undefined (see ``numerics.slow.slow_finalize``)."""
    t = np.asarray(t, dtype=np.float64)
    y = slow_bit_speed(bit_rotary_speed, m)
    t = t[t.size - y.size:]
    out = dict.fromkeys(("S1_slow", "growth_rate", "growth_fit_start", "growth_fit_end"),
                        np.nan)
    if y.size == 0:
        return out
    if rotary_speed_ref > 0.0:
        out["S1_slow"] = (y.max() - y.min()) / (2.0 * rotary_speed_ref)
    block = y.size // GROWTH_BLOCKS
    if block == 0:
        return out
    skip = y.size - GROWTH_BLOCKS * block
    yb = y[skip:].reshape(GROWTH_BLOCKS, block)
    tb = t[skip:].reshape(GROWTH_BLOCKS, block)
    out["growth_fit_start"], out["growth_fit_end"] = tb[0, 0], tb[-1, -1]
    d = yb - yb[:, :1]  # each block shifted by its first sample, as the kernel
    var = np.mean(d * d, axis=1) - np.mean(d, axis=1) ** 2
    floor = GROWTH_RMS_FLOOR * max(rotary_speed_ref, 0.0)
    if not np.all(var > floor * floor):
        return out
    z = 0.5 * np.log(var)
    tc = 0.5 * (tb[:, 0] + tb[:, -1])
    tc = tc - tc.mean()
    out["growth_rate"] = float(np.sum(tc * (z - z.mean())) / np.sum(tc * tc))
    return out
