"""dt = "auto" (model/autodt.py) and its error estimate (model/accuracy.py): the Richardson
estimate against errors known exactly (a synthetic power law and the linear chain's RK4 error
from the matrix exponential), the chosen step checked against an independent dt/4 reference,
and the tolerance's validation."""
import dataclasses
import math

import numpy as np
import pytest
from test_convergence import exact_linear_solution

from cpd_sweep.config import make_solver
from cpd_sweep.model.accuracy import (
    ACCURACY_SUMMARIES,
    judged,
    relative_error,
    richardson,
    step_for,
)
from cpd_sweep.model.autodt import nice_floor
from cpd_sweep.model.chain import build_chain
from cpd_sweep.model.params import make_params
from cpd_sweep.model.point import resolve_dt, run_point
from cpd_sweep.model.solver import Output, Solver, check_solver
from cpd_sweep.run import simulate

FLOOR = np.array([1e-300])  # absolute errors of a quantity of order 1


@pytest.mark.parametrize("order", [4.0, 2.0, 1.0])
def test_richardson_recovers_a_power_law_error_exactly(order):
    exact, c, h = 3.0, 0.7, 0.1
    coarse, middle, fine = (np.array([exact + c * step ** order]) for step in (h, h / 2, h / 4))
    got_order, error = richardson(coarse, middle, fine, FLOOR)
    assert got_order[0] == pytest.approx(order, rel=1e-9)
    assert error[0] == pytest.approx(c * (h / 4) ** order / fine[0], rel=1e-9)
    # the step meeting a tolerance of a tenth of that error
    dt = step_for(h / 4, got_order, error, error[0] / 10)
    assert dt == pytest.approx(h / 4 * 10 ** (-1 / order), rel=1e-9)


def test_richardson_trusts_no_extrapolation_where_the_differences_grow():
    order, error = richardson(np.array([1.0]), np.array([1.01]), np.array([0.98]), FLOOR)
    assert order[0] == 1.0
    assert error[0] == pytest.approx(0.03 / 0.98)  # the larger difference, unreduced


@pytest.mark.needs_jit  # pilots of many runs: minutes in pure Python
def test_richardson_estimates_the_rk4_error_of_the_linear_chain():
    # bit law off: the chain is linear, its exact solution is the matrix exponential
    # (test_convergence.exact_linear_solution), so the error of each step is known exactly.
    # The quantity: the bit speeds at t_end (no sampling of a window, pure RK4 error).
    p = make_params({"bit_rock_law": "none", "element_length": 200.0, "impact_frequency": 7.0,
                     "axial_impact_amplitude": 2e3, "torsional_impact_amplitude": 300.0,
                     "initial_bit_axial_velocity_perturbation": 0.01,
                     "initial_bit_rotary_speed_perturbation": 1.0})
    t_end, h = 1.0, 2e-3
    v_exact, w_exact = exact_linear_solution(p, np.array([t_end]))
    exact = np.array([v_exact[0], w_exact[0]])
    values = []
    for dt in (h, h / 2, h / 4):
        r = run_point(p, Solver(dt=dt, t_end=t_end), Output(stride=round(t_end / dt)))
        values.append(r.traces[[2, 5], -1])  # bit_axial_velocity, bit_rotary_speed at t_end
    floor = np.array([1e-300, 1e-300])
    order, estimate = richardson(*values, floor)
    known = relative_error(values[-1], exact, floor)
    assert np.all((3.5 < order) & (order <= 4.0)), order
    assert np.all(np.abs(estimate / known - 1) < 0.1), (estimate, known)


@pytest.mark.needs_jit  # pilots of many runs: minutes in pure Python
def test_the_chosen_step_meets_the_tolerance_against_a_finer_reference():
    # steady cutting (soft rock, impacts too small to switch anything, as the smooth delay
    # problem of test_convergence); the pilot covers 0-1 s, the run's window is 2-4 s, and
    # the reference at dt/4 is an independent run
    p = make_params({"intrinsic_specific_energy": 50e6, "contact_stress": 50e6,
                     "axial_impact_amplitude": 1e3, "torsional_impact_amplitude": 100.0,
                     "impact_frequency": 9.0})
    tolerance = 1e-4  # 1e-3 is met by the stable step already: the cap would decide
    solver = Solver(dt="auto", tolerance=tolerance, t_end=4.0, t_transient=2.0, pilot_time=1.0)
    r = run_point(p, solver, Output(stride=0))
    stable = resolve_dt(p, build_chain(p), Solver(dt="stable", t_end=4.0))
    assert r.step_choice is not None and r.step_choice.met
    assert any("the pilot covered 1 s of this 4 s run" in w for w in r.warnings), r.warnings
    assert r.dt == r.step_choice.dt <= stable
    assert r.dt < stable  # the tolerance, not the cap, set it: the check below means something
    ref = run_point(p, Solver(dt=r.dt / 4, t_end=4.0, t_transient=2.0), Output(stride=0))
    err = relative_error(judged(r.summary), judged(ref.summary))
    assert np.max(err) <= tolerance, dict(zip(ACCURACY_SUMMARIES, err))
    # and the estimate is of the right size: the measured error is not 3x above it
    assert np.max(err) <= r.step_choice.estimate * 3


