"""Vibration and drilling-performance metrics of the bit: declaration and numpy reference.

Every summary metric is declared once in :data:`SUMMARY_VARS` (name, UDUNITS units, long name);
the dataset layer copies these to the NetCDF attributes. Two implementations share the
definitions (see ``docs/metrics.md``):

* :mod:`cpd_sweep.numerics.accumulate`: streaming accumulators inside the numba kernel, so no
  trace has to be stored. This is what goes into sweep summaries.
* :func:`summary_from_series`: plain numpy over stored series, for notebooks and for checking
  the kernel; on the same samples it equals the streaming result to 1e-12 relative.

:func:`spectral_stick_slip_frequency` is a second, spectral estimate of the stick-slip
frequency from a stored series; it is not part of the summaries.
"""
from dataclasses import dataclass

import numpy as np

from cpd_sweep.model.slow_metrics import GROWTH_BLOCKS, slow_metrics
from cpd_sweep.numerics.accumulate import CROSSING_BAND, G0, RAD_S_TO_RPM, REVERSAL_TOL


@dataclass(frozen=True)
class MetricVar:
    """Declaration of one output variable: ``units`` is a UDUNITS string."""

    name: str
    units: str
    long_name: str


SUMMARY_VARS = (
    MetricVar("Sa", "1", "RMS bit axial acceleration in units of standard gravity "
              "(g0 = 9.80665 m s-2)"),
    MetricVar("S1", "1", "bit rotary speed range over twice the surface speed, "
              "(max - min) / (2 Omega0)"),
    MetricVar("S2", "percent", "share of time in backward rotation (bit rotary speed < 0)"),
    MetricVar("stick_fraction", "1", "share of time stuck (|bit rotary speed| < stick_threshold)"),
    MetricVar("stick_slip_frequency", "Hz", "stick-slip frequency from upward crossings of "
              "Omega0 with hysteresis (NaN without oscillation)"),
    MetricVar("bit_speed_max", "rad s-1", "maximum bit rotary speed"),
    MetricVar("bit_speed_min", "rad s-1", "minimum bit rotary speed"),
    MetricVar("bit_speed_mean", "rad s-1", "mean bit rotary speed"),
    MetricVar("bit_speed_max_rpm", "rpm", "maximum bit rotary speed"),
    MetricVar("bit_speed_min_rpm", "rpm", "minimum bit rotary speed"),
    MetricVar("bit_speed_mean_rpm", "rpm", "mean bit rotary speed"),
    MetricVar("bit_axial_velocity_max", "m s-1", "maximum bit axial velocity"),
    MetricVar("bit_axial_velocity_min", "m s-1", "minimum bit axial velocity"),
    MetricVar("bit_axial_velocity_mean", "m s-1", "mean bit axial velocity"),
    MetricVar("rop", "m s-1", "rate of penetration (mean bit axial velocity)"),
    MetricVar("rop_m_per_h", "m h-1", "rate of penetration (mean bit axial velocity)"),
    MetricVar("penetration", "m", "bit axial displacement, last minus first sample of window"),
    MetricVar("bounce_fraction", "1", "share of time off bottom (weight on bit <= 0)"),
    MetricVar("wob_mean", "N", "mean weight on bit"),
    MetricVar("tob_mean", "N m", "mean torque on bit"),
    MetricVar("wob_rms_fluctuation", "N", "standard deviation of weight on bit"),
    MetricVar("tob_rms_fluctuation", "N m", "standard deviation of torque on bit"),
    MetricVar("mse", "Pa", "mechanical specific energy (Teale), "
              "mean(WOB)/A + mean(TOB*omega)/(A*ROP) (NaN if ROP <= 0)"),
    MetricVar("S1_slow", "1", "range of the slow bit rotary speed (moving average over one "
              "impact period; the raw speed without impact) over twice the surface speed"),
    MetricVar("growth_rate", "s-1", "exponential growth (+) or decay (-) rate of the RMS of the "
              f"slow bit rotary speed about its block mean, fitted over {GROWTH_BLOCKS} equal "
              "blocks from growth_fit_start to growth_fit_end (NaN: no oscillation to fit)"),
    MetricVar("growth_fit_start", "s", "time of the first sample of the growth_rate fit"),
    MetricVar("growth_fit_end", "s", "time of the last sample of the growth_rate fit"),
    MetricVar("bit_axial_reversal_rate", "s-1", "sign changes of the bit axial velocity per "
              f"second (hysteresis {REVERSAL_TOL:g} m s-1; NaN for a window of one sample)"),
)
SUMMARY_NAMES = tuple(v.name for v in SUMMARY_VARS)


