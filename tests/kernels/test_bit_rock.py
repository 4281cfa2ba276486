"""The non-smooth Detournay-Defourny law (Eq. 11-12): every switch against the hand formula."""
import pytest

from cpd_sweep.physics.bit_rock import bit_rock_force, heaviside, ramp, sign

EPS, SIGMA, A, N, ZETA, L, MU, GAMMA = 120e6, 100e6, 0.108, 5.0, 0.6, 1.2e-3, 0.6, 1.0
WC = EPS * A * ZETA  # cutting force per unit of N d [N/m]
TC = 0.5 * EPS * A ** 2  # cutting torque per unit of N d [N]
WF = SIGMA * A * L  # friction (contact) force [N]
TF = 0.5 * MU * GAMMA * A ** 2 * SIGMA * L  # friction torque [N m]


def law(d, v, w):
    return bit_rock_force(d, v, w, EPS, SIGMA, A, N, ZETA, L, MU, GAMMA)


def test_switch_functions():
    assert (ramp(-1e-9), ramp(0.0), ramp(2.5)) == (0.0, 0.0, 2.5)
    assert (heaviside(-1e-300), heaviside(0.0), heaviside(3.0)) == (0.0, 1.0, 1.0)
    assert (sign(-2.0), sign(0.0), sign(1e-300)) == (-1.0, 0.0, 1.0)


def test_cutting_forward_downward():
    d = 2e-4
    assert law(d, 1e-3, 10.0) == pytest.approx((WC * N * d + WF, TC * N * d + TF), rel=1e-14)


def test_off_bottom_gives_no_force():
    assert law(-1e-6, 1e-3, 10.0) == (0.0, 0.0)
    assert law(-1e-6, -1e-3, -10.0) == (0.0, 0.0)


def test_backward_rotation_stops_cutting_and_reverses_friction_torque():
    d = 2e-4
    assert law(d, 1e-3, -0.5) == pytest.approx((WF, -TF), rel=1e-14)


def test_upward_motion_lifts_the_wear_flats():
    d = 2e-4
    assert law(d, -1e-3, 10.0) == pytest.approx((WC * N * d, TC * N * d), rel=1e-14)


def test_zero_speed_has_no_friction_torque():
    # sgn(0) = 0: no static friction; H(0) = 1: the cutting term is on at zero speed
    d = 2e-4
    assert law(d, 1e-3, 0.0) == pytest.approx((WC * N * d + WF, TC * N * d), rel=1e-14)


def test_zero_depth_keeps_contact():
    # H(0) = 1: touching the bottom with zero depth of cut still loads the wear flats
    assert law(0.0, 0.0, 1.0) == pytest.approx((WF, TF), rel=1e-14)


def reference_law(d, v, w):
    """contact_switch = "moving_down" (the reference code's convention), by hand: the wear
    flats load whenever the bit moves down, H(v_b), whatever the depth of cut; cutting as in
    the paper."""
    cut = max(N * d, 0.0) * (1.0 if w >= 0 else 0.0)
    contact = 1.0 if v >= 0 else 0.0
    sgn = (w > 0) - (w < 0)
    return WC * cut + WF * contact, TC * cut + TF * contact * sgn


@pytest.mark.parametrize("d, v, w", [(2e-4, 1e-3, 10.0), (-1e-6, 1e-3, 10.0),
                                     (-1e-6, -1e-3, -10.0), (-3e-3, 0.0, -0.5),
                                     (2e-4, -1e-3, 10.0), (2e-4, 1e-3, 0.0), (0.0, 0.0, 1.0)])
def test_moving_down_contact_switch(d, v, w):
    got = bit_rock_force(d, v, w, EPS, SIGMA, A, N, ZETA, L, MU, GAMMA, 1)
    assert got == pytest.approx(reference_law(d, v, w), rel=1e-14, abs=0.0)
    if d >= 0:  # on bottom both switches agree
        assert got == pytest.approx(law(d, v, w), rel=1e-14, abs=0.0)


def test_moving_down_loads_the_wear_flats_off_bottom():
    # the one difference from the paper: a bit above the previous blade's path (d < 0) that
    # moves down carries the full wear-flat force and friction torque
    assert law(-1e-6, 1e-3, 10.0) == (0.0, 0.0)
    assert bit_rock_force(-1e-6, 1e-3, 10.0, EPS, SIGMA, A, N, ZETA, L, MU, GAMMA, 1) == \
        pytest.approx((WF, TF), rel=1e-14)
    assert bit_rock_force(-1e-6, -1e-9, 10.0, EPS, SIGMA, A, N, ZETA, L, MU, GAMMA, 1) == \
        (0.0, 0.0)
