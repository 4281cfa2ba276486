"""The Python face of the kernels: validate, build the chain and initial state, allocate, call
:func:`cpd_sweep.kernels.integrate`, and name the outputs. One run is :func:`run_point`; the
sweep calls the same function for every grid point.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from cpd_sweep import kernels
from cpd_sweep.model.autodt import AutoStep, choose_step
from cpd_sweep.model.chain import Chain, build_chain, buoyancy_factor
from cpd_sweep.model.chatter import chatter_warning
from cpd_sweep.model.initial import initial_state
from cpd_sweep.model.massless import check_bit_model
from cpd_sweep.model.metrics import SUMMARY_NAMES
from cpd_sweep.model.options import has_drag
from cpd_sweep.model.solver import (
    Output,
    Solver,
    Status,
    check_output,
    check_solver,
    check_steps,
    chosen_step,
)
from cpd_sweep.model.stability import stability_limit
from cpd_sweep.model.state import (
    State,
    check_compatible,
    continued_time,
    final_state,
    steps_between,
)
from cpd_sweep.numerics.accumulate import acc_length
from cpd_sweep.numerics.history import M_OUT_OF_RANGE, history_init, ring_size
from cpd_sweep.numerics.slow import slow_samples
from cpd_sweep.physics.layout import (
    AXIAL_CONTACT_CODES,
    BIT_MODEL_CODES,
    CONTACT_CODES,
    LAW_CODES,
    MOTION_CODES,
    N_CHAIN_ROWS,
    N_TRACES,
    ROW_C_AXIAL,
    ROW_C_TORSION,
    ROW_DRAG_AXIAL,
    ROW_DRAG_TORSION,
    ROW_INV_INERTIA,
    ROW_INV_MASS,
    ROW_K_AXIAL,
    ROW_K_TORSION,
    ROW_WEIGHT,
    RUN_DTYPE,
    STATIC_FRICTION_CODES,
    WAVEFORM_CODES,
)

REVERSAL_RATE = SUMMARY_NAMES.index("bit_axial_reversal_rate")


@dataclass
class RunResult:
    """Everything one run returns: traces (N_TRACES, n_out), summary (N_SUMMARY,), status."""

    traces: np.ndarray
    summary: np.ndarray
    status: Status
    dt: float
    n_steps: int
    history_out_of_range: int
    n_nodes: int
    final_state: State | None = None  # what a later run can start from (``state``)
    warnings: tuple = ()  # what a caller should know of an ok run (``model.chatter``)
    step_choice: AutoStep | None = None  # how ``dt = "auto"`` chose dt (else None)


def auto_warnings(choice: AutoStep | None, solver: Solver) -> tuple:
    """The warnings of a ``dt = "auto"`` choice: tolerance not met, a pilot much shorter than
    the run."""
    if choice is None:
        return ()
    return (((choice.describe(solver.tolerance),) if not choice.met else ())
            + ((choice.horizon_warning(),) if choice.short_pilot else ()))


def chain_table(p, chain: Chain) -> np.ndarray:
    """The kernel's (N_CHAIN_ROWS, n) chain table (layout in ``physics.layout``)."""
    n = chain.n_nodes
    tab = np.zeros((N_CHAIN_ROWS, n))
    # a massless bit's node (model.massless): 0, its own balance is solved in physics.massless
    tab[ROW_INV_MASS] = np.divide(1.0, chain.mass, out=np.zeros(n), where=chain.mass > 0)
    tab[ROW_INV_INERTIA] = np.divide(1.0, chain.inertia, out=np.zeros(n), where=chain.inertia > 0)
    tab[ROW_K_AXIAL, :n - 1] = chain.axial_stiffness
    tab[ROW_K_TORSION, :n - 1] = chain.torsional_stiffness
    tab[ROW_C_AXIAL, :n - 1] = chain.axial_damping
    tab[ROW_C_TORSION, :n - 1] = chain.torsional_damping
    tab[ROW_WEIGHT] = buoyancy_factor(p) * p.gravity * chain.mass
    tab[ROW_DRAG_AXIAL] = chain.axial_drag
    tab[ROW_DRAG_TORSION] = chain.torsional_drag
    return tab


