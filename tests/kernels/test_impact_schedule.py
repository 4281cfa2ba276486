"""Impact schedule (issue 11, item 1): the envelope of the CPD amplitudes, and the net impulse a
switched-on sine gives, against the closed form derived in docs/model.md."""
import math

import numpy as np
import pytest

from cpd_sweep.model.params import make_params
from cpd_sweep.model.point import run_point
from cpd_sweep.model.solver import Output, Solver
from cpd_sweep.physics.impact import impact_envelope, impact_load, smoothstep
from cpd_sweep.physics.layout import WAVEFORM_CODES

F, FREQ = 5e3, 20.0
OMEGA = 2 * math.pi * FREQ
PERIOD = 1 / FREQ


def net_impulse(start, ramp, phase):
    """Closed form (docs/model.md): J = F/omega Re[exp(i(omega start + phase)) G(omega ramp)],
    G(k) = int_0^1 g'(x) exp(i k x) dx for the quintic smoothstep g, G(0) = 1."""
    k = OMEGA * ramp
    if k == 0:
        g = 1.0
    else:
        e = np.exp(1j * k)
        g = 60j * (e - 1) / k**3 - 360 * (e + 1) / k**4 - 720j * (e - 1) / k**5
    return F / OMEGA * (np.exp(1j * (OMEGA * start + phase)) * g).real


def _load(t, start, ramp, phase, stop=math.inf):
    return impact_load(F, 0, OMEGA, phase, impact_envelope(t, start, ramp, stop), t)


def quadrature_impulse(start, ramp, phase, t_after):
    """J from the kernel's own load function: the running impulse at ``t_after`` (after the
    ramp) minus its oscillating part -F cos(omega t + phase) / omega; Gauss-Legendre on the
    smooth pieces between the ramp's ends."""
    x, w = np.polynomial.legendre.leggauss(12)
    edges = np.unique(np.concatenate([[start], np.linspace(start, start + ramp, 200),
                                      np.linspace(start + ramp, t_after, 200)]))
    total = 0.0
    for a, b in zip(edges[:-1], edges[1:]):
        ts = 0.5 * (b - a) * x + 0.5 * (a + b)
        total += 0.5 * (b - a) * sum(wi * _load(ti, start, ramp, phase) for ti, wi in zip(ts, w))
    return total + F / OMEGA * math.cos(OMEGA * t_after + phase)


@pytest.mark.parametrize("start, ramp, phase", [
    (0.0, 0.0, 0.0),             # the paper's switch-on: J = F / omega
    (0.0123, 0.0, 0.7),          # abrupt, at another phase
    (0.2, PERIOD, 0.0),          # one period of ramp: 45 / pi^4 of the abrupt impulse
    (0.2, 0.13, 1.3),            # a ramp of 2.6 periods
    (0.1, 5 * PERIOD, 0.0),      # five periods: 7e-4 of the abrupt impulse
])
def test_net_impulse_matches_the_closed_form(start, ramp, phase):
    closed = net_impulse(start, ramp, phase)
    for t_after in (start + ramp + 0.3 * PERIOD, start + ramp + 2.7 * PERIOD):
        assert quadrature_impulse(start, ramp, phase, t_after) == \
            pytest.approx(closed, abs=1e-9 * F / OMEGA)


def test_ramp_removes_the_impulse():
    abrupt = net_impulse(0.0, 0.0, 0.0)
    assert abrupt == pytest.approx(F / OMEGA)
    for k in (1, 2, 5):  # whole periods: G = -720 / (2 pi k)^4 = -45 / (pi k)^4
        assert net_impulse(0.0, k * PERIOD, 0.0) == pytest.approx(-45 / (math.pi * k)**4
                                                                  * abrupt, rel=1e-9)


