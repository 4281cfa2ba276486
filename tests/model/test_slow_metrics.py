"""S1_slow and growth_rate (issue 11 item 4) on synthetic bit speeds with known answers, for both
the numpy reference and the streaming accumulators (the ``summarize`` fixture runs each test
twice), and the two against each other to 1e-12."""
import math

import numpy as np
import pytest
from test_metrics import OMEGA0, run, signals, streaming, summarize  # noqa: F401 (fixture)

from cpd_sweep.model.metrics import summary_from_series
from cpd_sweep.model.slow_metrics import GROWTH_BLOCKS, slow_bit_speed
from cpd_sweep.numerics.accumulate import N_ACC, acc_length, acc_reset


def ripple_bound(amplitude, f, dt):
    """Largest slow value a pure sine ``amplitude sin(2 pi f t)`` can leave after the one-period
    mean of its linear interpolant (m = 1 / (f dt) samples, theta = 2 pi f dt). The exact
    period mean of the sine is 0; the trapezoid rule errs by (dt^3 / 12) |x''| per full interval
    and sum x'' over them is -omega^2 times the integral over the partial interval, at most
    (theta^2 / 12) A dt; linear interpolation errs by at most theta^2 A / 8 on the partial
    interval (< dt). So |slow| <= (1/12 + 1/8) A theta^2 dt / T = (5/24) A theta^2 / m."""
    theta = 2.0 * math.pi * f * dt
    return 5.0 / 24.0 * amplitude * theta ** 2 * (f * dt)


@pytest.mark.parametrize("dt", [1e-4, 1.3e-4])   # 500 and 384.6 samples per impact period
def test_moving_average_nulls_the_impact_ripple(summarize, dt):
    f, a_ripple, a_slow, f_slow = 20.0, 0.75, 2.0, 0.5
    t, s = signals(int(12.0 / dt), dt)
    ripple = a_ripple * np.sin(2 * np.pi * f * t + 0.3)
    s["w"] = OMEGA0 + ripple
    m = 1.0 / (f * dt)
    r = run(summarize, t, s, slow_samples=m)
    assert r["S1"] == pytest.approx(a_ripple / OMEGA0, rel=1e-4)
    assert r["S1_slow"] <= ripple_bound(a_ripple, f, dt) / OMEGA0
    # a slow sine keeps its swing times the gain of the continuous one-period mean,
    # sinc(f_slow / f): (max - min) / (2 Omega0) = a_slow sinc / Omega0
    s["w"] = OMEGA0 + a_slow * np.sin(2 * np.pi * f_slow * t) + ripple
    x = math.pi * f_slow / f
    r = run(summarize, t, s, slow_samples=m)
    assert r["S1_slow"] == pytest.approx(a_slow * math.sin(x) / x / OMEGA0, rel=1e-6)
    assert r["S1"] > (a_slow + 0.9 * a_ripple) / OMEGA0   # the raw S1 keeps the ripple


def test_without_filter_s1_slow_is_s1(summarize):
    rng = np.random.default_rng(3)
    t, s = signals(5000, 1e-3)
    s["w"] = OMEGA0 + rng.normal(0.0, 1.0, 5000)
    r = run(summarize, t, s)
    assert r["S1_slow"] == r["S1"] > 0


def test_window_shorter_than_the_filter_gives_nan(summarize):
    t, s = signals(100, 1e-3)   # 100 samples, filter 200
    r = run(summarize, t, s, slow_samples=200.0)
    assert math.isnan(r["S1_slow"]) and math.isnan(r["growth_rate"])
    assert r["S1"] == 0.0


def aligned_envelope(sigma, m=0.0, ripple=0.0, skip=3, dt=1e-3):
    """Omega0 + e^(sigma t) sin(2 pi t) (1 Hz, 1000 samples a period) plus an optional 20 Hz
    ripple, with as many samples that the slow samples fill GROWTH_BLOCKS blocks of two whole
    periods after ``skip`` dropped ones: each block is then the one before scaled by
    e^(2 sigma), for the raw and for the filtered speed alike (a linear time-invariant filter
    maps e^((sigma + i omega) t) to a multiple of itself), so the fitted slope is sigma."""
    fill = 0 if m == 0.0 else math.floor(m) + 1
    n = fill + skip + GROWTH_BLOCKS * 2000
    t, s = signals(n, dt)
    s["w"] = OMEGA0 + np.exp(sigma * t) * np.sin(2 * np.pi * t) \
        + ripple * np.sin(2 * np.pi * 20.0 * t)
    return t, s, fill + skip


