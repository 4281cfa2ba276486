"""Whole-kernel physics against independent results: statics, steady drilling, free vibration,
the delay under uniform rotation, and linear superposition."""
import math

import numpy as np
import pytest
from conftest import pipe_section_integrals, steady_law, trace

from cpd_sweep.model.chain import build_chain
from cpd_sweep.model.params import make_params
from cpd_sweep.model.point import run_point
from cpd_sweep.model.solver import Output, Solver, Status

SOFT = {"intrinsic_specific_energy": 50e6, "contact_stress": 50e6}


def buoyed_weight(p):
    mass, _ = pipe_section_integrals(p)
    return (1 - p.mud_density / p.steel_density) * p.gravity * (mass + p.bit_mass)


@pytest.mark.parametrize("start", ["steady", "rest", "rolling"])
def test_static_equilibrium_hook_load(start):
    p = make_params(dict(SOFT, initial_state=start))
    r = run_point(p, Solver(t_end=0.01), Output(stride=1))
    _, wob, _ = steady_law(p)
    assert trace(r, "weight_on_bit")[0] == pytest.approx(wob, rel=1e-12)
    # at rest the hook already moves at V0, so its damper adds -c0a V0 to the spring force
    damper = 0.0 if start != "rest" else -p.top_axial_damping * p.feed_velocity
    assert trace(r, "hook_load")[0] == pytest.approx(buoyed_weight(p) - wob + damper, rel=1e-9)
    if start == "rest":  # the bit sits still on bottom: no net force on it
        m_b = p.bit_mass
        assert abs(trace(r, "bit_axial_acceleration")[0]) < 1e-9 * wob / m_b
        assert trace(r, "bit_rotary_speed")[0] == 0.0


@pytest.mark.needs_jit  # minutes in pure Python (NUMBA_DISABLE_JIT)
@pytest.mark.parametrize("rule", ["previous_blade", "deepest_cut"])
def test_steady_state_is_a_fixed_point(rule):
    p = make_params(dict(SOFT, delay_rule=rule))
    r = run_point(p, Solver(dt=1e-4, t_end=10.0), Output(stride=50))
    assert r.status == Status.ok
    assert np.max(np.abs(trace(r, "bit_axial_velocity") / p.feed_velocity - 1)) < 1e-8
    assert np.max(np.abs(trace(r, "bit_rotary_speed") / p.rotary_speed - 1)) < 1e-8
    d, wob, tob = steady_law(p)
    assert np.allclose(trace(r, "depth_of_cut"), d, rtol=1e-6)
    assert np.allclose(trace(r, "surface_torque"), tob, rtol=1e-6)


@pytest.mark.needs_jit  # minutes in pure Python (NUMBA_DISABLE_JIT)
def test_uniform_rotation_delay_and_depth_of_cut():
    # both channels imposed: the bit drills at exactly V0 and Omega0
    for speed in (5.0, 12.566, 30.0):
        p = make_params(dict(SOFT, axial_motion="imposed", torsional_motion="imposed",
                             rotary_speed=speed, blade_count=4))
        r = run_point(p, Solver(dt=1e-4, t_end=1.0), Output(stride=100))
        tau = 2 * math.pi / (4 * speed)
        assert np.allclose(trace(r, "delay"), tau, rtol=1e-9)
        assert np.allclose(trace(r, "depth_of_cut"), p.feed_velocity * tau, rtol=1e-9)


@pytest.mark.needs_jit  # minutes in pure Python (NUMBA_DISABLE_JIT)
def test_rest_start_with_imposed_rotation_cuts_the_flat_bottom():
    # from rest on a flat bottom: d = d0 (the initial indentation) plus the advance since t = 0
    # until the previous blade's path exists (t > tau), then the steady V0 tau
    p = make_params(dict(SOFT, axial_motion="imposed", torsional_motion="imposed",
                         initial_state="rest"))
    r = run_point(p, Solver(dt=1e-4, t_end=0.5), Output(stride=10))
    t, d = trace(r, "time"), trace(r, "depth_of_cut")
    tau = 2 * math.pi / (p.blade_count * p.rotary_speed)
    d0 = p.feed_velocity * tau
    early, late = t < tau - 1e-3, t > tau + 1e-3
    assert np.allclose(d[early], d0 + p.feed_velocity * t[early], rtol=1e-9)
    assert np.allclose(d[late], d0, rtol=1e-9)


