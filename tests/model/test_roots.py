"""The characteristic roots of steady drilling (docs/model.md, "Linear stability of steady
drilling") against closed forms derived here, against the simulation, and against themselves
under refinement."""
import math

import numpy as np
import pytest

import cpd_sweep
from cpd_sweep.config import merged_params
from cpd_sweep.model.linear import linear_model
from cpd_sweep.model.params import make_params
from cpd_sweep.model.roots import count_zeros, rightmost_roots
from cpd_sweep.model.solver import Output, Solver
from cpd_sweep.model.stability import channel_eigenvalues

A, ZETA, N = 0.108, 0.6, 5  # bit radius [m], cutter inclination, blades


def one_node(**kw):
    """A lumped single node on the top-drive springs (the bit is the node)."""
    return dict(lumped=dict(node_mass=[kw.pop("m", 1.0)], node_inertia=[kw.pop("j", 1.0)],
                            element_axial_stiffness=[], element_torsional_stiffness=[]),
                bit_radius=A, cutter_inclination=ZETA, blade_count=N, **kw)


def sdof(m, k, c, w):
    """Receptance 1 / (k - m w^2 + i c w) of a mass on a spring-damper, at s = i w."""
    return 1.0 / (k - m * w * w + 1j * c * w)


def axial_chatter(factor, m=100.0, k=1e6, c=400.0):
    """One axial DOF, rotation imposed (constant delay): ``m x'' + c x' + k x = -kappa dd``,
    ``dd = x(t) - x(t - tau)``. On ``s = i w``, ``|1 + kappa G| = |kappa G|`` gives
    ``kappa_lim(w) = -1 / (2 Re G(i w))``, least at ``w* = wn sqrt(1 + 2 z)``:
    ``kappa_lim = 2 k z (1 + z)`` (z the damping ratio), with ``e^{-i w tau} = -e^{-2i arg G}``
    (second lobe). Returns the params with ``kappa = factor kappa_lim``, and ``w*``."""
    z = c / (2.0 * math.sqrt(k * m))
    w = math.sqrt(k / m) * math.sqrt(1.0 + 2.0 * z)
    assert -1.0 / (2.0 * sdof(m, k, c, w).real) == pytest.approx(2 * k * z * (1 + z), rel=1e-12)
    tau = ((2.0 * np.angle(sdof(m, k, c, w)) - math.pi) % (2 * math.pi) + 2 * math.pi) / w
    kappa = factor * 2.0 * k * z * (1.0 + z)
    return one_node(m=m, top_axial_stiffness=k, top_axial_damping=c, torsional_motion="imposed",
                    rotary_speed=2 * math.pi / (N * tau),
                    intrinsic_specific_energy=kappa / (A * ZETA * N)), w


def torsional_delay(factor, j=10.0, k=1e4, c=40.0, eps=2e7):
    """One torsional DOF, penetration imposed (the state-dependent delay alone):
    ``j phi'' + c phi' + k phi = -kappa_t dd``, ``dd = -(V0/Omega0)(phi(t) - phi(t - tau))``, so
    ``K = (V0/Omega0) kappa_t`` enters with the opposite sign: ``K_lim(w) = 1 / (2 Re G(i w))``,
    least at ``w* = wn sqrt(1 - 2 z)``: ``K_lim = 2 k z (1 - z)``; ``e^{-i w tau} = -e^{-2i arg G}``
    (first lobe). Returns the params with ``K = factor K_lim`` (through V0), and ``w*``."""
    z = c / (2.0 * math.sqrt(k * j))
    w = math.sqrt(k / j) * math.sqrt(1.0 - 2.0 * z)
    assert 1.0 / (2.0 * sdof(j, k, c, w).real) == pytest.approx(2 * k * z * (1 - z), rel=1e-12)
    tau = ((2.0 * np.angle(sdof(j, k, c, w)) - math.pi) % (2 * math.pi)) / w
    omega0 = 2 * math.pi / (N * tau)
    kappa_t = 0.5 * eps * A * A * N
    return one_node(j=j, top_torsional_stiffness=k, top_torsional_damping=c,
                    axial_motion="imposed", rotary_speed=omega0, intrinsic_specific_energy=eps,
                    feed_velocity=factor * 2 * k * z * (1 - z) * omega0 / kappa_t), w


