"""The massless bit (``bit_model = "massless"``, issue 13 item 3; docs/model.md, "A massless
bit"): the branch solve against the balance it must satisfy, the refused configurations, the
RK4 limit of the reduced system against its characteristic polynomial, steady drilling
against the closed form, and the limit of a light massive bit as its mass and inertia go to
zero (the difference shrinking in proportion to the mass) in a decaying oscillation and in
stick-slip.
"""
import math

import numpy as np
import pytest
from conftest import pipe_section_integrals, steady_law, trace

from cpd_sweep.config import merged_params
from cpd_sweep.model.chain import build_chain, buoyancy_factor
from cpd_sweep.model.chatter import highest_axial_frequency
from cpd_sweep.model.massless import reduced_eigenvalues
from cpd_sweep.model.params import make_params
from cpd_sweep.model.point import chain_table, run_point, run_record
from cpd_sweep.model.solver import Output, Solver, Status
from cpd_sweep.model.stability import channel_eigenvalues, stability_limit
from cpd_sweep.physics.layout import (
    ROW_C_AXIAL,
    ROW_C_TORSION,
    ROW_DRAG_AXIAL,
    ROW_DRAG_TORSION,
    ROW_K_AXIAL,
    ROW_K_TORSION,
)
from cpd_sweep.physics.massless import massless_bit

LAWS = dict(axial_contact="set_valued", static_friction="karnopp")
MASSLESS = dict(LAWS, bit_model="massless")
BIT_MASS, BIT_INERTIA = 2000.0, 36.0  # the paper preset's bit


def paper(**kw):
    return merged_params("paper", dict(LAWS, **kw))


def run(p, t_end, dt=1e-4, stride=10):
    r = run_point(p, Solver(dt=dt, t_end=t_end), Output(stride=stride))
    assert r.status == Status.ok
    return r


def three_node(**kw):
    """A three-node string with a massless bit: params, run record, chain rows."""
    p = make_params(dict(MASSLESS, sections=[{"length": 50.0, "outer_diameter": 0.1651,
                                                "inner_diameter": 0.0714}],
                         bit_axial_drag=300.0, bit_torsional_drag=2.0, **kw))
    tab = chain_table(p, build_chain(p))
    rows = tuple(tab[r] for r in (ROW_K_AXIAL, ROW_C_AXIAL, ROW_K_TORSION, ROW_C_TORSION,
                                  ROW_DRAG_AXIAL, ROW_DRAG_TORSION))
    return p, run_record(p, 1e-4, Solver(), Output())[0], rows


def random_states(rng, count):
    for _ in range(count):
        u, v, th, om = (rng.normal(size=3) * s for s in (4e-4, 0.05, 0.05, 5.0))
        yield u, v, th, om, rng.uniform(-2e-4, 1e-3), rng.normal() * 2e4, rng.normal() * 2e3


def residuals(rows, u, v, th, om, fa, ft, v_b, om_b, wob, tob):
    """What is left of the bit's axial [N] and torsional [N m] balances."""
    ka, ca, kt, ct, da, dtor = rows
    return (ka[1] * (u[1] - u[2]) + ca[1] * (v[1] - v_b) + fa - da[2] * v_b - wob,
            kt[1] * (th[1] - th[2]) + ct[1] * (om[1] - om_b) + ft - dtor[2] * om_b - tob)


