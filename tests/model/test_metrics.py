"""Metrics: known answers for both implementations, and streaming == numpy reference."""
import math

import numpy as np
import pytest

from cpd_sweep.model.metrics import (
    SUMMARY_NAMES,
    SUMMARY_VARS,
    spectral_stick_slip_frequency,
    summary_from_series,
)
from cpd_sweep.numerics.accumulate import acc_finalize, acc_length, acc_reset, acc_update

OMEGA0 = 4.0 * math.pi   # 120 rpm, rad/s
RADIUS = 0.108           # m
G0 = 9.80665             # m/s2, written out here so a wrong constant in the code is caught


def streaming(t, a, v, w, x, wob, tob, *, rotary_speed_ref, bit_radius, t_transient,
              stick_threshold=0.1, slow_samples=0.0):
    """Feed the window samples one by one through the numba accumulators, as the kernel does."""
    acc = np.empty(acc_length(slow_samples))
    cols = [np.asarray(c, dtype=float) for c in (t, a, v, w, x, wob, tob)]
    window = np.flatnonzero(cols[0] >= t_transient)
    acc_reset(acc, window.size, slow_samples)
    for i in window:
        acc_update(acc, *(float(c[i]) for c in cols), rotary_speed_ref, stick_threshold)
    out = np.empty(len(SUMMARY_NAMES))
    acc_finalize(acc, rotary_speed_ref, bit_radius, out)
    return dict(zip(SUMMARY_NAMES, out.tolist()))


@pytest.fixture(params=["numpy", "streaming"])
def summarize(request):
    return summary_from_series if request.param == "numpy" else streaming


def signals(n, dt, **given):
    """A quiet steady drilling state; keyword arguments override single series."""
    t = np.arange(n) * dt
    base = dict(a=np.zeros(n), v=np.full(n, 0.002), w=np.full(n, OMEGA0), x=0.002 * t,
                wob=np.full(n, 2.0e4), tob=np.full(n, 1.0e3))
    base.update(given)
    return t, base


def run(summarize, t, s, t_transient=0.0, **kw):
    return summarize(t, s["a"], s["v"], s["w"], s["x"], s["wob"], s["tob"],
                     rotary_speed_ref=OMEGA0, bit_radius=RADIUS, t_transient=t_transient, **kw)


def test_declarations_are_consistent():
    assert SUMMARY_NAMES == tuple(v.name for v in SUMMARY_VARS)
    assert len(set(SUMMARY_NAMES)) == len(SUMMARY_NAMES)
    assert all(v.units is not None and v.long_name for v in SUMMARY_VARS)
    t, s = signals(10, 1e-3)
    assert set(run(streaming, t, s)) == set(SUMMARY_NAMES)


def test_sine_acceleration_gives_analytic_rms(summarize):
    amp, f, dt = 3.0 * G0, 20.0, 1e-3                 # 50 samples per period, 40 periods
    t, s = signals(2000, dt)
    s["a"] = amp * np.sin(2 * np.pi * f * t)
    assert run(summarize, t, s)["Sa"] == pytest.approx(3.0 / math.sqrt(2.0), rel=1e-12)


def test_share_of_negative_speed_gives_s2(summarize):
    i = np.arange(4000)
    # per 20 samples: 3 backward at -0.5 rad/s, 2 at exactly 0 (stuck, not backward), 15 slip
    w = np.select([i % 20 < 3, i % 20 < 5], [-0.5, 0.0], 2 * OMEGA0)
    t, s = signals(4000, 1e-3, w=w)
    r = run(summarize, t, s)
    assert r["S2"] == pytest.approx(15.0, rel=1e-14)
    assert r["stick_fraction"] == pytest.approx(0.1, rel=1e-14)  # |-0.5| is not below 0.1


def test_samples_exactly_at_the_stick_threshold_are_not_stuck(summarize):
    # docs/metrics.md: stuck means |omega| < stick_threshold, strictly
    th = 0.1
    below = np.nextafter(th, 0.0)
    w = np.tile([th, -th, below, -below, 0.0, 2 * OMEGA0, 2 * OMEGA0, 2 * OMEGA0], 500)
    t, s = signals(w.size, 1e-3, w=w)
    r = run(summarize, t, s, stick_threshold=th)
    assert r["stick_fraction"] == 3 / 8        # below, -below and 0; not +-th
    assert r["S2"] == pytest.approx(100 * 2 / 8, rel=1e-14)  # -th and -below turn backwards