def resolve_dt(p, chain: Chain, solver: Solver) -> float:
    """The step [s]: checked against the RK4 stability limit, or chosen from it (for
    ``dt = "auto"`` the "stable" step, the cap of the pilot's choice)."""
    limit = stability_limit(p, chain)
    if chosen_step(solver.dt):
        dt = solver.dt_safety * limit
        if p.impact_frequency > 0 and (p.axial_impact_amplitude > 0
                                       or p.torsional_impact_amplitude > 0):
            dt = min(dt, 1.0 / (50.0 * p.impact_frequency))
        dt = min(dt, solver.t_end / 10.0)
    else:
        dt = float(solver.dt)
        if dt > limit:
            raise ValueError(f"solver.dt = {dt!r} s: above the RK4 stability limit "
                             f"{limit:.4g} s of this string; allowed (0, {limit:.4g}] s "
                             "(or dt = \"stable\")")
    tau0 = 2.0 * math.pi / (p.blade_count * p.rotary_speed)
    if dt > tau0 / 4.0:
        raise ValueError(f"solver.dt = {dt!r} s: must resolve the blade-passing delay "
                         f"2 pi / (N Omega0) = {tau0:.4g} s; allowed (0, {tau0 / 4:.4g}] s")
    check_steps(solver.t_end, dt)
    return dt


def run_record(p, dt: float, solver: Solver, output: Output, t0: float = 0.0,
               step0: int = 0) -> np.ndarray:
    """The kernel's run record (a 1-element recarray of ``RUN_DTYPE``); the kernel's step
    ``k`` is at ``t0 + (step0 + k) dt`` (a fresh run: 0, 0)."""
    rec = np.zeros(1, RUN_DTYPE).view(np.recarray)
    values = dict(
        V0=p.feed_velocity, Omega0=p.rotary_speed, k0a=p.top_axial_stiffness,
        c0a=p.top_axial_damping, k0t=p.top_torsional_stiffness, c0t=p.top_torsional_damping,
        eps=p.intrinsic_specific_energy, sigma=p.contact_stress, a=p.bit_radius,
        N=float(p.blade_count), zeta=p.cutter_inclination, wear=p.wear_flat_length,
        mu=p.friction_coefficient, gamma=p.bit_geometry_factor, Fa=p.axial_impact_amplitude,
        Ft=p.torsional_impact_amplitude, omega_impact=2.0 * math.pi * p.impact_frequency,
        phase_a=p.axial_impact_phase, phase_t=p.torsional_impact_phase,
        impact_start=p.impact_start_time, impact_ramp=p.impact_ramp_time,
        impact_stop=p.impact_stop_time,
        waveform=WAVEFORM_CODES[p.impact_waveform], law=LAW_CODES[p.bit_rock_law],
        axial_imposed=MOTION_CODES[p.axial_motion],
        torsional_imposed=MOTION_CODES[p.torsional_motion], t0=t0, step0=step0, dt=dt,
        n_steps=steps_between(t0, step0, dt, solver.t_end), stride=output.stride,
        n_transient=steps_between(t0, step0, dt, solver.t_transient),
        stick_threshold=p.stick_threshold,
        passes=p.deepest_cut_passes if p.delay_rule == "deepest_cut" else 1,
        drag=int(has_drag(p)), contact=CONTACT_CODES[p.contact_switch],
        stick=STATIC_FRICTION_CODES[p.static_friction], stick_speed=p.static_friction_speed,
        static_ratio=p.static_friction_ratio, axial_set=AXIAL_CONTACT_CODES[p.axial_contact],
        massless=BIT_MODEL_CODES[p.bit_model])
    for key, val in values.items():
        rec[key] = val
    return rec


def trace_count(step0: int, n_steps: int, stride: int) -> int:
    """Trace samples of a run: the steps ``step0 .. step0 + n_steps`` that are multiples of
    ``stride`` (counted on the continued step axis, so a restart samples the long run's
    instants)."""
    if stride <= 0:
        return 0
    return (step0 + n_steps) // stride - (step0 + stride - 1) // stride + 1


