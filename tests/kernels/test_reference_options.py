"""The reference models' options at the bit (docs/model.md, "Options of the reference models"):
the contact switch and the Karnopp stick law, in the kernel, against hand formulas and the
closed form of the textbook stick-slip oscillator (``stick_slip_oscillator.py``)."""
import numpy as np
import pytest
import stick_slip_oscillator as sso
from conftest import trace

from cpd_sweep.config import preset_values
from cpd_sweep.model.params import make_params
from cpd_sweep.model.point import run_point
from cpd_sweep.model.solver import Output, Solver, Status


def paper_from_rest(**overrides):
    """The ``paper`` preset from rest, 2 s at 1e-4 s, every step traced: it sticks, turns
    backwards and bounces (docs/model.md)."""
    p = make_params(dict(preset_values("paper"), initial_state="rest", **overrides))
    r = run_point(p, Solver(dt=1e-4, t_end=2.0), Output(stride=1))
    assert r.status == Status.ok
    return p, r


@pytest.mark.needs_jit  # minutes in pure Python (NUMBA_DISABLE_JIT)
@pytest.mark.parametrize("switch", ["paper", "moving_down"])
def test_contact_switch_in_the_kernel(switch):
    # above the previous blade's path (d < 0) and moving down, the wear flats carry sigma a l
    # by the reference's convention and nothing by the paper's; elsewhere the WOB is the law's
    p, r = paper_from_rest(contact_switch=switch)
    d, v = trace(r, "depth_of_cut"), trace(r, "bit_axial_velocity")
    wob, om = trace(r, "weight_on_bit"), trace(r, "bit_rotary_speed")
    off_moving_down = (d < 0) & (v >= 0)
    assert off_moving_down.sum() > 500  # the bounce is well sampled
    want = p.contact_stress * p.bit_radius * p.wear_flat_length if switch == "moving_down" \
        else 0.0
    np.testing.assert_array_equal(wob[off_moving_down], want)
    on = (d >= 0) & (v >= 0)
    cut = p.intrinsic_specific_energy * p.bit_radius * p.cutter_inclination * p.blade_count
    np.testing.assert_allclose(wob[on], cut * d[on] * (om[on] >= 0)
                               + p.contact_stress * p.bit_radius * p.wear_flat_length,
                               rtol=1e-12)


@pytest.mark.needs_jit  # minutes in pure Python (NUMBA_DISABLE_JIT)
def test_karnopp_reproduces_the_stick_slip_oscillator():
    t, om, sticks, _ = sso.cycles(1e-4)
    # from rest on the unwound spring: held until the spring torque reaches T_s, then out of
    # the band after BAND J / (T_s - T_d) more (to within two steps)
    in_band = sso.BAND * sso.J / ((sso.RATIO - 1) * sso.TD)
    first_stick = sso.RATIO * sso.TD / (sso.K * sso.OMEGA0)
    assert sticks[0][1] == pytest.approx(first_stick + in_band, abs=2e-4)
    t_stick, t_slip, peak = sso.closed_form()
    got = sso.measured(1e-4)
    assert got[0] == pytest.approx(t_stick, rel=1e-3)
    assert got[1] == pytest.approx(t_slip, rel=1e-3)
    assert got[2] == pytest.approx(peak, rel=3e-4)
    assert len(sticks) >= 6  # a limit cycle: every later cycle the same
    later = np.diff([s for s, _ in sticks[1:]])
    np.testing.assert_allclose(later, t_stick + t_slip, rtol=1e-3)
    # held: the speed is brought to zero within 30 steps of entering the band and stays there
    for start, end in sticks[1:]:
        held = (t > start + 30e-4) & (t < end - in_band)
        assert held.sum() > 4000
        assert np.abs(om[held]).max() < 1e-12
    assert om.min() >= -1e-12  # never turns backwards


def sign_changes_while_slow(r, threshold):
    om = trace(r, "bit_rotary_speed")
    slow = (np.abs(om[1:]) < threshold) & (np.abs(om[:-1]) < threshold)
    return int(np.sum((np.sign(om[1:]) != np.sign(om[:-1])) & slow))