def square_stick_slip(n_periods=5, period_samples=8000, stick_samples=3000, dt=1e-3):
    """Stick at 0.02 rad/s for 3 s, slip at 2 Omega0 for 5 s: period 8 s."""
    i = np.arange(n_periods * period_samples)
    w = np.where(i % period_samples < stick_samples, 0.02, 2.0 * OMEGA0)
    return signals(i.size, dt, w=w)


def test_square_wave_stick_slip_fraction_and_frequency(summarize):
    t, s = square_stick_slip()
    r = run(summarize, t, s)
    assert r["stick_fraction"] == pytest.approx(3.0 / 8.0, rel=1e-14)
    assert r["stick_slip_frequency"] == pytest.approx(1.0 / 8.0, rel=1e-9)
    assert r["S1"] == pytest.approx((2.0 * OMEGA0 - 0.02) / (2.0 * OMEGA0), rel=1e-14)
    assert r["S2"] == 0.0
    assert r["bit_speed_max_rpm"] == pytest.approx(240.0, rel=1e-12)


def test_ripple_inside_hysteresis_band_is_not_stick_slip(summarize):
    # +-6 % ripple at 20 Hz (the CPD case) crosses Omega0 every cycle but never dips to
    # half the surface speed, so no stick-slip cycle is counted.
    t, s = signals(20000, 1e-3)
    s["w"] = OMEGA0 * (1.0 + 0.06 * np.sin(2 * np.pi * 20.0 * t))
    assert math.isnan(run(summarize, t, s)["stick_slip_frequency"])


def test_constant_signals(summarize):
    t, s = signals(5000, 1e-3)
    r = run(summarize, t, s)
    assert r["S1"] == 0.0 and r["S2"] == 0.0 and r["Sa"] == 0.0
    assert math.isnan(r["stick_slip_frequency"])
    assert r["bit_speed_mean_rpm"] == pytest.approx(120.0, rel=1e-14)
    assert r["wob_rms_fluctuation"] == pytest.approx(0.0, abs=1e-9)
    assert math.isnan(spectral_stick_slip_frequency(t, s["w"]))


def test_known_slope_gives_rop_and_penetration(summarize):
    v0, dt = 0.00222, 1e-3                                    # 8 m/h
    t, s = signals(30000, dt)                                  # 0 ... 29.999 s
    s["v"] = v0 + 0.01 * np.cos(2 * np.pi * 2.0 * t)          # 40 whole periods in the window
    s["x"] = 0.3 + v0 * t
    r = run(summarize, t, s, t_transient=10.0)
    assert r["rop"] == pytest.approx(v0, rel=1e-9)            # the cosine averages out
    assert r["rop_m_per_h"] == pytest.approx(v0 * 3600.0, rel=1e-9)
    assert r["penetration"] == pytest.approx(v0 * 19.999, rel=1e-9)  # x(29.999 s) - x(10 s)


def test_bounce_fraction_and_load_statistics(summarize):
    i = np.arange(5000)
    t, s = signals(5000, 1e-3, wob=np.where(i % 10 < 2, 0.0, 1.0e4))
    r = run(summarize, t, s)
    assert r["bounce_fraction"] == pytest.approx(0.2, rel=1e-14)   # WOB == 0 is off bottom
    assert r["wob_mean"] == pytest.approx(8.0e3, rel=1e-13)
    assert r["wob_rms_fluctuation"] == pytest.approx(1.0e4 * math.sqrt(0.2 * 0.8), rel=1e-12)


def test_mse_against_hand_calculation(summarize):
    # WOB 20 kN; TOB = 1000 + 200 sin, omega = Omega0 + 2 sin in phase, over 10 whole periods:
    # mean(TOB*omega) = 1000*Omega0 + 200*2/2; ROP = 0.002 m/s; A = pi*0.108**2 = 0.0366435 m2.
    t, s = signals(10000, 1e-3)
    ph = np.sin(2 * np.pi * 1.0 * t)
    s["tob"], s["w"] = 1000.0 + 200.0 * ph, OMEGA0 + 2.0 * ph
    area = math.pi * 0.108 ** 2
    expected = 2.0e4 / area + (1000.0 * OMEGA0 + 200.0) / (area * 0.002)
    assert run(summarize, t, s)["mse"] == pytest.approx(expected, rel=1e-10)
    assert expected == pytest.approx(1.7474e8, rel=1e-4)      # 0.546 + 171.47 + 2.73 MPa