def test_the_branch_solve_balances_the_bit_inside_the_set_valued_law():
    # random states of a three-node string: the speeds returned must make the massless
    # bit's balances hold exactly, with the rock's loads inside the law's set at those speeds
    p, rec, rows = three_node()
    a, n_bl = p.bit_radius, p.blade_count
    w_max = p.contact_stress * a * p.wear_flat_length
    k_f = 0.5 * p.friction_coefficient * p.bit_geometry_factor * a
    seen = set()
    for u, v, th, om, doc, fa, ft in random_states(np.random.default_rng(13), 4000):
        v_b, om_b, wob, tob = massless_bit(u, v, th, om, rec, *rows, doc, fa, ft)
        axial, twist = residuals(rows, u, v, th, om, fa, ft, v_b, om_b, wob, tob)
        assert abs(axial) <= 1e-9 * (abs(fa) + abs(wob) + w_max)
        assert abs(twist) <= 1e-9 * (abs(ft) + abs(tob) + k_f * w_max)
        nd = n_bl * doc
        w_cut = p.intrinsic_specific_energy * a * p.cutter_inclination * max(nd, 0.0)
        t_cut = 0.5 * p.intrinsic_specific_energy * a * a * max(nd, 0.0)
        c_max = w_max if nd >= 0 else 0.0
        # the cutting is on turning forward, off backwards, any fraction of it held
        cut_lo, cut_hi = (w_cut, w_cut) if om_b > 0 else (0.0, 0.0) if om_b < 0 else (0.0, w_cut)
        f_lo, f_hi = wob - cut_hi, wob - cut_lo  # the wear flats' force W_f lies in here
        tol = 1e-9 * (w_max + w_cut)
        # ... and in the contact's set at v_b: c_max moving down, 0 lifting off, [0, c_max]
        w_f = c_max if v_b > 0 else 0.0 if v_b < 0 else min(max(f_lo, 0.0), c_max)
        assert f_lo - tol <= w_f <= f_hi + tol
        if om_b > 0:
            assert tob == pytest.approx(t_cut + k_f * w_f, rel=1e-9)
        elif om_b < 0:
            assert tob == pytest.approx(-k_f * wob, rel=1e-9)
        else:  # held: inside the friction range of the contact force, the cutting on top
            assert -k_f * f_hi - tol <= tob <= t_cut + k_f * f_hi + tol
        seen.add((np.sign(v_b), np.sign(om_b)))
    assert len(seen) >= 7  # moving down, lifting off and held, turning both ways and held


@pytest.mark.parametrize("imposed", ["axial_motion", "torsional_motion"])
def test_an_imposed_channel_keeps_its_speed_and_the_other_balances(imposed):
    p, rec, rows = three_node(**{imposed: "imposed"})
    law_w = p.contact_stress * p.bit_radius * p.wear_flat_length
    for u, v, th, om, doc, fa, ft in random_states(np.random.default_rng(7), 500):
        v_b, om_b, wob, tob = massless_bit(u, v, th, om, rec, *rows, doc, fa, ft)
        axial, twist = residuals(rows, u, v, th, om, fa, ft, v_b, om_b, wob, tob)
        if imposed == "axial_motion":
            assert v_b == v[2] and abs(twist) <= 1e-9 * (abs(ft) + abs(tob) + law_w)
        else:
            assert om_b == om[2] and abs(axial) <= 1e-9 * (abs(fa) + abs(wob) + law_w)


@pytest.mark.parametrize("key, value, overrides", [
    ("axial_contact", "paper", {"axial_contact": "paper"}),
    ("static_friction", "none", {"static_friction": "none"}),
    ("static_friction_ratio", "1.5", {"static_friction_ratio": 1.5}),
    ("bit_axial_drag", "0.0", {"rayleigh_alpha": 0.0, "rayleigh_beta": 0.0}),
    ("lumped", "", {"lumped": {"node_mass": [1.0, 1.0], "node_inertia": [1.0, 1.0],
                               "element_axial_stiffness": [1e6],
                               "element_torsional_stiffness": [1e3]}}),
])
def test_undefined_massless_configurations_are_refused_naming_the_key(key, value, overrides):
    p = make_params(dict(MASSLESS, **overrides))
    with pytest.raises(ValueError, match=f"params.{key}.*{value}.*massless"):
        run_point(p, Solver(dt=1e-4, t_end=0.01))


def test_a_bit_mass_given_with_the_massless_bit_is_refused_but_not_a_presets():
    with pytest.raises(ValueError, match="params.bit_mass = 100.0: not with bit_model"):
        make_params(dict(MASSLESS, bit_mass=100.0))
    with pytest.raises(ValueError, match="params.bit_inertia"):
        merged_params("paper", dict(MASSLESS, bit_inertia=3.0))
    p = merged_params("paper", MASSLESS)  # the preset's bit mass gives way to the option
    assert build_chain(p).mass[-1] == 0.0 and build_chain(p).inertia[-1] == 0.0