def history_span(p, solver: Solver) -> float:
    """Angle [rad] the delay history ring must span behind the front: ``history_sectors``
    blade sectors, and at least ``passes + 1`` for ``delay_rule = "deepest_cut"``."""
    passes = p.deepest_cut_passes if p.delay_rule == "deepest_cut" else 1
    return max(solver.history_sectors, passes + 1.0) * 2.0 * math.pi / p.blade_count


def check_start(p, solver: Solver, start: State | None, n_nodes: int | None = None) -> None:
    """Raise ValueError if ``start`` (a saved state) cannot start this run, or if
    ``p.initial_state = "file"`` and ``start`` do not go together."""
    if (p.initial_state == "file") != (start is not None):
        raise ValueError("params.initial_state = \"file\" and a start state go together: "
                         + ("name the file ([initial] from_file, or simulate(initial=...))"
                            if start is None else f"got a start state with initial_state = "
                            f"{p.initial_state!r}"))
    if start is None:
        return
    check_compatible(start, n_nodes or build_chain(p).n_nodes, history_span(p, solver))
    if not solver.t_end > start.time:
        raise ValueError(f"solver.t_end = {solver.t_end!r} s: must be after the start "
                         f"state's time {start.time!r} s (from {start.source}); t_end is "
                         "on the continued time axis")


PROGRESS_SLICE_S = 5.0  # s of simulated time per kernel call when progress is reported


def run_point(p, solver: Solver = Solver(), output: Output = Output(),
              start: State | None = None, progress=None) -> RunResult:
    """Simulate one parameter set; never raises for a run that goes non-finite (status).

    ``start``: the saved state to start from, required by ``p.initial_state = "file"`` (and
    only then); the run continues its time axis to ``solver.t_end``. ``progress``: called as
    ``progress(t, t_end)`` [s, simulated] after every PROGRESS_SLICE_S of simulated time (the
    kernel then runs in slices: the same result, bit for bit)."""
    check_solver(solver)
    check_output(output)
    chain = build_chain(p)
    n = chain.n_nodes
    check_bit_model(p, chain)
    check_start(p, solver, start, n)
    dt, choice = resolve_dt(p, chain, solver), None
    if solver.dt == "auto":
        choice = choose_step(run_point, p, solver, start, dt)
        dt = choice.dt
    dphi = solver.history_resolution * p.rotary_speed * dt
    meta = np.zeros(4)
    if start is None:
        t0, step0 = 0.0, 0
        y, (theta_ref, u_ref, du_dphi, t_ref, dt_dphi) = initial_state(p, chain)
        hist = np.zeros((4, ring_size(history_span(p, solver), dphi)))
        history_init(hist, meta, dphi, y[3 * n - 1], theta_ref, u_ref, du_dphi, t_ref,
                     dt_dphi)
    else:
        t0, step0 = continued_time(start, dt)
        y, hist = start.y.copy(), start.hist.copy()
        meta[:3] = start.meta
    rec = run_record(p, dt, solver, output, t0, step0)
    n_steps = int(rec.n_steps[0])
    traces = np.full((N_TRACES, trace_count(step0, n_steps, output.stride)), np.nan)
    summary = np.full(len(SUMMARY_NAMES), np.nan)
    work = np.zeros(kernels.work_shape(n))
    acc = np.zeros(acc_length(slow_samples(rec.omega_impact[0], rec.Fa[0], rec.Ft[0], dt)))
    table, stop = chain_table(p, chain), n_steps + 1
    size = stop if progress is None else max(1, math.ceil(PROGRESS_SLICE_S / dt))
    status, first = 0, 0
    while first < stop and status == 0:
        last = min(first + size, stop)
        status = kernels.integrate(rec[0], table, y, hist, meta, work, traces, acc, summary,
                                   first, last)
        first = last
        if progress is not None:
            progress(t0 + (step0 + min(last, n_steps)) * dt, solver.t_end)
    chatter = chatter_warning(p, chain, dt, summary[REVERSAL_RATE])
    warnings = ((chatter,) if chatter else ()) + auto_warnings(choice, solver)
    return RunResult(traces, summary, Status(status), dt, n_steps, int(meta[M_OUT_OF_RANGE]), n,
                     final_state(y, hist, meta, t0, step0 + n_steps, dt), warnings, choice)
