"""What a caller asks of a run and what it gets back: time-integration settings, output choices
and the run status.
"""
from __future__ import annotations

import enum
import math
from dataclasses import dataclass

from cpd_sweep import kernels
from cpd_sweep.model.accuracy import ACCURACY_SUMMARIES


class Status(enum.IntEnum):
    """Outcome of one run (the kernel's status codes)."""

    ok = kernels.STATUS_OK
    non_finite = kernels.STATUS_NON_FINITE


@dataclass(frozen=True)
class Solver:
    """Time-integration settings.

    dt : float [s], "stable" (``dt_safety`` times the RK4 stability limit of the linearised
        string, and at most 1/50 of the impact period when impacts are on) or "auto" (the
        largest step, at most the "stable" one, whose summaries meet ``tolerance`` in a
        pilot of ``pilot_time``; ``model.autodt``)
    tolerance : relative error of the summaries [1] that ``dt = "auto"`` aims at (judged as
        in ``model.accuracy``); accuracy_summaries : the summaries it judges (default all of
        ``model.accuracy.ACCURACY_SUMMARIES``); pilot_time : [s] simulated by each pilot run
    t_end : float [s], end of the run and t_transient : float [s], start of the analysis
        window, both on the run's time axis (which a run started from a saved state continues
        from the saved time)
    history_resolution : grid spacing of the delay history in units of ``Omega0 * dt``
    history_sectors : angle span of the history ring in blade sectors ``2 pi / N``; backward
        rotation deeper than ``(history_sectors - 1)`` sectors is clamped (counted)
    """

    dt: float | str = 1e-4
    t_end: float = 30.0
    t_transient: float = 0.0
    dt_safety: float = 0.5
    tolerance: float = 0.01
    pilot_time: float = 10.0
    accuracy_summaries: tuple = ACCURACY_SUMMARIES
    history_resolution: float = 1.0
    history_sectors: float = 2.0


@dataclass(frozen=True)
class Output:
    """What to keep: traces every ``stride`` steps (``stride = 0``: summaries only)."""

    stride: int = 10


#: the names a step may have instead of a number
CHOSEN_STEPS = ("auto", "stable")
TOLERANCE_RANGE = (1e-6, 0.5)  # allowed relative tolerances of dt = "auto"
PILOT_RANGE = (1e-3, 1e4)  # s, allowed pilot_time


def chosen_step(dt) -> bool:
    """True if the step is chosen per run ("auto" or "stable"), not a fixed number."""
    return isinstance(dt, str) and dt in CHOSEN_STEPS


# Steps of one run at most: the kernel counts steps in int64, and 2**53 keeps t_end / dt exact
MAX_STEPS = 2 ** 53


def _number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def check_steps(t_end: float, dt: float, key: str = "solver.t_end") -> None:
    """Raise ValueError if ``t_end / dt`` steps is more than :data:`MAX_STEPS`."""
    if t_end / dt > MAX_STEPS:
        raise ValueError(f"{key} = {t_end!r} s: t_end / dt = {t_end / dt:.3g} steps at dt = "
                         f"{dt:.3g} s, more than the {MAX_STEPS:.3g} a run can count")


def check_solver(solver: Solver) -> None:
    """Raise ValueError naming the key for impossible solver settings."""
    if not (_number(solver.dt) and 0 < solver.dt < math.inf) and not chosen_step(solver.dt):
        raise ValueError(f"solver.dt = {solver.dt!r}: must be a finite step > 0 s, \"auto\" "
                         "or \"stable\"")
    for name in ("t_end", "t_transient", "dt_safety", "history_resolution", "history_sectors",
                 "tolerance", "pilot_time"):
        value = getattr(solver, name)
        if not _number(value) or not math.isfinite(value):
            raise ValueError(f"solver.{name} = {value!r}: must be a finite number")
    if not solver.t_end > 0:
        raise ValueError(f"solver.t_end = {solver.t_end!r}: must be > 0 s")
    if not 0 <= solver.t_transient < solver.t_end:
        raise ValueError(f"solver.t_transient = {solver.t_transient!r}: must be in "
                         f"[0, t_end = {solver.t_end!r}) s")
    if not 0 < solver.dt_safety <= 1:
        raise ValueError(f"solver.dt_safety = {solver.dt_safety!r}: allowed (0, 1]")
    low, high = TOLERANCE_RANGE
    if not low <= solver.tolerance <= high:
        raise ValueError(f"solver.tolerance = {solver.tolerance!r}: relative error of the "
                         f"summaries, allowed [{low:g}, {high:g}] (0.01 = 1 %)")
    low, high = PILOT_RANGE
    if not low <= solver.pilot_time <= high:
        raise ValueError(f"solver.pilot_time = {solver.pilot_time!r}: allowed [{low:g}, "
                         f"{high:g}] s")
    names = solver.accuracy_summaries
    if (not isinstance(names, (tuple, list)) or not names
            or not all(isinstance(n, str) and n in ACCURACY_SUMMARIES for n in names)
            or len(set(names)) != len(names)):
        raise ValueError(f"solver.accuracy_summaries = {names!r}: must be a list of distinct "
                         f"names from: {', '.join(ACCURACY_SUMMARIES)}")
    if not 0 < solver.history_resolution <= 100:
        raise ValueError(f"solver.history_resolution = {solver.history_resolution!r}: "
                         "allowed (0, 100]")
    if not 1 < solver.history_sectors <= 100:
        raise ValueError(f"solver.history_sectors = {solver.history_sectors!r}: "
                         "allowed (1, 100]")
    if not chosen_step(solver.dt):
        check_steps(solver.t_end, solver.dt)


def check_output(output: Output, key: str = "output.stride") -> None:
    """Raise ValueError naming the key unless the trace stride is a whole number >= 0."""
    stride = output.stride
    if isinstance(stride, bool) or not isinstance(stride, int) or stride < 0:
        raise ValueError(f"{key} = {stride!r}: must be a whole number >= 0 "
                         "(0 = summaries only)")
