"""growth_rate from the kernel against a closed form (issue 11: "a one-DOF channel with the
other channel imposed").

One node of inertia J on the top-drive spring k and damper c, no bit-rock law, the axial
channel imposed. With phi = theta - Omega0 t the torsional equation (physics/rhs.py)

    J theta'' = k (Omega0 t - theta) + c (Omega0 - theta') + Ft w(2 pi f t)

becomes J phi'' + c phi' + k phi = Ft w(2 pi f t): the free part decays as
exp(-c t / (2 J)) cos(omega_d t + psi), omega_d = sqrt(k / J - (c / 2 J)^2), and so does the bit
speed deviation phi'. With an impact torque the forced part is periodic with the impact period,
which the slow filter (a mean over exactly one impact period) removes, so the envelope still
decays at c / (2 J). Blocks of five periods 2 pi / omega_d make every block the previous one
scaled by exp(-c B / (2 J)), so the fit has no phase error.
"""
import math

import pytest

from cpd_sweep.model.metrics import SUMMARY_NAMES
from cpd_sweep.model.params import make_params
from cpd_sweep.model.point import run_point
from cpd_sweep.model.slow_metrics import GROWTH_BLOCKS, slow_window
from cpd_sweep.model.solver import Output, Solver

J, K, C = 10.0, 1e4, 6.0      # kg m2, N m/rad, N m s/rad


@pytest.mark.parametrize("ft", [0.0, 1000.0])
def test_growth_rate_of_a_damped_one_dof_torsional_channel(ft):
    rate = -C / (2.0 * J)                                   # -0.3 1/s
    omega_d = math.sqrt(K / J - (C / (2.0 * J)) ** 2)
    per_period = 200
    dt = 2.0 * math.pi / omega_d / per_period
    p = make_params({"lumped": {"node_mass": [500.0], "node_inertia": [J],
                                "element_axial_stiffness": [],
                                "element_torsional_stiffness": []},
                     "bit_rock_law": "none", "axial_motion": "imposed",
                     "top_torsional_stiffness": K, "top_torsional_damping": C,
                     "initial_state": "rolling", "initial_bit_rotary_speed_perturbation": 0.5,
                     "torsional_impact_amplitude": ft, "impact_frequency": 20.0})
    m = slow_window(p, dt)
    fill = 0 if m == 0.0 else math.floor(m) + 1
    block = 5 * per_period
    skip = 2
    # window = steps 0 .. n_steps, i.e. n_steps + 1 samples = fill + skip + blocks
    n_steps = fill + skip + GROWTH_BLOCKS * block - 1
    r = run_point(p, Solver(dt=dt, t_end=n_steps * dt), Output(stride=0))
    assert r.n_steps == n_steps
    s = dict(zip(SUMMARY_NAMES, r.summary))
    assert (m > 0) == (ft > 0) and s["S1"] > 0.5 / (2 * p.rotary_speed)
    assert s["growth_rate"] == pytest.approx(rate, rel=1e-3)
    assert s["growth_fit_start"] == pytest.approx((fill + skip) * dt, rel=1e-12)
    assert s["growth_fit_end"] == pytest.approx(n_steps * dt, rel=1e-12)
    if ft > 0:  # the impact ripple stays in the raw S1, not in the slow one
        assert s["S1"] > 1.5 * s["S1_slow"]
