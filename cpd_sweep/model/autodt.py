"""``dt = "auto"``: the largest step whose summaries meet ``solver.tolerance``, from a short pilot.

The pilot runs the same point over ``pilot_time`` seconds (its summaries over the second half;
the run's own window if the whole run is that short) at ``h``, ``h/2`` and ``h/4``, starting
from ``h`` = the stable step (``dt = "stable"``: ``dt_safety`` x the RK4 stability limit, 1/50
of an impact period). :func:`cpd_sweep.model.accuracy.richardson` gives each judged summary's
observed order (1 to 4) and error; the step is the largest meeting the tolerance for all of
them, never above the stable step. When that step lies below the pilot's finest, the pilot is
repeated around it (at most :data:`ROUNDS` times), so the choice rests on measured rather than
extrapolated differences (each round at most 4x finer than the one before). The step is
rounded down to 1, 2, 2.5 or 5 x 10^k s.

What the pilot cannot see: an error that grows over a long run (a torsional oscillation that
takes hundreds of seconds to grow, a chaotic stick-slip cycle). docs/model.md, "Summary error
against dt", has the measured errors of the long runs; a sweep's ``audit_points`` checks them.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from cpd_sweep.model.accuracy import floors, judged, richardson, step_for
from cpd_sweep.model.solver import Output, Status

ROUNDS = 4  # pilots at most
MIN_FRACTION = 2.0 ** -10  # the step never goes below this fraction of the stable step
NICE_MANTISSAS = (1.0, 2.0, 2.5, 5.0)


@dataclass(frozen=True)
class AutoStep:
    """dt [s] chosen; estimate: estimated largest relative summary error at dt (1);
    limiting: the summary that sets it; order: its observed order; pilot_dts: the pilot's
    finest step per round [s]; met: False if the tolerance is not met even at the smallest
    step allowed (``MIN_FRACTION`` of the stable step, then chosen); pilot_steps: RK4 steps
    the pilot took, all rounds (its cost)."""

    dt: float
    estimate: float
    limiting: str
    order: float
    pilot_dts: tuple
    met: bool = True
    pilot_steps: int = 0
    pilot_span: float = 0.0  # [s] simulated by the pilot (each of its runs)
    run_span: float = 0.0  # [s] simulated by the run

    def describe(self, tolerance: float) -> str:
        pilots = ", ".join(f"{h:.3g}" for h in self.pilot_dts)
        text = (f"dt auto: {self.dt:.4g} s for tolerance {tolerance:g}, estimated error "
                f"{self.estimate:.2g} ({self.limiting}, observed order {self.order:.2g}; "
                f"pilot finest steps {pilots} s over {self.pilot_span:g} of "
                f"{self.run_span:g} s)")
        return text if self.met else text + " - tolerance NOT met at the smallest step allowed"

    @property
    def short_pilot(self) -> bool:
        """True if the run goes on well past the pilot (more than twice its span)."""
        return self.run_span > 2.0 * self.pilot_span

    def horizon_warning(self) -> str:
        """What a caller should know when the run is much longer than the pilot."""
        return (f"dt auto: the pilot covered {self.pilot_span:g} s of this {self.run_span:g} s "
                "run; an error that grows after it (a growing oscillation, a change of "
                "regime) is not in the estimate: set solver.pilot_time = t_end, or audit a "
                "sweep (docs/model.md, \"Summary error against dt\")")


def nice_floor(dt: float) -> float:
    """The largest 1, 2, 2.5 or 5 x 10^k [s] at or below ``dt``."""
    exp = math.floor(math.log10(dt))
    for mantissa in reversed(NICE_MANTISSAS):
        value = mantissa * 10.0 ** exp
        if value <= dt * (1 + 1e-12):
            return value
    return 10.0 ** exp


def pilot_solver(solver, start_time: float):
    """The pilot's solver (fixed dt set per run): ``pilot_time`` from the start, summaries
    over its second half; the run's own span and window when the run is no longer."""
    if solver.t_end - start_time <= solver.pilot_time:
        return dataclasses.replace(solver, dt=1.0)
    end = start_time + solver.pilot_time
    return dataclasses.replace(solver, dt=1.0, t_end=end, t_transient=start_time
                               + solver.pilot_time / 2)


def pilot_summaries(run, p, solver, start, h: float) -> tuple:
    """Judged summaries of the pilot at ``h``, ``h/2`` and ``h/4`` (None if one diverged),
    and the steps taken."""
    out, steps = [], 0
    for step in (h, h / 2, h / 4):
        r = run(p, dataclasses.replace(solver, dt=step), Output(stride=0), start)
        steps += r.n_steps
        if r.status != Status.ok:
            return None, steps
        out.append(judged(r.summary, solver.accuracy_summaries))
    return out, steps


def choose_step(run, p, solver, start, stable: float) -> AutoStep:
    """The ``dt = "auto"`` step of one point; ``run`` is ``model.point.run_point``, ``stable``
    [s] the stable step that caps it."""
    pilot = pilot_solver(solver, start.time if start is not None else 0.0)
    floor = stable * MIN_FRACTION
    h, pilots, cost = stable, [], 0
    for _ in range(ROUNDS):
        values, steps = pilot_summaries(run, p, pilot, start, h)
        cost += steps
        if values is None:  # diverged at h: it was not a usable step
            h = max(h / 4, floor)
            continue
        fine = h / 4
        pilots.append(fine)
        order, error = richardson(*values, floor=floors(solver.accuracy_summaries))
        dt = min(stable, step_for(fine, order, error, solver.tolerance))
        if dt >= fine or fine <= floor:
            break
        # next pilot: its finest step at the choice, but at most 4x finer than this one (an
        # extrapolation from differences that did not shrink is not trusted further)
        h = max(4 * dt, fine, 4 * floor)
    else:
        if values is None:
            raise ValueError(f"solver.dt = \"auto\": the pilot diverged at every step down to "
                             f"{h:.3g} s; set a fixed solver.dt")
    met = dt >= floor
    dt = nice_floor(max(dt, floor))
    at_dt = error * (dt / fine) ** order
    worst = int(np.argmax(at_dt))
    start_time = start.time if start is not None else 0.0
    return AutoStep(dt, float(at_dt[worst]), solver.accuracy_summaries[worst],
                    float(order[worst]), tuple(pilots), met, cost,
                    pilot.t_end - start_time, solver.t_end - start_time)