def test_the_reduced_eigenvalues_are_the_roots_of_the_two_node_polynomial():
    # m x0'' + k0 x0 + c0 x0' + k (x0 - xb) + c (x0' - xb') = 0 and, massless,
    # c (xb' - x0') + cd xb' + k (xb - x0) + kc xb = 0:
    # (m s^2 + c0 s + k0 + k + c s)((c + cd) s + k + kc) - (c s + k)^2 = 0
    m, k0, c0, k, c, cd, kc = 700.0, 1e7, 1e4, 2.4e7, 3e3, 1.4e3, 1.6e7
    lam = channel_eigenvalues(np.array([m, 0.0]), np.array([k]), np.array([c]), k0, c0, kc,
                              np.array([0.0, cd]))
    first = np.polymul([m, c0 + c, k0 + k], [c + cd, k + kc])
    poly = np.polysub(first, np.polymul([c, k], [c, k]))
    roots = np.roots(poly)
    assert lam.size == 3
    for r in roots:
        assert np.min(np.abs(lam - r)) <= 1e-9 * abs(r)
    # the same from the matrices directly
    again = reduced_eigenvalues(np.array([m, 0.0]), *_two_node(k0, k, kc, c0, c, cd))
    assert all(np.min(np.abs(again - r)) <= 1e-9 * abs(r) for r in roots)


def _two_node(k0, k, kc, c0, c, cd):
    k_mat = np.array([[k0 + k, -k], [-k, k + kc]])
    c_mat = np.array([[c0 + c, -c], [-c, c + cd]])
    return k_mat, c_mat


def test_the_step_limit_and_the_chatter_bound_of_the_massless_string():
    p, q = paper(bit_model="massless"), paper(bit_mass=1e-3 * BIT_MASS,
                                              bit_inertia=1e-3 * BIT_INERTIA)
    limit = stability_limit(p, build_chain(p))
    # the massless bit's first-order link: its real eigenvalue -(k + k_cut) / c at most,
    # inside the RK4 real-axis bound 2.785 / |lambda|; a light node instead needs a much
    # smaller step (its mode ~ sqrt(k / m_b))
    chain = build_chain(p)
    k_cut = p.intrinsic_specific_energy * p.bit_radius * p.cutter_inclination * p.blade_count
    fast = (chain.axial_stiffness[-1] + k_cut) / chain.axial_damping[-1]
    assert 0 < limit <= 2.79 / fast * 1.001
    assert stability_limit(q, build_chain(q)) < 0.2 * limit
    # Rice's bound: the nodes above with the bit's cutting stiffness on the last of them
    f_max = highest_axial_frequency(p, chain)
    k_mat = _string_stiffness(p, chain, k_cut)
    lam = np.linalg.eigvals(k_mat / chain.mass[:-1, None]).real.max()
    assert f_max == pytest.approx(math.sqrt(lam) / (2 * math.pi), rel=1e-9)


def _string_stiffness(p, chain, k_cut):
    from conftest import tridiagonal
    k_mat = tridiagonal(p.top_axial_stiffness, chain.axial_stiffness[:-1])
    k_mat[-1, -1] += k_cut
    return k_mat


def test_steady_drilling_of_the_massless_bit_is_the_closed_form():
    # the static solution (the string hanging on the top spring with the closed-form WOB at
    # the bit, every node at V0 and Omega0) is a fixed point of the massless bit: its solved
    # speeds are V0 and Omega0, the depth of cut per revolution 2 pi V0 / Omega0, the WOB and
    # TOB the law's there, and the hook load the buoyed weight of the string alone less the WOB
    p = paper(bit_model="massless", initial_state="steady")
    r = run(p, 2.0)
    _, wob0, tob0 = steady_law(p)
    mass, _ = pipe_section_integrals(p)
    hook0 = buoyancy_factor(p) * p.gravity * mass - wob0
    per_rev = p.blade_count * trace(r, "depth_of_cut")
    assert np.abs(per_rev / (2 * math.pi * p.feed_velocity / p.rotary_speed) - 1).max() < 1e-9
    for name, value in (("weight_on_bit", wob0), ("torque_on_bit", tob0), ("hook_load", hook0),
                        ("bit_axial_velocity", p.feed_velocity),
                        ("bit_rotary_speed", p.rotary_speed)):
        assert np.abs(trace(r, name) / value - 1).max() < 1e-9, name
    assert np.abs(trace(r, "bit_axial_acceleration")).max() < 1e-6  # round-off / dt


def ref_speed(r):
    return np.mean(trace(r, "bit_rotary_speed"))


def _differences(ref, r, t0=0.5):
    t = trace(ref, "time")
    m = t >= t0
    return (np.abs(trace(r, "bit_rotary_speed") - trace(ref, "bit_rotary_speed"))[m].max(),
            np.abs(trace(r, "bit_axial_velocity") - trace(ref, "bit_axial_velocity"))[m].max())