@pytest.mark.needs_jit  # pilots of many runs: minutes in pure Python
def test_the_choice_is_recorded_in_the_results_and_a_fixed_step_adds_nothing():
    p = {"bit_rock_law": "none", "element_length": 200.0}
    auto = simulate(p, Solver(dt="auto", t_end=1.0, pilot_time=0.5), Output(stride=0))
    assert auto["time_step"].attrs["units"] == "s"
    assert float(auto["time_step"]) == auto.attrs["dt"]
    est = auto["time_step_error_estimate"]
    assert est.attrs["units"] == "1" and est.attrs["tolerance"] == 0.01
    assert est.attrs["limiting_summary"] in ACCURACY_SUMMARIES and float(est) <= 0.01
    assert auto.attrs["warnings"] == ""  # the pilot spans half the run: no horizon warning
    fixed = simulate(p, Solver(dt=1e-3, t_end=0.1), Output(stride=0))
    assert "time_step" not in fixed and "time_step_error_estimate" not in fixed


@pytest.mark.parametrize("bad", [0.0, -0.01, 1e-7, 0.6, math.nan, math.inf, "1%", True])
def test_a_bad_tolerance_is_refused_naming_the_key_and_the_range(bad):
    with pytest.raises(ValueError, match=r"solver\.tolerance = .*(allowed \[1e-06, 0\.5\]"
                       r"|must be a finite number)"):
        check_solver(Solver(dt="auto", tolerance=bad))
    with pytest.raises(ValueError, match=r"solver\.tolerance"):
        make_solver({"dt": "auto", "tolerance": bad})


@pytest.mark.parametrize("bad", [0.0, -1.0, 1e5])
def test_a_bad_pilot_time_is_refused(bad):
    with pytest.raises(ValueError, match=r"solver\.pilot_time = .*allowed \[0\.001, 10000\] s"):
        check_solver(Solver(dt="auto", pilot_time=bad))


def test_an_unknown_step_name_lists_the_allowed_ones():
    with pytest.raises(ValueError, match=r"solver\.dt = 'fine'.*\"auto\" or \"stable\""):
        check_solver(Solver(dt="fine"))


@pytest.mark.parametrize("dt, nice", [(3.7e-4, 2.5e-4), (1e-3, 1e-3), (9.99e-5, 5e-5),
                                      (2.2e-3, 2e-3), (5.5e-6, 5e-6)])
def test_the_step_is_rounded_down_to_a_readable_value(dt, nice):
    assert nice_floor(dt) == pytest.approx(nice, rel=1e-12)


def test_the_judged_summaries_can_be_chosen_and_bad_names_are_refused():
    assert make_solver({"dt": "auto", "accuracy_summaries": ["Sa", "S1"]}).accuracy_summaries \
        == ("Sa", "S1")
    for bad in (["Sb"], [], ["Sa", "Sa"], "Sa", ["rop_m_per_h"]):
        with pytest.raises(ValueError, match=r"solver\.accuracy_summaries = .*names from: Sa, "
                           r"S1, S2"):
            make_solver({"dt": "auto", "accuracy_summaries": bad})


@pytest.mark.needs_jit  # pilots of many runs: minutes in pure Python
def test_judging_fewer_summaries_allows_a_step_no_smaller():
    p = make_params({"intrinsic_specific_energy": 50e6, "contact_stress": 50e6,
                     "axial_impact_amplitude": 1e3, "torsional_impact_amplitude": 100.0,
                     "impact_frequency": 9.0})
    base = Solver(dt="auto", tolerance=1e-4, t_end=2.0, t_transient=1.0, pilot_time=1.0)
    every = run_point(p, base, Output(stride=0)).step_choice
    speed = run_point(p, dataclasses.replace(base, accuracy_summaries=("bit_speed_max",)),
                      Output(stride=0)).step_choice
    assert speed.limiting == "bit_speed_max" and every.limiting != "bit_speed_max"
    assert speed.dt > every.dt
