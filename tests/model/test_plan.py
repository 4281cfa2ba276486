"""The plan of a run (model.plan, the face the sweep layer prices and checks points through)
against the run itself: the same nodes, step and step count as run_point takes, and the same
refusal of a step above the stability limit."""
import pytest

from cpd_sweep.model.chain import build_chain
from cpd_sweep.model.params import make_params
from cpd_sweep.model.plan import plan_point, step_count
from cpd_sweep.model.point import run_point
from cpd_sweep.model.solver import Output, Solver
from cpd_sweep.model.stability import stability_limit

SOFT = {"intrinsic_specific_energy": 50e6, "contact_stress": 50e6, "element_length": 100.0}


@pytest.mark.parametrize("dt", ["stable", 2e-4])
def test_the_plan_is_what_the_run_takes(dt):
    p, solver = make_params(SOFT), Solver(dt=dt, t_end=0.3)
    plan = plan_point(p, solver)
    run = run_point(p, solver, Output(stride=0))
    assert (plan.n_nodes, plan.dt, plan.n_steps, plan.error) == (run.n_nodes, run.dt,
                                                                 run.n_steps, "")
    assert plan.n_states == 4 * run.n_nodes


def test_a_step_above_the_limit_is_an_error_in_the_plan_and_a_refusal_of_the_run():
    p = make_params(SOFT)
    solver = Solver(dt=3.0 * stability_limit(p, build_chain(p)), t_end=0.3)
    plan = plan_point(p, solver)
    assert plan.error and plan.n_steps == 0
    with pytest.raises(ValueError) as refused:
        run_point(p, solver, Output(stride=0))
    assert str(refused.value) == plan.error


def test_step_count_reaches_t_end_without_a_spurious_extra_step():
    assert step_count(1.0, 1e-4) == 10_000  # 1.0 / 1e-4 = 9999.999999999998 in floating point
    assert step_count(1.0, 3e-4) == 3334
