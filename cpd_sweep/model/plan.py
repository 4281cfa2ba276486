"""What a run will take, known before it runs: the string's size, the time step and the step
count. The one face through which the sweep layer sizes, prices and checks points, so that it
never builds chains or solves stability limits itself.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from cpd_sweep.model.chain import build_chain
from cpd_sweep.model.point import history_span, resolve_dt
from cpd_sweep.numerics.history import ring_size


@dataclass(frozen=True)
class PointPlan:
    """n_nodes : nodes of the lumped string (4 state variables each);
    dt : step [s] as ``run_point`` will take it (NaN if not resolved, or rejected);
    n_steps : RK4 steps to ``solver.t_end`` (0 if not resolved);
    error : why ``run_point`` would reject the step ("" if it would not, or not resolved)."""

    n_nodes: int
    dt: float = math.nan
    n_steps: int = 0
    error: str = ""

    @property
    def n_states(self) -> int:
        return 4 * self.n_nodes


def step_count(t_end: float, dt: float) -> int:
    """RK4 steps of ``dt`` [s] to reach ``t_end`` [s] (the kernel's count)."""
    return math.ceil(t_end / dt - 1e-9)


def plan_point(p, solver=None) -> PointPlan:
    """The plan of one run of validated parameters ``p``; with ``solver``, its step resolved as
    ``run_point`` will (the RK4 stability limit from the eigenvalues, memoised per string),
    a rejected step reported in ``error`` rather than raised."""
    chain = build_chain(p)
    if solver is None:
        return PointPlan(chain.n_nodes)
    try:
        dt = resolve_dt(p, chain, solver)
    except ValueError as exc:
        return PointPlan(chain.n_nodes, error=str(exc))
    return PointPlan(chain.n_nodes, dt, step_count(solver.t_end, dt))


def state_size(p, solver, dt: float) -> int:
    """Floats of the final state a run of step ``dt`` [s] saves (``model.state``): four per
    node and four per slot of its delay history ring, plus nine scalars."""
    dphi = solver.history_resolution * p.rotary_speed * dt
    return 4 * build_chain(p).n_nodes + 4 * ring_size(history_span(p, solver), dphi) + 9
