"""The light bit (issue 13, item 3; docs/model.md, "Set-valued axial contact" and "Numerical
chatter of the bit's axial speed"): the set-valued wear-flat contact against hand formulas
and the closed form of a mass pushed against a one-sided contact, and the chatter diagnostic
on the 14 kg bit node of ``light_bit_chatter.py``.

The one-sided contact: a bit of mass m (one node, rotation imposed, cutting made negligible
with eps = 1e-6 Pa), resting on the wear flats from ``initial_state = "rest"`` (the soft top
spring, 1e-3 N/m, holds the static push ``W_f = sigma a l`` constant to 1e-7 over the run),
and the axial impact ``-Fa sin(w t)``: the push is ``F(t) = W_f - Fa sin(w t)`` and the wear
flats can carry any force in ``[0, W_f]``. Exactly:

- while ``0 <= F <= W_f`` the bit is held, its WOB is ``F``;
- ``Fa < W_f``: held for ``t < T/2``, then it slides down with ``m v = (Fa / w)(1 + cos w t)``,
  ``m (u - u0) = (Fa / w)(t - T/2 + sin(w t) / w)``, until ``v`` is zero again at ``3 T/2``;
- ``Fa > W_f``: held until ``F = 0`` at ``t_a = asin(W_f / Fa) / w``, then it lifts off in free
  flight, ``m v = W_f (t - t_a) + (Fa / w)(cos w t - cos w t_a)``.
"""
import math

import numpy as np
import pytest
from conftest import trace
from light_bit_chatter import reference_case

from cpd_sweep.config import merged_params
from cpd_sweep.model.chain import build_chain
from cpd_sweep.model.chatter import highest_axial_frequency
from cpd_sweep.model.metrics import SUMMARY_NAMES
from cpd_sweep.model.params import make_params
from cpd_sweep.model.point import run_point
from cpd_sweep.model.solver import Output, Solver, Status
from cpd_sweep.physics.bit_rock import set_valued_contact

M, A, L, W_F, FREQ = 100.0, 0.1, 1e-3, 1500.0, 5.0  # kg, m, m, N (sigma a l), Hz
OMEGA, T = 2 * math.pi * FREQ, 1.0 / FREQ
DT = 1e-4


def one_sided_params(fa, contact="set_valued"):
    return make_params(dict(
        lumped={"node_mass": [M], "node_inertia": [1.0], "element_axial_stiffness": [],
                "element_torsional_stiffness": []},
        torsional_motion="imposed", rotary_speed=2.0, feed_velocity=1e-3, bit_radius=A,
        wear_flat_length=L, contact_stress=W_F / (A * L), intrinsic_specific_energy=1e-6,
        gravity=0.0, top_axial_stiffness=1e-3, top_axial_damping=0.0,
        axial_impact_amplitude=fa, axial_impact_phase=math.pi, impact_frequency=FREQ,
        initial_state="rest", axial_contact=contact))


def one_sided(fa, contact="set_valued", t_end=0.3):
    r = run_point(one_sided_params(fa, contact), Solver(dt=DT, t_end=t_end), Output(stride=1))
    assert r.status == Status.ok
    return r


def test_set_valued_contact_is_the_force_balance_clamped_to_the_contact_range():
    # hand formula: the fraction of sigma a l that holds the bit, (F - W_c + m v / dt) /
    # (sigma a l), clamped to [0, c_max]; c_max = H(N d) by the paper's switch, 1 moving down
    eps, sigma, a, zeta, wear, nd, m_dt = 50e6, 40e6, 0.1, 0.6, 2e-3, 4e-4, 2e5
    full, w_c = sigma * a * wear, eps * a * zeta * nd
    for f_app, v, want in ((w_c + 0.3 * full, 0.0, 0.3), (w_c + 0.3 * full, 0.1 * full / m_dt, 0.4),
                           (w_c + 1.01 * full, 0.0, 1.0), (w_c - 1.0, 0.0, 0.0),
                           (w_c + 0.5 * full, -1.0, 0.0), (w_c, 1.0, 1.0)):
        got = set_valued_contact(f_app, nd, v, 1.0, m_dt, eps, sigma, a, zeta, wear, 0)
        assert got == pytest.approx(want, rel=1e-12, abs=1e-15), (f_app, v)
    # a bit turning backwards cuts nothing: the whole push goes to the wear flats
    assert set_valued_contact(0.3 * full, nd, 0.0, -1.0, m_dt, eps, sigma, a, zeta, wear, 0) \
        == pytest.approx(0.3, rel=1e-12)
    # off bottom (N d < 0) the paper's switch leaves no contact; the reference's keeps it
    assert set_valued_contact(0.3 * full, -nd, 0.0, 1.0, m_dt, eps, sigma, a, zeta, wear, 0) == 0.0
    assert set_valued_contact(2 * full, -nd, 0.0, 1.0, m_dt, eps, sigma, a, zeta, wear, 1) == 1.0


