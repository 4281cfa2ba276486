"""The built start initial_state = "rolling" (issue 11 item 4): an untwisted string turning
rigidly at Omega0, axially the steady state, cutting the steady depth from t = 0."""
import numpy as np
import pytest
from conftest import steady_law, trace

from cpd_sweep.model.chain import build_chain
from cpd_sweep.model.initial import initial_state
from cpd_sweep.model.params import make_params
from cpd_sweep.model.point import run_point
from cpd_sweep.model.solver import Output, Solver

CHEAP = {"element_length": 100.0, "bit_mass": 1000.0, "bit_inertia": 5.0}


def test_rolling_state_vector():
    p = make_params(dict(CHEAP, initial_state="rolling",
                         initial_bit_rotary_speed_perturbation=0.25))
    steady = make_params(CHEAP)
    chain = build_chain(p)
    n = chain.n_nodes
    y, hist = initial_state(p, chain)
    y_s, hist_s = initial_state(steady, chain)
    assert np.array_equal(y[:2 * n], y_s[:2 * n])          # axially the steady state
    assert np.all(y[2 * n:3 * n] == 0.0)                    # untwisted
    assert np.all(y[3 * n:4 * n - 1] == p.rotary_speed)     # rigid rotation at Omega0
    assert y[4 * n - 1] == p.rotary_speed + 0.25            # plus the seed at the bit
    assert hist[0] == 0.0 and hist[1:] == hist_s[1:]        # steady history behind the bit
    with pytest.raises(ValueError, match="'rolling'"):
        make_params({"initial_state": "roling"})


def test_rolling_start_cuts_the_steady_depth_with_no_string_torque():
    p = make_params(dict(CHEAP, initial_state="rolling"))
    dt = 1e-4
    r = run_point(p, Solver(dt=dt, t_end=20 * dt), Output(stride=1))
    d0, wob, tob = steady_law(p)
    assert trace(r, "depth_of_cut")[0] == pytest.approx(d0, rel=1e-12)
    assert trace(r, "torque_on_bit")[0] == pytest.approx(tob, rel=1e-9)
    assert trace(r, "surface_torque")[0] == 0.0
    # nothing holds the bit against the cutting torque: J_b domega/dt = -TOB at t = 0
    w = trace(r, "bit_rotary_speed")
    assert (w[1] - w[0]) / dt == pytest.approx(-tob / p.bit_inertia, rel=1e-3)