def pencil(y, dt, order=8, columns=120):
    """Exponents ``s_k`` [1/s] and amplitudes of ``y ~ sum c_k exp(s_k t)`` (matrix pencil,
    Hua and Sarkar 1990), rank ``order``, a Hankel matrix of ``columns + 1`` columns."""
    rows = np.lib.stride_tricks.sliding_window_view(y, min(columns, y.size // 2) + 1)
    u, sv, vh = np.linalg.svd(rows[:, :-1], full_matrices=False)
    u, sv, vh = u[:, :order], sv[:order], vh[:order]
    s = np.log(np.linalg.eigvals((u.conj().T @ rows[:, 1:] @ vh.conj().T) / sv).astype(complex))
    s /= dt
    amp = np.linalg.lstsq(np.exp(np.outer(np.arange(y.size) * dt, s)), y.astype(complex),
                          rcond=None)[0]
    return s, amp


def fitted(ds, name, steady, t_from, samples=1200):
    """The exponent that dominates the end of the run's ``name - steady`` after ``t_from``,
    and its complex amplitude there."""
    t = ds.time.values
    y = (ds[name].values - steady)[t >= t_from]
    step = max(1, y.size // samples)
    y = y[::step]
    s, amp = pencil(y, (t[1] - t[0]) * step)
    end = np.abs(amp) * np.exp(s.real * (y.size - 1) * (t[1] - t[0]) * step)
    k = int(np.argmax(end))
    return (s[k].conjugate(), amp[k].conjugate()) if s[k].imag < 0 else (s[k], amp[k])


def leading(params, count=6):
    ds = cpd_sweep.stability_roots(params, count)
    return complex(ds.growth_rate[0], 2 * math.pi * ds.frequency[0]), ds


def test_receptance_is_the_bit_entry_of_the_inverse():
    """The elimination recursion against a dense solve and the modal expansion; dG/ds against
    a central difference."""
    model = linear_model(merged_params("paper", {}))
    for ch in model.channels:
        m_mat, c_mat, k_mat = ch.matrices()
        lam, res = ch.poles()
        for s in (0.3 + 2.0j, -0.05 + 37.0j, 4.0 + 400.0j):
            dense = np.linalg.inv(s * s * m_mat + s * c_mat + k_mat)[-1, -1]
            g, dg = ch.receptance(np.array([s]))
            assert abs(g[0] - dense) <= 1e-10 * abs(dense)
            assert abs(np.sum(res / (s - lam)) - dense) <= 1e-8 * abs(dense)
            h = 1e-5 * abs(s)
            fd = (ch.receptance(np.array([s + h]))[0] - ch.receptance(np.array([s - h]))[0]) / (2 * h)
            assert abs(dg[0] - fd[0]) <= 1e-6 * abs(dg[0])


@pytest.mark.parametrize("case", [axial_chatter, torsional_delay])
def test_stability_boundary_matches_the_closed_form(case):
    """On the closed-form boundary a pair of roots sits on the imaginary axis at w*; 1e-4 to
    either side of the limit gain, 0 and 2 roots in Re s > 0."""
    params, w = case(1.0)
    s, ds = leading(params)
    assert abs(s - 1j * w) <= 1e-9 * w
    for factor, unstable in ((1 - 1e-4, 0), (1 + 1e-4, 2)):
        s, ds = leading(case(factor)[0])
        assert int(ds.unstable_roots) == unstable
        assert (s.real > 0) == (unstable > 0)


def test_axial_chatter_limit_holds_off_the_minimum():
    """At any w above resonance, kappa_lim(w) = -1 / (2 Re G(i w)) with the lobe's delay puts a
    root at i w (other lobes may be unstable there)."""
    m, k, c, w = 100.0, 1e6, 400.0, 130.0
    g = sdof(m, k, c, w)
    tau = ((2.0 * np.angle(g) - math.pi) % (2 * math.pi) + 4 * math.pi) / w
    params = one_node(m=m, top_axial_stiffness=k, top_axial_damping=c, torsional_motion="imposed",
                      rotary_speed=2 * math.pi / (N * tau),
                      intrinsic_specific_energy=-1.0 / (2.0 * g.real) / (A * ZETA * N))
    ds = cpd_sweep.stability_roots(params, 12)
    roots = ds.growth_rate.values + 2j * math.pi * ds.frequency.values
    assert np.min(np.abs(roots - 1j * w)) <= 1e-9 * w


def test_collocation_and_contour_refinement_change_nothing():
    """More collocation points move no root by more than 1e-8 relative; a contour sampled 2, 4
    and 8 times finer counts the same zeros."""
    model = linear_model(merged_params("hard", {}))
    runs = [rightmost_roots(model, 8, n_cheb=n) for n in (32, 64, 128)]
    for run in runs[1:]:
        assert np.all(np.abs(run.roots - runs[0].roots) <= 1e-8 * np.abs(runs[0].roots))
        assert run.unstable == runs[0].unstable == 10
    poles, residues = model.poles()
    for line in (0.0, runs[0].checked_line):
        counts = {count_zeros(model, line, poles, residues, runs[0].roots, refine)
                  for refine in (1, 2, 4, 8)}
        assert len(counts) == 1
    value, slope = model.characteristic(runs[0].roots)
    assert np.all(np.abs(value / slope) <= 1e-12 * np.abs(runs[0].roots))  # Newton's next step


def run_and_fit(params, channel, t_end, t_from, dt=1e-4, stride=10):
    p = make_params(params)
    ds = cpd_sweep.simulate(p, Solver(dt=dt, t_end=t_end), Output(stride=stride))
    name, steady = (("bit_axial_velocity", p.feed_velocity) if channel == "axial"
                    else ("bit_rotary_speed", p.rotary_speed))
    return fitted(ds, name, steady, t_from)


@pytest.mark.needs_jit  # minutes in pure Python (NUMBA_DISABLE_JIT)
@pytest.mark.parametrize("case, factor, seed, t_end", [
    (axial_chatter, 1.3, 1e-7, 12.0), (axial_chatter, 0.7, 1e-4, 6.0),
    (torsional_delay, 1.3, 1e-4, 10.0), (torsional_delay, 0.7, 1e-4, 8.0)])
def test_one_dof_root_matches_the_simulation(case, factor, seed, t_end):
    """A run from steady drilling with a small seed grows or decays at the leading root: growth
    rate to 1e-3, frequency to 1e-4 relative (the nonlinear kernel, state-dependent delay
    and all)."""
    params, _ = case(factor)
    axial = case is axial_chatter
    params[f"initial_bit_{'axial_velocity' if axial else 'rotary_speed'}_perturbation"] = seed
    root, _ = leading(params)
    s, _ = run_and_fit(params, "axial" if axial else "torsional", t_end, 1.0)
    assert (root.real > 0) == (factor > 1)
    assert s.real == pytest.approx(root.real, rel=1e-3)
    assert s.imag == pytest.approx(root.imag, rel=1e-4)


FULL_STRING_STRESS = [("paper_stickslip", {}, 1e-6, 2.5), ("hard", {}, 1e-7, 60.0),
                      ("paper", {"intrinsic_specific_energy": 50e6, "contact_stress": 50e6},
                       1e-3, 120.0),
                      ("paper", {"rotary_speed_rpm": 160}, 1e-7, 20.0),
                      ("paper", {"intrinsic_specific_energy": 20e6, "contact_stress": 20e6}, 1e-3, 120.0),
                      ("paper", {"intrinsic_specific_energy": 20e6, "contact_stress": 20e6,
                                 "rotary_speed_rpm": 160}, 1e-3, 120.0)]


def check_full_string(preset, overrides, seed, t_end):
    """Leading root against a run of the 81-node string; returns the run's Dataset too."""
    params = merged_params(preset, dict(overrides, initial_bit_rotary_speed_perturbation=seed))
    root, ds = leading(params)
    dt = min(1e-3, 0.05 / abs(root))  # 125 steps per period of the root, at least
    sim = cpd_sweep.simulate(params, Solver(dt=dt, t_end=t_end),
                             Output(stride=max(1, int(0.1 / abs(root) / dt))))
    s, _ = fitted(sim, "bit_rotary_speed", params.rotary_speed, t_end / 3)
    assert s.real == pytest.approx(root.real, rel=1e-3)
    assert s.imag == pytest.approx(root.imag, rel=1e-4)
    return params, root, ds, sim


@pytest.mark.needs_jit  # minutes in pure Python (NUMBA_DISABLE_JIT)
def test_full_string_root_and_mode_match_the_simulation():
    """The 81-node string of `paper` (hard rock, unstable at 5.8 Hz) from steady drilling with a
    1e-6 rad/s seed: growth and frequency of the bit speed; and the leading mode's bit
    amplitudes: ``E (X_b - (V0/Omega0) Phi_b) = 1`` (the unit depth of cut), and the run's ratio
    of bit axial velocity to rotary speed is ``X_b / Phi_b``."""
    params, root, ds, sim = check_full_string("paper", {}, 1e-6, 60.0)
    x_b = complex(ds.mode_axial_amplitude[-1] * np.exp(1j * ds.mode_axial_phase[-1]))
    phi_b = complex(ds.mode_torsional_amplitude[-1] * np.exp(1j * ds.mode_torsional_phase[-1]))
    e = 1.0 - np.exp(-root * ds.attrs["delay"])
    assert abs(e * (x_b - params.feed_velocity / params.rotary_speed * phi_b) - 1.0) < 1e-9
    s_v, amp_v = fitted(sim, "bit_axial_velocity", params.feed_velocity, 20.0)
    s_w, amp_w = fitted(sim, "bit_rotary_speed", params.rotary_speed, 20.0)
    assert abs(s_v - s_w) < 1e-4 * abs(s_w)
    assert abs(amp_v / amp_w - x_b / phi_b) <= 1e-4 * abs(x_b / phi_b)


@pytest.mark.stress
@pytest.mark.parametrize("preset, overrides, seed, t_end", FULL_STRING_STRESS)
def test_full_string_root_matches_the_simulation_more_points(preset, overrides, seed, t_end):
    check_full_string(preset, overrides, seed, t_end)


def test_sections_and_lumped_chains_are_honoured():
    """The string given as `sections` is the shortcut's string; a lumped chain is its chain."""
    p = merged_params("paper", {})
    sections = [dict(length=p.pipe_length, outer_diameter=p.pipe_outer_diameter,
                     inner_diameter=p.pipe_inner_diameter),
                dict(length=p.collar_length, outer_diameter=p.collar_outer_diameter,
                     inner_diameter=p.collar_inner_diameter)]
    a = cpd_sweep.stability_roots(p, 4)
    b = cpd_sweep.stability_roots(merged_params("paper", {"sections": sections}), 4)
    assert np.array_equal(a.growth_rate.values, b.growth_rate.values)
    assert a.sizes["node"] == 81 and np.isnan(
        cpd_sweep.stability_roots(axial_chatter(1.0)[0]).node_depth).all()


def test_without_the_law_the_roots_are_the_chain_eigenvalues():
    p = merged_params("paper", {"bit_rock_law": "none", "axial_motion": "imposed"})
    ds = cpd_sweep.stability_roots(p, 5)
    from cpd_sweep.model.chain import build_chain
    chain = build_chain(p)
    lam = channel_eigenvalues(chain.inertia, chain.torsional_stiffness, chain.torsional_damping,
                              p.top_torsional_stiffness, p.top_torsional_damping)
    lam = lam[lam.imag >= 0]
    lam = lam[np.argsort(-lam.real)][:5]
    assert np.allclose(ds.growth_rate.values, lam.real, rtol=1e-9)
    assert int(ds.unstable_roots) == 0


@pytest.mark.parametrize("override, key", [
    ({"axial_impact_amplitude": 5e3}, "params.axial_impact_amplitude"),
    ({"torsional_impact_amplitude": 1e3}, "params.torsional_impact_amplitude"),
    ({"axial_motion": "imposed", "torsional_motion": "imposed"}, "params.axial_motion")])
def test_no_steady_state_is_refused_by_name(override, key):
    with pytest.raises(ValueError, match=key):
        cpd_sweep.stability_roots(override)


@pytest.mark.parametrize("count", [0, 2.5, True])
def test_bad_count_is_refused(count):
    with pytest.raises(ValueError, match="count"):
        cpd_sweep.stability_roots({}, count)


@pytest.mark.needs_jit  # minutes in pure Python (NUMBA_DISABLE_JIT)
def test_absolute_drag_is_damping_on_the_diagonal():
    """A one-node model's absolute (mud) drag acts as its top damper does: moving 15 of the 40
    N m s/rad of damping into ``bit_torsional_drag`` changes no root, and a run from the steady
    state (which carries the drag torque) grows at that root."""
    params, _ = torsional_delay(1.3)
    root, _ = leading(params)
    split = dict(params, top_torsional_damping=25.0, bit_torsional_drag=15.0,
                 initial_bit_rotary_speed_perturbation=1e-4)
    moved, _ = leading(split)
    assert abs(moved - root) <= 1e-10 * abs(root)
    s, _ = run_and_fit(split, "torsional", 10.0, 1.0)
    assert s.real == pytest.approx(root.real, rel=1e-3)
    assert s.imag == pytest.approx(root.imag, rel=1e-4)


def test_karnopp_band_reaching_the_rotary_speed_is_refused():
    with pytest.raises(ValueError, match="params.static_friction_speed"):
        cpd_sweep.stability_roots({"static_friction": "karnopp", "static_friction_speed": 5.0,
                                   "rotary_speed": 4.0})