def test_held_then_sliding_down_as_the_closed_form():
    fa = 600.0  # < W_f: held for t < T/2, slides down over T/2 < t < 3T/2
    r = one_sided(fa)
    t, u, v = trace(r, "time"), trace(r, "bit_axial_displacement"), trace(r, "bit_axial_velocity")
    wob = trace(r, "weight_on_bit")
    u0 = u[0]
    held = (t > 10 * DT) & (t < T / 2 - DT)
    np.testing.assert_allclose(wob[held], W_F - fa * np.sin(OMEGA * t[held]), rtol=1e-9)
    assert np.max(np.abs(u[t < T / 2] - u0)) < 1e-9  # no creep (u0 = -1.5e6 m: 2e-10 ulp)
    assert np.max(np.abs(v[held])) < 1e-12
    slide = (t > T / 2 + DT) & (t < 1.4 * T)
    np.testing.assert_allclose(v[slide], fa / (M * OMEGA) * (1 + np.cos(OMEGA * t[slide])),
                               rtol=1e-4, atol=1e-6)
    du = fa / (M * OMEGA) * (t[slide] - T / 2 + np.sin(OMEGA * t[slide]) / OMEGA)
    np.testing.assert_allclose(u[slide] - u0, du, rtol=1e-3, atol=1e-7)
    assert r.summary[SUMMARY_NAMES.index("bit_axial_reversal_rate")] == 0.0
    assert r.warnings == ()


def test_a_restart_from_the_held_bit_is_the_long_run_bit_for_bit():
    # the contact has no state of its own: continued from its state at 0.05 s (held), the run
    # into the slide is the one long run, ==
    p = one_sided_params(600.0)
    whole = run_point(p, Solver(dt=DT, t_end=0.25), Output(stride=10))
    half = run_point(p, Solver(dt=DT, t_end=0.05), Output(stride=10))
    rest = run_point(p.replace(initial_state="file"), Solver(dt=DT, t_end=0.25),
                     Output(stride=10), half.final_state)
    np.testing.assert_array_equal(rest.final_state.y, whole.final_state.y)
    np.testing.assert_array_equal(rest.traces[:, -1], whole.traces[:, -1])
    assert whole.final_state.y[1] > 0.1 and abs(half.final_state.y[1]) < 1e-12  # y[1]: v_b


def test_held_then_lifting_off_as_the_closed_form():
    fa = 3000.0  # > W_f: held until F = 0 at t_a, then free flight upwards
    r = one_sided(fa, t_end=0.1)
    t, u, v = trace(r, "time"), trace(r, "bit_axial_displacement"), trace(r, "bit_axial_velocity")
    wob = trace(r, "weight_on_bit")
    t_a = math.asin(W_F / fa) / OMEGA
    held = (t > 10 * DT) & (t < t_a - DT)
    np.testing.assert_allclose(wob[held], W_F - fa * np.sin(OMEGA * t[held]), rtol=1e-9,
                               atol=1e-6)
    fly = (t > t_a + DT) & (t < 0.09)
    assert np.all(wob[fly] < 1e-9)  # off the wear flats (the cutting's 2e-10 N is left)
    s = t[fly] - t_a
    want = (W_F * s + fa / OMEGA * (np.cos(OMEGA * t[fly]) - math.cos(OMEGA * t_a))) / M
    assert want.min() < -0.5  # a real lift-off, m/s
    np.testing.assert_allclose(v[fly], want, rtol=1e-3, atol=2e-4)


