"""Chain assembly and damping (paper Eq. 1-5) against matrices built here from the geometry,
and the modal damping of the kernel's chain from its eigenvalues and from the log decrement of
a free decay that the kernel integrates.

Nothing below reuses the package's chain: masses, inertias, springs and dampers come from
Eq. 3 and the lumping of docs/model.md (node i carries element i, the bit is one more node,
element i joins nodes i and i + 1), and the kernel is probed through its right-hand side.

What Eq. 3 means for modal damping (docs/model.md): ``c_i = alpha m_i + beta k_i`` acts on the
relative velocity across element i, and ``m_i / k_ia = rho L_e^2 / E``, ``j_i / k_it =
rho L_e^2 / G`` whatever the cross-section. With equal elements the chain's damping is exactly
``gamma K_chain``, ``gamma = alpha rho L_e^2 / E + beta`` (torsion: G); with the top damper set
to ``gamma k0`` the whole channel is classically damped, ``C = gamma K``, and mode k has
``zeta_k = gamma omega_k / 2``: the textbook ``alpha / (2 omega_k) + beta omega_k / 2`` with the
alpha term replaced by ``alpha rho L_e^2 / E * omega_k / 2``.
"""
import math

import numpy as np
import pytest
from conftest import trace, tridiagonal
from scipy.linalg import eigh

from cpd_sweep.model import point as model
from cpd_sweep.model.chain import build_chain
from cpd_sweep.model.params import make_params
from cpd_sweep.model.point import chain_table, run_point, run_record
from cpd_sweep.model.solver import Output, Solver, Status
from cpd_sweep.numerics.history import history_init
from cpd_sweep.physics.layout import N_DIAG
from cpd_sweep.physics.rhs import chain_rows, rhs_at, state_views

# alpha and beta both large enough to matter: alpha j_i ~ beta k_it on a 25 m pipe element
DAMPED = {"bit_rock_law": "none", "rayleigh_alpha": 5.0, "rayleigh_beta": 2e-4}
SECTIONS = [{"length": 1790.0, "outer_diameter": 0.127, "inner_diameter": 0.1086},
            {"length": 130.0, "outer_diameter": 0.1651, "inner_diameter": 0.0714},
            {"length": 12.0, "outer_diameter": 0.2032, "inner_diameter": 0.0714}]


def geometry(p, sections):
    """Sections as (length [m], outer [m], inner diameter [m]), top to bottom."""
    if sections is not None:
        return [(s["length"], s["outer_diameter"], s["inner_diameter"]) for s in sections]
    return [(p.pipe_length, p.pipe_outer_diameter, p.pipe_inner_diameter),
            (p.collar_length, p.collar_outer_diameter, p.collar_inner_diameter)]


def eq3_channels(p, sections=None):
    """Per channel ``(node masses or inertias, M^-1 K, M^-1 C)`` with the top spring and damper,
    from Eq. 3: m = pi/4 rho (Do^2 - Di^2) L_e, j = pi/32 rho (Do^4 - Di^4) L_e,
    k_a = pi E (Do^2 - Di^2) / (4 L_e), k_t = pi G (Do^4 - Di^4) / (32 L_e), c = alpha m + beta k.
    Each section has max(1, round(L / element_length)) equal elements."""
    rho, e_mod = p.steel_density, p.youngs_modulus
    g_mod = e_mod / (2.0 * (1.0 + p.poisson_ratio))
    m, j, ka, kt = [], [], [], []
    for length, do, di in geometry(p, sections):
        count = max(1, round(length / p.element_length))
        le = length / count
        a2, a4 = do ** 2 - di ** 2, do ** 4 - di ** 4
        m += count * [math.pi / 4 * rho * a2 * le]
        j += count * [math.pi / 32 * rho * a4 * le]
        ka += count * [math.pi * e_mod * a2 / (4 * le)]
        kt += count * [math.pi * g_mod * a4 / (32 * le)]
    m, j, ka, kt = map(np.array, (m, j, ka, kt))
    alpha, beta = p.rayleigh_alpha, p.rayleigh_beta
    out = {}
    for name, node, stiff, top_k, top_c in (
            ("axial", m, ka, p.top_axial_stiffness, p.top_axial_damping),
            ("torsional", j, kt, p.top_torsional_stiffness, p.top_torsional_damping)):
        bit = p.bit_mass if name == "axial" else p.bit_inertia
        nodes = np.append(node, bit)
        damp = alpha * node + beta * stiff
        out[name] = (nodes, tridiagonal(top_k, stiff) / nodes[:, None],
                     tridiagonal(top_c, damp) / nodes[:, None])
    return out