def test_envelope_shape():
    start, ramp, stop = 1.0, 0.5, 3.0
    env = [impact_envelope(t, start, ramp, stop) for t in (0.0, 0.999, 1.0, 1.25, 1.5, 2.0,
                                                           3.0, 3.25, 3.5, 9.0)]
    assert env == [0.0, 0.0, 0.0, 0.5, 1.0, 1.0, 1.0, 0.5, 0.0, 0.0]
    h = 1e-4  # C2: value, slope and curvature of g vanish / match at both ends
    for x0, y0 in ((0.0, 0.0), (1.0, 1.0)):
        left, mid, right = smoothstep(x0 - h), smoothstep(x0), smoothstep(x0 + h)
        assert mid == y0 and abs(right - left) / (2 * h) < 1e-6
        assert abs(right - 2 * mid + left) / h**2 < 1e-2
    xs = np.linspace(0, 1, 101)
    assert np.all(np.diff([smoothstep(x) for x in xs]) > 0)
    # the defaults leave the load bit for bit the unscheduled one
    for t in (0.0, 1e-4, 0.3, 1e5):
        assert impact_envelope(t, 0.0, 0.0, math.inf) == 1.0
        assert impact_load(F, 0, OMEGA, 0.3, 1.0, t) == F * math.sin(OMEGA * t + 0.3)


@pytest.mark.needs_jit  # minutes in pure Python (NUMBA_DISABLE_JIT)
def test_kernel_gives_the_bit_the_closed_form_impulse():
    """A free bit node (one lumped node, no rock, no gravity, a top spring of 1e-6 N/m): the
    impact changes its velocity by the running impulse over its mass, so after the switch-on
    dv + F cos(omega t + phase) / (m omega) = J / m, for the abrupt and the ramped start; and
    nothing happens before the start. RK4 integrates the load like Simpson's rule; across the
    abrupt switch one stage sees the load and the one before it not, an error of at most
    F dt / (6 m): the step switch is O(dt), the C2 ramp is not."""
    mass, start = 100.0, 0.0173
    base = dict(lumped={"node_mass": [mass], "node_inertia": [1.0],
                        "element_axial_stiffness": [], "element_torsional_stiffness": []},
                bit_rock_law="none", gravity=0.0, top_axial_stiffness=1e-6,
                top_axial_damping=0.0, torsional_motion="imposed", initial_state="rest",
                impact_frequency=FREQ, axial_impact_phase=0.4, impact_start_time=start)
    dt = 1e-4
    solver, output = Solver(dt=dt, t_end=0.6), Output(stride=1)
    still = run_point(make_params(base), solver, output).traces
    for ramp, tol in ((0.0, F * dt / (6 * mass)), (0.13, 1e-6 * F / (mass * OMEGA))):
        r = run_point(make_params(dict(base, axial_impact_amplitude=F, impact_ramp_time=ramp)),
                      solver, output).traces
        t, dv = r[0], r[2] - still[2]
        assert np.all(dv[t < start] == 0.0)
        after = t > start + ramp + 1e-3
        drift = dv[after] + F * np.cos(OMEGA * t[after] + 0.4) / (mass * OMEGA)
        closed = net_impulse(start, ramp, 0.4) / mass
        assert np.max(np.abs(drift - closed)) < tol


def test_stop_before_the_ramp_ends_is_refused():
    with pytest.raises(ValueError, match="params.impact_stop_time = 1.2: must be >= "):
        make_params({"impact_start_time": 1.0, "impact_ramp_time": 0.5,
                     "impact_stop_time": 1.2})


@pytest.mark.parametrize("kind, mean, blows_per_period", [
    ("sine", 0.0, 1), ("rectified_sine", 2 / math.pi, 2), ("half_sine", 1 / math.pi, 1)])
def test_waveforms_are_the_documented_closed_forms(kind, mean, blows_per_period):
    # the module docstring's forms: sin x, |sin x|, max(sin x, 0); their means over a period
    # (0, 2/pi, 1/pi) and the number of blows (maxima of 1) per period
    code = WAVEFORM_CODES[kind]
    x = np.linspace(0.0, 2 * math.pi, 4001)[:-1]
    w = np.array([impact_load(1.0, code, 1.0, 0.0, 1.0, xi) for xi in x])
    forms = {"sine": np.sin(x), "rectified_sine": np.abs(np.sin(x)),
             "half_sine": np.maximum(np.sin(x), 0.0)}
    assert np.array_equal(w, forms[kind])
    assert w.mean() == pytest.approx(mean, abs=1e-6)  # the grid mean: O((pi / 4000)^2)
    assert np.count_nonzero(np.isclose(w, 1.0, rtol=0, atol=1e-7)) == blows_per_period