def _crossing_frequency(t, w, rotary_speed_ref):
    """Stick-slip frequency from hysteretic upward crossings of ``rotary_speed_ref``, Hz.

    Vectorised twin of the state machine in ``accumulate.acc_update``: label every sample -1
    (below the lower band edge: arms), +1 (at or above Omega0: fires if armed) or 0; a crossing
    is a +1 whose nearest non-zero predecessor is -1.
    """
    if not rotary_speed_ref > 0.0:
        return np.nan
    label = np.zeros(w.shape, dtype=np.int8)
    label[w < (1.0 - CROSSING_BAND) * rotary_speed_ref] = -1
    label[w >= rotary_speed_ref] = 1
    idx = np.flatnonzero(label)
    lab = label[idx]
    i = idx[1:][(lab[:-1] == -1) & (lab[1:] == 1)]
    if i.size < 2:
        return np.nan
    # Same interpolation, same operation order as the kernel, for bitwise-equal crossing times.
    tc = t[i - 1] + (rotary_speed_ref - w[i - 1]) * (t[i] - t[i - 1]) / (w[i] - w[i - 1])
    return (i.size - 1.0) / (tc[-1] - tc[0])


def reversal_count(v, tol=REVERSAL_TOL) -> int:
    """Sign changes of ``v`` counted with hysteresis ``tol``: changes of side between the
    samples beyond ``+tol`` and ``-tol`` (samples inside the band keep the last side)."""
    v = np.asarray(v, dtype=np.float64)
    side = np.where(v > tol, 1, np.where(v < -tol, -1, 0))
    side = side[side != 0]
    return int(np.count_nonzero(side[1:] != side[:-1]))


def summary_from_series(t, bit_axial_acceleration, bit_axial_velocity, bit_rotary_speed,
                        bit_axial_displacement, weight_on_bit, torque_on_bit, *,
                        rotary_speed_ref, bit_radius, t_transient, stick_threshold=0.1,
                        slow_samples=0.0):
    """Summary metrics of one run from stored, equally spaced series (numpy reference).

    Parameters
    ----------
    t : array_like, shape (n,)
        Sample times, s, increasing with a fixed step (every sample has equal weight).
    bit_axial_acceleration : array_like, shape (n,)
        m s-2.
    bit_axial_velocity : array_like, shape (n,)
        m s-1, positive downhole.
    bit_rotary_speed : array_like, shape (n,)
        rad s-1.
    bit_axial_displacement : array_like, shape (n,)
        m, positive downhole.
    weight_on_bit : array_like, shape (n,)
        N, positive in compression.
    torque_on_bit : array_like, shape (n,)
        N m.
    rotary_speed_ref : float
        Surface speed Omega0, rad s-1.
    bit_radius : float
        m.
    t_transient : float
        s; only samples with ``t >= t_transient`` are used (the kernel must feed the
        accumulators exactly these samples).
    stick_threshold : float, optional
        rad s-1; a sample is stuck when ``|omega| < stick_threshold``. Default 0.1.
    slow_samples : float, optional
        Length of the slow filter in samples (one impact period over the sample step, see
        ``model.slow_metrics.slow_window``); 0 (the default) = no filter.

    Returns
    -------
    dict of str to float
        One entry per name in :data:`SUMMARY_NAMES`; all NaN for an empty window.
    """
    t = np.asarray(t, dtype=np.float64)
    keep = t >= t_transient
    series = [np.asarray(x, dtype=np.float64)[keep] for x in (
        bit_axial_acceleration, bit_axial_velocity, bit_rotary_speed,
        bit_axial_displacement, weight_on_bit, torque_on_bit)]
    a, v, w, x, wob, tob = series
    t = t[keep]
    if t.size == 0:
        return dict.fromkeys(SUMMARY_NAMES, np.nan)
    area = np.pi * bit_radius * bit_radius
    rop = np.mean(v)
    wob_mean = np.mean(wob)
    omega0 = rotary_speed_ref
    res = {
        "Sa": np.sqrt(np.mean(a * a)) / G0,
        "S1": (w.max() - w.min()) / (2.0 * omega0) if omega0 > 0.0 else np.nan,
        "S2": 100.0 * np.count_nonzero(w < 0.0) / w.size,
        "stick_fraction": np.count_nonzero(np.abs(w) < stick_threshold) / w.size,
        "stick_slip_frequency": _crossing_frequency(t, w, omega0),
        "bit_speed_max": w.max(),
        "bit_speed_min": w.min(),
        "bit_speed_mean": np.mean(w),
        "bit_axial_velocity_max": v.max(),
        "bit_axial_velocity_min": v.min(),
        "bit_axial_velocity_mean": rop,
        "rop": rop,
        "rop_m_per_h": rop * 3600.0,
        "penetration": x[-1] - x[0],
        "bounce_fraction": np.count_nonzero(wob <= 0.0) / wob.size,
        "wob_mean": wob_mean,
        "tob_mean": np.mean(tob),
        "wob_rms_fluctuation": np.std(wob),
        "tob_rms_fluctuation": np.std(tob),
        # Power-based form: mean(TOB*omega) is the mean rotary power at the bit, which stays
        # right when torque and speed co-vary (stick-slip), unlike mean(TOB)*mean(omega).
        "mse": wob_mean / area + np.mean(tob * w) / (area * rop) if rop > 0.0 else np.nan,
    }
    span = t[-1] - t[0]
    res["bit_axial_reversal_rate"] = reversal_count(v) / span if span > 0.0 else np.nan
    for k in ("max", "min", "mean"):
        res[f"bit_speed_{k}_rpm"] = res[f"bit_speed_{k}"] * RAD_S_TO_RPM
    res.update(slow_metrics(t, w, slow_samples, omega0))
    return {name: float(res[name]) for name in SUMMARY_NAMES}