@pytest.mark.needs_jit  # minutes in pure Python (NUMBA_DISABLE_JIT)
@pytest.mark.parametrize("channel", ["axial", "torsional"])
def test_one_dof_free_vibration_period(channel):
    m, j, k0a, k0t = 500.0, 2.0, 2e6, 4e3
    p = make_params({"lumped": {"node_mass": [m], "node_inertia": [j],
                                "element_axial_stiffness": [], "element_torsional_stiffness": []},
                     "bit_rock_law": "none", "top_axial_stiffness": k0a, "top_axial_damping": 0.0,
                     "top_torsional_stiffness": k0t, "top_torsional_damping": 0.0,
                     "initial_bit_axial_velocity_perturbation": 0.01,
                     "initial_bit_rotary_speed_perturbation": 0.5})
    r = run_point(p, Solver(dt=2e-4, t_end=5.0), Output(stride=1))
    t = trace(r, "time")
    x = trace(r, "bit_axial_velocity") - p.feed_velocity if channel == "axial" \
        else trace(r, "bit_rotary_speed") - p.rotary_speed
    omega = math.sqrt(k0a / m) if channel == "axial" else math.sqrt(k0t / j)
    i = np.flatnonzero((x[:-1] > 0) & (x[1:] <= 0))  # downward zero crossings, interpolated
    crossings = t[i] + x[i] / (x[i] - x[i + 1]) * (t[i + 1] - t[i])
    period = np.mean(np.diff(crossings))
    assert period == pytest.approx(2 * math.pi / omega, rel=2e-5)
    amp = 0.01 if channel == "axial" else 0.5  # undamped: the amplitude is conserved
    assert np.max(np.abs(x)) == pytest.approx(amp, rel=1e-4)


@pytest.mark.needs_jit  # minutes in pure Python (NUMBA_DISABLE_JIT)
def test_linear_superposition_without_bit_law():
    base = {"bit_rock_law": "none", "element_length": 100.0, "impact_frequency": 13.0}
    runs = {}
    for fa, ft in ((0, 0), (4e3, 0), (0, 600.0), (4e3, 600.0), (8e3, 0)):
        p = make_params(dict(base, axial_impact_amplitude=fa, torsional_impact_amplitude=ft))
        runs[fa, ft] = run_point(p, Solver(dt=2e-4, t_end=3.0), Output(stride=5)).traces
    zero = runs[0, 0]
    both = runs[4e3, 600.0] - zero
    parts = (runs[4e3, 0] - zero) + (runs[0, 600.0] - zero)
    for name in ("bit_axial_velocity", "bit_rotary_speed", "hook_load", "surface_torque"):
        from cpd_sweep.physics.layout import TRACE_NAMES
        i = TRACE_NAMES.index(name)
        scale = np.max(np.abs(both[i]))
        assert scale > 0
        assert np.max(np.abs(both[i] - parts[i])) < 1e-9 * scale
    i = TRACE_NAMES.index("bit_axial_velocity")
    double = runs[8e3, 0][i] - zero[i]
    assert np.max(np.abs(double - 2 * (runs[4e3, 0][i] - zero[i]))) < 1e-9 * np.max(abs(double))


def test_imposed_channels_move_the_bit_at_v0_and_omega0_on_a_short_string():
    # The pure-Python twin of test_uniform_rotation_delay_and_depth_of_cut (a 5-node string,
    # 0.3 s), so that the imposed-channel branches of the right-hand side are also covered by
    # the NUMBA_DISABLE_JIT run (tests/coverage): velocities exactly V0 and Omega0 throughout.
    speed = 30.0
    p = make_params(dict(SOFT, axial_motion="imposed", torsional_motion="imposed",
                         rotary_speed=speed, blade_count=4, pipe_length=100.0,
                         collar_length=0.0))
    r = run_point(p, Solver(dt=1e-4, t_end=0.3), Output(stride=50))
    assert np.all(trace(r, "bit_axial_velocity") == p.feed_velocity)
    assert np.all(trace(r, "bit_rotary_speed") == speed)
    tau = 2 * math.pi / (4 * speed)
    assert np.allclose(trace(r, "delay"), tau, rtol=1e-9)
    assert np.allclose(trace(r, "depth_of_cut"), p.feed_velocity * tau, rtol=1e-9)


def test_static_equilibrium_of_a_one_node_string():
    # the one-node branch of the chain (bit = string, held by the top drive alone): at the
    # steady start the top spring carries the buoyed weight less the WOB, and the node does not
    # accelerate (a cheap run, so the NUMBA_DISABLE_JIT coverage run reaches this branch too)
    m, j = 2000.0, 5.0
    p = make_params(dict(SOFT, lumped={"node_mass": [m], "node_inertia": [j],
                                       "element_axial_stiffness": [],
                                       "element_torsional_stiffness": []}))
    r = run_point(p, Solver(dt=1e-4, t_end=0.01), Output(stride=1))
    _, wob, _ = steady_law(p)
    weight = (1 - p.mud_density / p.steel_density) * p.gravity * m
    assert trace(r, "hook_load")[0] == pytest.approx(weight - wob, rel=1e-9)
    assert abs(trace(r, "bit_axial_acceleration")[0]) < 1e-9 * wob / m