def kernel_rhs(p):
    """The kernel's right-hand side ``y -> dy/dt`` at t = 0 for run parameters ``p``."""
    chain = build_chain(p)
    n = chain.n_nodes
    rows = chain_rows(chain_table(p, chain))
    rec = run_record(p, 1e-4, Solver(dt=1e-4, t_end=1e-4), Output(stride=0))[0]
    hist, meta = np.zeros((4, 8)), np.zeros(4)  # unused: the bit law is off
    history_init(hist, meta, 1e-3, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)

    def f(y):
        dy = np.zeros(4 * n)
        rhs_at(0.0, state_views(y, n), state_views(dy, n), rec, rows, hist, meta, np.zeros(N_DIAG))
        return dy
    return f, n


def kernel_jacobian(p):
    """``d(dy/dt)/dy`` of the kernel (linear with the bit law off: exact differences)."""
    f, n = kernel_rhs(p)
    base = f(np.zeros(4 * n))
    return np.column_stack([f(e) - base for e in np.eye(4 * n)]), base, n


@pytest.mark.parametrize("sections", [None, SECTIONS], ids=["pipe_collar", "three_sections"])
def test_kernel_chain_is_eq3_built_from_the_geometry(sections):
    p = make_params(dict(DAMPED, **({"sections": sections} if sections else {})))
    jac, base, n = kernel_jacobian(p)
    ref = eq3_channels(p, sections)
    assert n == ref["axial"][0].size
    for block, name in enumerate(("axial", "torsional")):
        x, v = slice(2 * block * n, (2 * block + 1) * n), slice((2 * block + 1) * n,
                                                                 (2 * block + 2) * n)
        _, k_over_m, c_over_m = ref[name]
        np.testing.assert_array_equal(jac[x, v], np.eye(n))
        np.testing.assert_array_equal(jac[x, x], 0.0)
        for got, want, what in ((jac[v, x], -k_over_m, "M^-1 K"), (jac[v, v], -c_over_m,
                                                                    "M^-1 C")):
            np.testing.assert_allclose(got, want, rtol=0, atol=1e-11 * np.abs(want).max(),
                                       err_msg=f"{name} {what}")
    # the constant part at rest: every node's buoyed weight, the top dampers against the drive
    f_b = 1.0 - p.mud_density / p.steel_density
    masses, inertias = ref["axial"][0], ref["torsional"][0]
    weight = np.full(n, f_b * p.gravity)
    weight[0] += p.top_axial_damping * p.feed_velocity / masses[0]
    np.testing.assert_allclose(base[n:2 * n], weight, rtol=1e-13)
    drive = np.zeros(n)
    drive[0] = p.top_torsional_damping * p.rotary_speed / inertias[0]
    np.testing.assert_allclose(base[3 * n:], drive, rtol=1e-13, atol=0)


def proportional(p):
    """``p`` with each top damper set to gamma k0 (gamma = alpha rho L_e^2 / E + beta; torsion
    G): then C = gamma K exactly (module docstring). Returns (params, gamma per channel)."""
    le = p.element_length
    assert p.pipe_length % le == 0 and p.collar_length % le == 0  # equal elements
    g_mod = p.youngs_modulus / (2.0 * (1.0 + p.poisson_ratio))
    gamma = {"axial": p.rayleigh_alpha * p.steel_density * le ** 2 / p.youngs_modulus
             + p.rayleigh_beta,
             "torsional": p.rayleigh_alpha * p.steel_density * le ** 2 / g_mod + p.rayleigh_beta}
    q = make_params(dict(DAMPED, rayleigh_alpha=p.rayleigh_alpha, rayleigh_beta=p.rayleigh_beta,
                         top_axial_damping=gamma["axial"] * p.top_axial_stiffness,
                         top_torsional_damping=gamma["torsional"] * p.top_torsional_stiffness))
    return q, gamma


def undamped_modes(ref):
    """(omega_k [rad/s], mode shapes) of ``M x'' + K x = 0`` from the test's matrices."""
    nodes, k_over_m, _ = ref
    w2, shapes = eigh(k_over_m * nodes[:, None], np.diag(nodes))
    return np.sqrt(w2), shapes