def spectral_stick_slip_frequency(t, bit_rotary_speed, cutoff_hz=2.0, *, rel_floor=1e-6):
    """Dominant frequency of the bit rotary speed below ``cutoff_hz``, Hz (spectral estimate).

    The mean is removed, a Hann window applied, and the largest FFT magnitude in
    ``(0, cutoff_hz]`` is refined by a parabola through the log magnitudes of the peak bin and
    its neighbours (Gaussian interpolation), which is accurate to a few per cent of a bin for a
    periodic signal. The cut-off keeps the 10-50 Hz impact forcing out of the estimate.

    Parameters
    ----------
    t : array_like, shape (n,)
        Sample times, s, equally spaced (checked to 1e-6 relative).
    bit_rotary_speed : array_like, shape (n,)
        rad s-1. Typically the analysis window of a stored trace.
    cutoff_hz : float, optional
        Upper frequency limit of the search, Hz. Default 2.0.
    rel_floor : float, optional
        The in-band peak must reach this fraction of the largest magnitude at any frequency;
        below it, the band holds only window leakage of the impact forcing. Default 1e-6.

    Returns
    -------
    float
        Hz. NaN when there is no oscillation: fewer than 8 samples, a constant signal
        (peak-to-peak <= 1e-12 of its magnitude), or a peak in the first two bins, i.e. fewer
        than two cycles in the window (a trend or a transient, not an oscillation), or an
        in-band peak below ``rel_floor``.
    """
    t = np.asarray(t, dtype=np.float64)
    w = np.asarray(bit_rotary_speed, dtype=np.float64)
    if t.shape != w.shape or t.ndim != 1:
        raise ValueError("t and bit_rotary_speed must be 1-D arrays of the same length")
    n = t.size
    if n < 8 or np.ptp(w) <= 1e-12 * np.max(np.abs(w)):
        return np.nan
    dt = np.diff(t)
    if np.any(np.abs(dt - dt.mean()) > 1e-6 * dt.mean()):
        raise ValueError("spectral_stick_slip_frequency needs equally spaced samples")
    step = (t[-1] - t[0]) / (n - 1)
    mag = np.abs(np.fft.rfft((w - w.mean()) * np.hanning(n)))
    freq = np.fft.rfftfreq(n, step)
    band = np.flatnonzero((freq > 0.0) & (freq <= cutoff_hz))
    if band.size == 0:
        return np.nan
    k = band[np.argmax(mag[band])]
    if k < 2 or k + 1 >= mag.size or mag[k] <= rel_floor * mag.max():
        return np.nan
    lm, l0, lp = np.log(mag[k - 1:k + 2] + 1e-300)
    denom = lm - 2.0 * l0 + lp
    shift = 0.5 * (lm - lp) / denom if denom < 0.0 else 0.0
    return float((k + shift) / (n * step))