@pytest.mark.needs_jit  # minutes in pure Python (NUMBA_DISABLE_JIT)
def test_stuck_bit_no_longer_chatters():
    p, chatters = paper_from_rest()
    _, karnopp = paper_from_rest(static_friction="karnopp")
    # the paper's law: sgn(0) = 0, so a stuck bit's speed flips sign many times about zero
    assert sign_changes_while_slow(chatters, p.stick_threshold) > 30
    om = trace(karnopp, "bit_rotary_speed")
    assert sign_changes_while_slow(karnopp, p.stick_threshold) <= 2
    held = np.abs(om) < 1e-9
    assert held.mean() > 0.05  # it does stick, at rest
    # held on bottom, the WOB is the law's at zero speed: H(0) = 1, the cutting force on
    d = trace(karnopp, "depth_of_cut")[held]
    assert d.min() > 0
    cut = p.intrinsic_specific_energy * p.bit_radius * p.cutter_inclination * p.blade_count
    np.testing.assert_allclose(trace(karnopp, "weight_on_bit")[held],
                               cut * d + p.contact_stress * p.bit_radius * p.wear_flat_length,
                               rtol=1e-12)


def test_bad_option_values_are_refused():
    with pytest.raises(ValueError, match="static_friction_ratio = 0.5: out of range"):
        make_params({"static_friction_ratio": 0.5})
    with pytest.raises(ValueError, match="contact_switch = 'always': must be one of 'paper', "
                                         "'moving_down'"):
        make_params({"contact_switch": "always"})
    with pytest.raises(ValueError, match="static_friction_speed = 0.0: out of range"):
        make_params({"static_friction_speed": 0.0})


def test_karnopp_breakaway_range_is_the_cutting_plus_static_friction_torque():
    # hand formulas: T_c = 1/2 eps a^2 N d, T_f = 1/2 mu gamma a^2 sigma l; the bit is held
    # for -ratio T_f <= T <= T_c + ratio T_f, breaks forward above, backward below
    from cpd_sweep.physics.bit_rock import contact_factor, karnopp_direction
    eps, sigma, a, n, wear, mu, gamma, ratio, d = 100e6, 80e6, 0.1, 4.0, 2e-3, 0.6, 1.0, 1.3, 5e-4
    t_c = 0.5 * eps * a * a * n * d
    t_s = ratio * 0.5 * mu * gamma * a * a * sigma * wear
    for t_app, expected in ((t_c + t_s * 0.999, 0.0), (t_c + t_s * 1.001, 1.0),
                            (-t_s * 0.999, 0.0), (-t_s * 1.001, -1.0), (0.0, 0.0)):
        assert karnopp_direction(t_app, d, 1.0, eps, sigma, a, n, wear, mu, gamma,
                                 ratio) == expected, t_app
    # off bottom (d < 0) by the paper's switch the wear flats carry nothing: no static range
    off = contact_factor(n * -1e-4, 1e-3, 0)
    assert karnopp_direction(1e-9, -1e-4, off, eps, sigma, a, n, wear, mu, gamma,
                             ratio) == 1.0


def test_first_stick_from_rest_lasts_the_closed_form_time():
    # the textbook oscillator from rest on an unwound spring (stick_slip_oscillator.py): held
    # exactly still until the spring torque k Omega0 t reaches T_s, at T_s / (k Omega0) =
    # 0.75 s; a cheap run (1 s, one node), so NUMBA_DISABLE_JIT coverage reaches the held bit
    dt = 1e-3
    r = run_point(sso.params(), Solver(dt=dt, t_end=1.0), Output(stride=1))
    t, om = trace(r, "time"), trace(r, "bit_rotary_speed")
    t_break = sso.RATIO * sso.TD / (sso.K * sso.OMEGA0)
    assert np.all(np.abs(om[t < t_break - dt]) < 1e-12)
    assert np.all(om[t > t_break + 2 * dt] > sso.BAND)