@pytest.mark.parametrize("sigma", [0.07, -0.23])
def test_growth_rate_of_an_exponential_envelope(summarize, sigma):
    t, s, first = aligned_envelope(sigma)
    r = run(summarize, t, s)
    assert r["growth_rate"] == pytest.approx(sigma, rel=1e-10)
    assert r["growth_fit_start"] == t[first] and r["growth_fit_end"] == t[-1]
    # through the filter, with a 20 Hz ripple as large as the oscillation
    t, s, first = aligned_envelope(sigma, m=50.0, ripple=1.0)
    r = run(summarize, t, s, slow_samples=50.0)
    assert r["growth_rate"] == pytest.approx(sigma, rel=1e-6)
    assert r["growth_fit_start"] == t[first]


def test_growth_rate_is_nan_without_oscillation(summarize):
    t, s = signals(8000, 1e-3)
    r = run(summarize, t, s)
    assert math.isnan(r["growth_rate"])
    assert r["growth_fit_end"] == t[-1]  # the fit window is still recorded


@pytest.mark.parametrize("m", [0.0, 384.615384615, 0.4])
def test_streaming_equals_numpy_on_slow_metrics(m):
    rng = np.random.default_rng(7)
    n, dt = 100000, 1e-4
    t, s = signals(n, dt)
    s["w"] = OMEGA0 * (1.0 + 0.4 * np.exp(0.3 * t) * np.sin(2 * np.pi * 1.3 * t)) \
        + 0.7 * np.sin(2 * np.pi * 26.0 * t) + rng.normal(0.0, 0.05, n)
    ref = run(summary_from_series, t, s, t_transient=0.31, slow_samples=m)
    got = run(streaming, t, s, t_transient=0.31, slow_samples=m)
    assert ref["growth_rate"] > 0.1
    for name in ("S1_slow", "growth_rate", "growth_fit_start", "growth_fit_end"):
        np.testing.assert_allclose(got[name], ref[name], rtol=1e-12, atol=0, err_msg=name)


def test_slow_bit_speed_is_the_period_mean_of_the_interpolant():
    """An independent evaluation of the definition: integrate the piecewise-linear interpolant
    over the last m dt seconds with numpy.interp on a fine grid."""
    rng = np.random.default_rng(5)
    w = rng.normal(size=60)
    m = 7.35
    y = slow_bit_speed(w, m)
    assert y.size == w.size - 8
    for k in (8, 30, 59):
        u = np.linspace(k - m, k, 200001)
        v = np.interp(u, np.arange(w.size), w)
        mean = np.sum((v[1:] + v[:-1]) / 2) * (u[1] - u[0]) / m
        assert y[k - 8] == pytest.approx(mean, abs=1e-9)
    with pytest.raises(ValueError, match="m = -1.0"):
        slow_bit_speed(w, -1.0)


def test_accumulator_too_short_for_the_ring_is_refused():
    assert acc_length(0.0) == N_ACC and acc_length(500.0) == N_ACC + 502
    acc_reset(np.empty(acc_length(500.0)), 1000, 500.0)
    with pytest.raises(ValueError, match="too short for the slow filter"):
        acc_reset(np.empty(acc_length(499.0)), 1000, 500.0)


def test_growth_fit_needs_the_announced_window_and_s1_slow_a_surface_speed():
    from cpd_sweep.model.metrics import SUMMARY_NAMES
    from cpd_sweep.numerics.accumulate import acc_finalize, acc_update
    t, s, _ = aligned_envelope(0.07)
    for announced, omega0 in ((t.size + 1, OMEGA0), (t.size, 0.0)):
        acc = np.empty(acc_length(0.0))
        acc_reset(acc, announced, 0.0)
        for i in range(t.size):
            acc_update(acc, t[i], 0.0, 0.002, s["w"][i], 0.0, 2e4, 1e3, omega0, 0.1)
        out = np.empty(len(SUMMARY_NAMES))
        acc_finalize(acc, omega0, 0.108, out)
        r = dict(zip(SUMMARY_NAMES, out))
        assert math.isnan(r["growth_rate"]) == (announced != t.size)   # a run cut short
        assert math.isnan(r["S1_slow"]) == (omega0 == 0.0)