def test_the_paper_switch_chatters_on_the_held_bit():
    # the same held phase by H(v_b): the wear flats switch on and off every few steps and the
    # WOB is not the force balance; the reversals are counted and flagged
    r = one_sided(600.0, contact="paper")
    t, wob = trace(r, "time"), trace(r, "weight_on_bit")
    held = (t > 10 * DT) & (t < T / 2 - DT)
    assert np.max(np.abs(wob[held] - (W_F - 600.0 * np.sin(OMEGA * t[held])))) > 0.1 * W_F
    assert r.summary[SUMMARY_NAMES.index("bit_axial_reversal_rate")] > 100.0
    assert r.warnings and r.warnings[0].startswith("numerical chatter")


def test_highest_axial_frequency_of_a_two_mass_chain():
    # two masses on one spring, a top spring on the first and the cutting stiffness on the
    # second: the larger root of det(K - w^2 M) = 0, by hand
    m1, m2, k, k0, eps, a, zeta, n = 50.0, 20.0, 4e6, 1e5, 1e6, 0.1, 0.5, 4
    kc = eps * a * zeta * n
    p = make_params(dict(lumped={"node_mass": [m1, m2], "node_inertia": [1.0, 1.0],
                                 "element_axial_stiffness": [k],
                                 "element_torsional_stiffness": [1e3]},
                         top_axial_stiffness=k0, intrinsic_specific_energy=eps, bit_radius=a,
                         cutter_inclination=zeta, blade_count=n))
    tr, det = (k0 + k) / m1 + (k + kc) / m2, ((k0 + k) * (k + kc) - k * k) / (m1 * m2)
    want = math.sqrt((tr + math.sqrt(tr * tr - 4 * det)) / 2) / (2 * math.pi)
    assert highest_axial_frequency(p, build_chain(p)) == pytest.approx(want, rel=1e-12)


@pytest.mark.needs_jit  # minutes in pure Python (NUMBA_DISABLE_JIT)
def test_light_bit_without_the_set_valued_contact_is_flagged():
    # the 14 kg bit node at dt = 1e-5 s: its axial speed reverses tens of thousands of times a
    # second, far above 2 f_max; with the set-valued contact it does not reverse at all
    rates = {}
    for contact in ("paper", "set_valued"):
        p = reference_case(0.02, axial_contact=contact)
        r = run_point(p, Solver(dt=1e-5, t_end=3.0, t_transient=2.0), Output(stride=0))
        rates[contact] = r.summary[SUMMARY_NAMES.index("bit_axial_reversal_rate")], r.warnings
    f_max = highest_axial_frequency(p, build_chain(p))
    assert rates["paper"][0] > 10 * 2 * f_max
    assert len(rates["paper"][1]) == 1 and rates["paper"][1][0].startswith("numerical chatter")
    assert rates["set_valued"] == (0.0, ())


@pytest.mark.needs_jit
def test_the_paper_case_is_not_flagged():
    # the default paper case (preset "paper", steady start, the default step) drills
    # without an axial reversal; with CPD on (5 kN, 1 kN m at 20 Hz) it reverses rarely
    for over in ({}, {"axial_impact_amplitude": 5e3, "torsional_impact_amplitude": 1e3}):
        p = merged_params("paper", over)
        r = run_point(p, Solver(t_end=6.0, t_transient=1.0), Output(stride=0))
        rate = r.summary[SUMMARY_NAMES.index("bit_axial_reversal_rate")]
        assert rate < 2 * highest_axial_frequency(p, build_chain(p)), over
        assert r.warnings == (), over


def test_the_run_dataset_carries_the_flag_and_the_warning():
    from cpd_sweep.run import simulate  # noqa: PLC0415 (the only test here that needs it)
    for contact, flag in (("paper", 1), ("set_valued", 0)):
        ds = simulate(one_sided_params(600.0, contact), Solver(dt=DT, t_end=0.3),
                      Output(stride=100))
        assert int(ds["numerical_chatter"]) == flag and int(ds["status"]) == 0
        assert ds.attrs["warnings"].startswith("numerical chatter") == bool(flag)