@pytest.mark.needs_jit
def test_a_light_bit_converges_to_the_massless_one_in_proportion_to_its_mass():
    # rolling start: the string winds up and rings down towards steady drilling; the bit
    # of the paper preset scaled by 1/8, 1/16, 1/32 (its node's time scale m_b / c 5 to 1
    # ms, resolved by dt = 1e-4 s): each halving of the mass halves the difference
    start = dict(initial_state="rolling")
    ref = run(paper(bit_model="massless", **start), 4.0)
    diffs = [_differences(ref, run(paper(bit_mass=f * BIT_MASS, bit_inertia=f * BIT_INERTIA,
                                         **start), 4.0))
             for f in (1 / 8, 1 / 16, 1 / 32)]
    for channel in (0, 1):
        d = [x[channel] for x in diffs]
        assert 1.7 < d[0] / d[1] < 2.3 and 1.7 < d[1] / d[2] < 2.3, d
    assert diffs[-1][0] < 0.01 * ref_speed(ref)  # within 1 % of the mean speed at 1/32


@pytest.mark.needs_jit
def test_a_light_bit_converges_to_the_massless_one_in_stick_slip():
    # from rest the paper preset stick-slips (the bit held 6 % of 0-10 s, Karnopp and the
    # set-valued contact in both models); bits of 1/4, 1/8, 1/16 of the preset's: the bit's
    # position and angle and the mean rotary-speed difference halve with the mass (the
    # speed's largest difference does not: the massless bit's speed jumps where the light
    # one's turns in m_b / c)
    ref = run(paper(bit_model="massless", initial_state="rest"), 10.0)
    assert np.mean(np.abs(trace(ref, "bit_rotary_speed")) < 0.1) > 0.03
    rows = []
    for f in (1 / 4, 1 / 8, 1 / 16):
        r = run(paper(bit_mass=f * BIT_MASS, bit_inertia=f * BIT_INERTIA, initial_state="rest"),
                10.0)
        diff = {k: np.abs(trace(r, k) - trace(ref, k))[trace(ref, "time") >= 0.5]
                for k in ("bit_angle", "bit_axial_displacement", "bit_rotary_speed")}
        rows.append((diff["bit_angle"].max(), diff["bit_axial_displacement"].max(),
                     diff["bit_rotary_speed"].mean()))
    for channel in range(3):
        d = [x[channel] for x in rows]
        assert 1.7 < d[0] / d[1] < 2.3 and 1.7 < d[1] / d[2] < 2.3, (channel, d)


def test_the_linear_stability_analysis_refuses_the_massless_bit():
    from cpd_sweep.model.linear import linear_model
    with pytest.raises(ValueError, match="params.bit_model = 'massless'"):
        linear_model(paper(bit_model="massless"))


def test_the_step_limit_is_where_rk4_on_the_massless_bit_goes_unstable(monkeypatch):
    # steady drilling is an exact fixed point: below the limit round-off stays round-off,
    # above it the bit's first-order link grows it to the size of the feed (the switches
    # then cap it) within 1 s
    from cpd_sweep.model import point
    p = paper(bit_model="massless")
    limit = stability_limit(p, build_chain(p))
    with pytest.raises(ValueError, match="above the RK4 stability limit"):
        run_point(p, Solver(dt=1.01 * limit, t_end=0.1))
    monkeypatch.setattr(point, "stability_limit", lambda p, chain: 1.0)
    growth = []
    for factor in (0.95, 1.05):
        r = run(p, 1.0, dt=factor * limit, stride=1)
        growth.append(np.abs(trace(r, "bit_axial_velocity") - p.feed_velocity).max())
    assert growth[0] < 1e-9 and growth[1] > 1e-6, growth


@pytest.mark.needs_jit  # 97 s in pure Python; the steady test covers the hook there
def test_a_restart_of_the_massless_bit_is_the_long_run_bit_for_bit():
    # the solved speeds live in the state's slots (the last step's, read for the bit's
    # acceleration): continued from a saved state in stick-slip, the run is the one long run
    p = paper(bit_model="massless", initial_state="rest")
    whole = run(p, 3.0)
    first = run(p, 1.5)
    rest = run_point(p.replace(initial_state="file"), Solver(dt=1e-4, t_end=3.0),
                     Output(stride=10), first.final_state)
    np.testing.assert_array_equal(rest.final_state.y, whole.final_state.y)
    np.testing.assert_array_equal(rest.traces[:, -1], whole.traces[:, -1])
