"""Absolute (mud) damping, an option of the reference models (docs/model.md, "Options of the
reference models"), against closed forms.

A drag on the absolute velocity proportional to the mass, ``c_i = 2 delta m_i`` on every node
(``c' = 2 delta rho A`` per metre of string, ``2 delta m_b`` at the bit), with no other damping
makes ``C = 2 delta M``: every mode of the chain, whatever its frequency ``omega_k``, has the
eigenvalues ``-delta +- i sqrt(omega_k^2 - delta^2)``, i.e. the decay rate ``c' / (2 rho A)``,
the same for every mode, and a free decay of mode k has the log decrement ``2 pi delta /
omega_dk`` (damping ratio ``delta / omega_k``). The matrices ``M`` and ``K`` come from the
geometry (``test_damping.eq3_channels``), the eigenvalues from the kernel's right-hand side.
"""
import math

import numpy as np
import pytest
from conftest import pipe_section_integrals, steady_law, trace
from test_damping import (eq3_channels, kernel_jacobian, log_decrement,
                          release_from_first_modes, undamped_modes)

from cpd_sweep.model.chain import build_chain
from cpd_sweep.model.params import make_params
from cpd_sweep.model.point import run_point
from cpd_sweep.model.solver import Output, Solver, Status

DELTA = 0.35  # 1/s: the decay rate every mode must have
RHO = 7850.0
PIPE = {"length": 1000.0, "outer_diameter": 0.127, "inner_diameter": 0.1086}
AREA = math.pi / 4 * (PIPE["outer_diameter"] ** 2 - PIPE["inner_diameter"] ** 2)
POLAR = math.pi / 32 * (PIPE["outer_diameter"] ** 4 - PIPE["inner_diameter"] ** 4)
LE = 25.0


def uniform_bar(**extra):
    """A uniform 1000 m pipe of 40 elements, a bit node equal to one element, drag 2 delta m on
    every node, no other damping (Rayleigh, top dampers 0), bit law off."""
    section = dict(PIPE, axial_drag=2 * DELTA * RHO * AREA, torsional_drag=2 * DELTA * RHO * POLAR)
    return make_params(dict(
        sections=[section], element_length=LE, bit_mass=RHO * AREA * LE,
        bit_inertia=RHO * POLAR * LE, bit_axial_drag=2 * DELTA * RHO * AREA * LE,
        bit_torsional_drag=2 * DELTA * RHO * POLAR * LE, rayleigh_alpha=0.0, rayleigh_beta=0.0,
        top_axial_damping=0.0, top_torsional_damping=0.0, bit_rock_law="none", **extra))


def test_mass_proportional_drag_damps_every_mode_at_the_same_rate():
    p = uniform_bar()
    jac, _, n = kernel_jacobian(p)
    assert n == 41
    ref = eq3_channels(p, p.sections)
    for block, name in enumerate(("axial", "torsional")):
        rows = slice(2 * block * n, (2 * block + 2) * n)
        lam = np.linalg.eigvals(jac[rows, rows])
        lam = lam[lam.imag > 0]
        lam = lam[np.argsort(lam.imag)]
        omega, _ = undamped_modes(ref[name])
        assert lam.size == n and omega[0] > 2 * DELTA  # every mode underdamped
        np.testing.assert_allclose(-lam.real, DELTA, rtol=1e-9, err_msg=name)
        np.testing.assert_allclose(lam.imag, np.sqrt(omega ** 2 - DELTA ** 2), rtol=1e-9,
                                   err_msg=name)


def test_drag_per_section_and_at_the_bit_on_the_pipe_collar_string():
    # the shortcuts' coefficients, proportional to each section's mass per metre: C = 2 delta M
    # again (the default string, Rayleigh off), so again one decay rate for all 162 eigenvalues
    base = make_params()
    a_c = math.pi / 4 * (base.collar_outer_diameter ** 2 - base.collar_inner_diameter ** 2)
    j_c = math.pi / 32 * (base.collar_outer_diameter ** 4 - base.collar_inner_diameter ** 4)
    p = make_params(dict(
        pipe_axial_drag=2 * DELTA * RHO * AREA, pipe_torsional_drag=2 * DELTA * RHO * POLAR,
        collar_axial_drag=2 * DELTA * RHO * a_c, collar_torsional_drag=2 * DELTA * RHO * j_c,
        bit_axial_drag=2 * DELTA * base.bit_mass, bit_torsional_drag=2 * DELTA * base.bit_inertia,
        rayleigh_alpha=0.0, rayleigh_beta=0.0, top_axial_damping=0.0, top_torsional_damping=0.0,
        bit_rock_law="none"))
    jac, _, n = kernel_jacobian(p)
    lam = np.linalg.eigvals(jac)
    lam = lam[np.abs(lam.imag) > 0]
    assert lam.size == 4 * n
    np.testing.assert_allclose(-lam.real, DELTA, rtol=1e-9)