def test_modal_damping_ratios_from_the_kernel_eigenvalues():
    p, gamma = proportional(make_params(DAMPED))
    jac, _, n = kernel_jacobian(p)
    ref = eq3_channels(p)
    omega = {}
    for block, name in enumerate(("axial", "torsional")):
        rows = slice(2 * block * n, (2 * block + 2) * n)
        lam = np.linalg.eigvals(jac[rows, rows])
        lam = lam[lam.imag > 0]
        lam = lam[np.argsort(np.abs(lam))]
        omega[name], _ = undamped_modes(ref[name])
        zeta = gamma[name] * omega[name] / 2.0
        assert zeta.max() < 0.2 and lam.size == n  # every mode underdamped
        np.testing.assert_allclose(np.abs(lam), omega[name], rtol=1e-9, err_msg=name)
        np.testing.assert_allclose(-lam.real / np.abs(lam), zeta, rtol=1e-9, err_msg=name)
    # the textbook alpha / (2 omega_1) is not what Eq. 3 gives on the first torsional mode
    w1 = omega["torsional"][0]
    assert gamma["torsional"] * w1 / 2 < 0.1 * p.rayleigh_alpha / (2 * w1)


def log_decrement(t, x, count=5):
    """Damping ratio and damped period of a single-mode decay ``x(t)`` from its first
    ``count + 1`` maxima (each refined by a parabola through three samples)."""
    i = np.flatnonzero((x[1:-1] > x[:-2]) & (x[1:-1] >= x[2:]))[:count + 1] + 1
    y0, y1, y2 = x[i - 1], x[i], x[i + 1]
    shift = 0.5 * (y0 - y2) / (y0 - 2 * y1 + y2)
    peaks = y1 - 0.25 * (y0 - y2) * shift
    times = t[i] + shift * (t[1] - t[0])
    delta = np.log(peaks[0] / peaks[-1]) / count
    return delta / math.sqrt(4 * math.pi ** 2 + delta ** 2), (times[-1] - times[0]) / count


def release_from_first_modes(monkeypatch, ref, amplitude):
    """Make ``run_point`` start from the steady state plus the first undamped axial and
    torsional mode shapes of the channels ``ref`` (``amplitude`` [m, rad] at the bit); returns
    the unpatched initial-state builder."""
    steady = model.initial_state
    shapes = {name: undamped_modes(ref[name])[1][:, 0] for name in ref}

    def released(p, chain):
        y, hist = steady(p, chain)
        n = chain.n_nodes
        y[:n] += amplitude["axial"] * shapes["axial"] / shapes["axial"][-1]
        y[2 * n:3 * n] += amplitude["torsional"] * shapes["torsional"] / shapes["torsional"][-1]
        return y, hist

    monkeypatch.setattr(model, "initial_state", released)
    return steady


@pytest.mark.needs_jit  # minutes in pure Python (NUMBA_DISABLE_JIT)
@pytest.mark.parametrize("alpha, beta", [(8.0, 5e-4), (0.0, 2e-3)])
def test_free_decay_of_the_first_modes_gives_the_modal_damping(alpha, beta, monkeypatch):
    # the kernel integrates the drill string released from its first axial and first torsional
    # mode shapes (bit law off, moving with the top drive): each decays as that one mode
    p, gamma = proportional(make_params(dict(DAMPED, rayleigh_alpha=alpha,
                                             rayleigh_beta=beta)))
    ref = eq3_channels(p)
    amplitude = {"axial": 0.01, "torsional": 1.0}  # m, rad at the bit
    steady = release_from_first_modes(monkeypatch, ref, amplitude)
    r = run_point(p, Solver(dt=2e-4, t_end=25.0), Output(stride=5))
    assert r.status == Status.ok
    t = trace(r, "time")
    u_b0 = steady(p, build_chain(p))[0][r.n_nodes - 1]
    deviation = {"axial": trace(r, "bit_axial_displacement") - u_b0 - p.feed_velocity * t,
                 "torsional": trace(r, "bit_angle") - p.rotary_speed * t}
    for name, x in deviation.items():
        omega = undamped_modes(ref[name])[0][0]
        zeta, period = log_decrement(t, x / amplitude[name])
        assert zeta == pytest.approx(gamma[name] * omega / 2, rel=1e-6), name
        assert period == pytest.approx(2 * math.pi / (omega * math.sqrt(1 - zeta ** 2)),
                                       rel=1e-8), name