def test_mse_is_nan_without_penetration(summarize):
    t, s = signals(100, 1e-3, v=np.zeros(100))
    assert math.isnan(run(summarize, t, s)["mse"])


def test_samples_before_transient_are_ignored(summarize):
    rng = np.random.default_rng(1)
    t, s = signals(4000, 1e-3)
    s["w"] = OMEGA0 * (1.0 + np.sin(2 * np.pi * 2.0 * t)) + rng.normal(0, 1, 4000)
    garbage = {k: v.copy() for k, v in s.items()}
    for v in garbage.values():
        v[:1500] = 1e6                                         # t < 1.5 s
    r = run(summarize, t, garbage, t_transient=1.5)
    ref = run(summarize, t[1500:], {k: v[1500:] for k, v in s.items()}, t_transient=-np.inf)
    assert np.isfinite(ref["stick_slip_frequency"])
    np.testing.assert_equal(r, ref)


def test_empty_window_is_all_nan(summarize):
    t, s = signals(100, 1e-3)
    assert all(math.isnan(v) for v in run(summarize, t, s, t_transient=1.0).values())


@pytest.mark.parametrize("seed, t_transient, quiet", [(0, 0.0, False), (1, 7.3005, False),
                                                      (2, 12.0, True)])
def test_streaming_equals_numpy(seed, t_transient, quiet):
    rng = np.random.default_rng(seed)
    n, dt = 30000, 1e-3
    t = np.arange(n) * dt
    w = OMEGA0 * (1.0 + 1.2 * np.sin(2 * np.pi * 0.2 * t)) + rng.normal(0, 0.3, n)
    v = 0.002 + 0.01 * rng.standard_normal(n)
    # quiet: loads with a large mean and a tiny fluctuation (24 kN +- 0.5 N), which a
    # naive E[x**2] - E[x]**2 in the accumulator would cancel away.
    wob_sd, tob_sd = (0.5, 0.01) if quiet else (3e3, 300.0)
    s = dict(a=5.0 * rng.standard_normal(n), v=v, w=w, x=0.5 + np.cumsum(v) * dt,
             wob=2.4e4 + wob_sd * rng.standard_normal(n),
             tob=1200.0 + tob_sd * rng.standard_normal(n))
    if not quiet:
        s["wob"][rng.random(n) < 0.05] = 0.0                   # bit bounce
    ref = run(summary_from_series, t, s, t_transient=t_transient, stick_threshold=0.5)
    got = run(streaming, t, s, t_transient=t_transient, stick_threshold=0.5)
    assert ref["S2"] > 0 and ref["stick_fraction"] > 0
    assert (ref["bounce_fraction"] > 0) != quiet
    assert 0.15 < ref["stick_slip_frequency"] < 0.25
    for name in SUMMARY_NAMES:
        # a fitted slope near 0 (noise): 1e-12 of log(RMS) over the fitted span is the scale
        atol = 1e-12 / (ref["growth_fit_end"] - ref["growth_fit_start"]) \
            if name == "growth_rate" else 0.0
        np.testing.assert_allclose(got[name], ref[name], rtol=1e-12, atol=atol, err_msg=name)


def test_spectral_frequency_of_stick_slip_below_cutoff():
    t, s = signals(60000, 1e-3)
    w = OMEGA0 * (1.0 + 0.8 * np.sin(2 * np.pi * 0.13 * t)) + 1.5 * np.sin(2 * np.pi * 20.0 * t)
    assert spectral_stick_slip_frequency(t, w) == pytest.approx(0.13, rel=0.01)
    t, s = square_stick_slip()
    assert spectral_stick_slip_frequency(t, s["w"]) == pytest.approx(0.125, rel=0.02)


def test_spectral_frequency_is_nan_for_impact_ripple_only():
    t, s = signals(30000, 1e-3)
    w = OMEGA0 + 0.7 * np.sin(2 * np.pi * 20.0 * t)            # all content above the cut-off
    assert math.isnan(spectral_stick_slip_frequency(t, w))
    assert math.isnan(spectral_stick_slip_frequency(t, OMEGA0 + 0.1 * t))   # a trend only