@pytest.mark.needs_jit  # minutes in pure Python (NUMBA_DISABLE_JIT)
def test_free_decay_of_the_first_modes_gives_the_drag_decay_rate(monkeypatch):
    # released from its first axial and torsional mode shapes on the steady state (which must
    # carry the drag at V0, Omega0, else the bit drifts off it), each decays at exp(-delta t)
    p = uniform_bar()
    ref = eq3_channels(p, p.sections)
    amplitude = {"axial": 0.01, "torsional": 1.0}
    steady = release_from_first_modes(monkeypatch, ref, amplitude)
    r = run_point(p, Solver(dt=2e-4, t_end=12.0), Output(stride=5))
    assert r.status == Status.ok
    t = trace(r, "time")
    y0, n = steady(p, build_chain(p))[0], r.n_nodes
    deviation = {"axial": trace(r, "bit_axial_displacement") - y0[n - 1] - p.feed_velocity * t,
                 "torsional": trace(r, "bit_angle") - y0[3 * n - 1] - p.rotary_speed * t}
    for name, x in deviation.items():
        omega = undamped_modes(ref[name])[0][0]
        zeta, period = log_decrement(t, x / amplitude[name], count=3)
        assert zeta * omega == pytest.approx(DELTA, rel=1e-6), name
        assert period == pytest.approx(2 * math.pi / math.sqrt(omega ** 2 - DELTA ** 2),
                                       rel=5e-8), name


DRAG = {"pipe_axial_drag": 40.0, "pipe_torsional_drag": 0.6, "collar_axial_drag": 90.0,
        "collar_torsional_drag": 1.5, "bit_axial_drag": 2e3, "bit_torsional_drag": 20.0,
        "intrinsic_specific_energy": 50e6, "contact_stress": 50e6}


@pytest.mark.needs_jit  # minutes in pure Python (NUMBA_DISABLE_JIT)
def test_steady_state_with_drag_is_in_static_equilibrium():
    # the hook carries the buoyed weight less the WOB and the whole string's drag at V0; the
    # table drives the TOB and the whole string's drag at Omega0; and the state stays put
    p = make_params(DRAG)
    r = run_point(p, Solver(dt=1e-4, t_end=3.0), Output(stride=50))
    assert r.status == Status.ok
    mass, _ = pipe_section_integrals(p)
    weight = (1 - p.mud_density / p.steel_density) * p.gravity * (mass + p.bit_mass)
    drag_a = DRAG["pipe_axial_drag"] * p.pipe_length + DRAG["collar_axial_drag"] \
        * p.collar_length + DRAG["bit_axial_drag"]
    drag_t = DRAG["pipe_torsional_drag"] * p.pipe_length + DRAG["collar_torsional_drag"] \
        * p.collar_length + DRAG["bit_torsional_drag"]
    _, wob, tob = steady_law(p)
    assert drag_a * p.feed_velocity > 1e5 * 1e-9 * weight and drag_t * p.rotary_speed > 0.3 * tob
    np.testing.assert_allclose(trace(r, "hook_load"), weight - wob - drag_a * p.feed_velocity,
                               rtol=1e-9)
    np.testing.assert_allclose(trace(r, "surface_torque"), tob + drag_t * p.rotary_speed,
                               rtol=1e-9)
    assert np.max(np.abs(trace(r, "bit_axial_velocity") / p.feed_velocity - 1)) < 1e-8
    assert np.max(np.abs(trace(r, "bit_rotary_speed") / p.rotary_speed - 1)) < 1e-8
    assert np.max(np.abs(trace(r, "top_rotary_speed") / p.rotary_speed - 1)) < 1e-8


@pytest.mark.parametrize("where", ["sections", "lumped"])
def test_drag_given_per_section_or_per_node(where):
    # the same drag as a section key or as lumped node values: the same chain, node by node
    p = uniform_bar()
    chain = build_chain(p)
    if where == "lumped":
        q = make_params({"lumped": {
            "node_mass": list(chain.mass), "node_inertia": list(chain.inertia),
            "element_axial_stiffness": list(chain.axial_stiffness),
            "element_torsional_stiffness": list(chain.torsional_stiffness),
            "node_axial_drag": list(chain.axial_drag[:-1]) + [0.0],
            "node_torsional_drag": list(chain.torsional_drag[:-1]) + [0.0]},
            "bit_axial_drag": p.bit_axial_drag, "bit_torsional_drag": p.bit_torsional_drag})
        other = build_chain(q)
    else:
        other = chain
    want = 2 * DELTA * chain.mass
    np.testing.assert_allclose(other.axial_drag, want, rtol=1e-12)
    np.testing.assert_allclose(other.torsional_drag, 2 * DELTA * chain.inertia, rtol=1e-12)


def test_drag_refused_beside_sections_and_out_of_range():
    with pytest.raises(ValueError, match="sections: cannot be combined with pipe_axial_drag"):
        make_params({"sections": [PIPE], "pipe_axial_drag": 1.0})
    with pytest.raises(ValueError, match=r"sections\[0\].axial_drag = -1.0: out of range"):
        make_params({"sections": [dict(PIPE, axial_drag=-1.0)]})
    with pytest.raises(ValueError, match="bit_torsional_drag = -2.0: out of range"):
        make_params({"bit_torsional_drag": -2.0})
