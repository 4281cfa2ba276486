"""Sweep axes -> grid points: the Cartesian product of the axes, each axis possibly a zipped group.

An :class:`Axis` is one output dimension. Along it, one or more model parameters change
together: a *parameter axis* is named after the parameter it sweeps (its coordinate is that
parameter's value), a *label axis* has free string labels (e.g. ``mode = none | cpd``) and only
sets parameters zipped to it. Points are numbered in C order over the axes (the last axis
fastest), which is the order of ``numpy.reshape`` and of the output arrays.

The points' parameters are checked with :func:`cpd_sweep.config.merged_params` before
anything runs (:func:`validate_points`); :func:`point_costs` gives the step count and state
size of the points for ``--dry-run`` and for chunking. Both visit one point per distinct
structure, not every point, so a grid of many points on a few strings is priced at once.
"""
from __future__ import annotations

import dataclasses
import math
import re
from dataclasses import dataclass, field

import numpy as np

from cpd_sweep.config import merged_params
from cpd_sweep.model.params import CROSS_FIELD, FIELDS, RPM
from cpd_sweep.model.solver import chosen_step

# ``rotary_speed_rpm`` is the schema's alias of ``rotary_speed`` (make_params accepts both);
# as an axis its coordinate is in rpm, so it gets its own declaration.
RPM_FIELD = dataclasses.replace(FIELDS["rotary_speed"], name="rotary_speed_rpm", units="rpm",
                                high=100.0 / RPM,
                                long_name=FIELDS["rotary_speed"].long_name + " (rpm)")
# Kernel cost per state variable per RK4 step on the development machine (bench_kernel.py,
# 81 nodes: 2.6 ns). Used only for rough time estimates and chunk sizes, never for results.
NS_PER_STATE_STEP = 3.0
POINT_SETUP_S = 0.002  # per-point Python work: chain, allocation (stability limit memoised)
# Forcing and start-up settings: they do not enter the linearised string whose RK4 limit
# ``resolve_dt`` checks a fixed dt against, so points differing only in these share one check.
FORCING = ("axial_impact_amplitude", "torsional_impact_amplitude", "impact_frequency",
           "axial_impact_phase", "torsional_impact_phase", "impact_waveform",
           "initial_bit_axial_velocity_perturbation", "initial_bit_rotary_speed_perturbation",
           "stick_threshold")
# ... of which these set the step when ``dt = "stable"`` (at most 1/50 of the impact period)
AUTO_DT_FORCING = ("axial_impact_amplitude", "torsional_impact_amplitude", "impact_frequency")


def field_of(name: str):
    """The schema declaration of a sweepable parameter name, or None."""
    if name == "rotary_speed_rpm":
        return RPM_FIELD
    return FIELDS.get(name)


def same_parameter(name: str) -> str:
    """Canonical name for conflict checks: the rpm alias and rad/s are one parameter."""
    return "rotary_speed" if name == "rotary_speed_rpm" else name


@dataclass(frozen=True)
class Axis:
    """One dimension of a sweep grid.

    Attributes
    ----------
    name : str
        Dimension name: a parameter name (parameter axis) or a free label (label axis).
    values : tuple
        Coordinate values in output order: numbers ascending, strings as given in the file.
    sets : dict of str to tuple
        Parameter name -> its value at each coordinate position (SI units; for a parameter
        axis this includes the parameter itself, then zipped and tied parameters).
    kind : {"parameter", "label", "direction", "sample"} (direction: the up / down axis of a
        continuation sweep, which sets no parameter; sample: numbered random or
        Latin-hypercube draws, ``sweep.sampled``)
    """

    name: str
    values: tuple
    sets: dict = field(compare=False)
    kind: str = "parameter"

    def __len__(self) -> int:
        return len(self.values)

    @property
    def units(self) -> str:
        f = field_of(self.name)
        return f.units if f is not None and self.kind == "parameter" else ""

    @property
    def long_name(self) -> str:
        f = field_of(self.name)
        if self.kind == "parameter" and f is not None:
            return f.long_name
        if self.kind == "direction":  # added by [continuation] direction = "both"
            return "direction of the continuation: up (the axis ascending) or down"
        if self.kind == "sample":  # sweep.sampled
            return f"{self.name}: number of the draw of {', '.join(self.sets)}"
        return f"{self.name}: label of the zipped settings of {', '.join(self.sets)}"


@dataclass(frozen=True)
class Grid:
    """The product of ``axes`` on top of the ``base`` overrides (the ``[params]`` table)."""

    axes: tuple
    base: dict = field(compare=False)

    @property
    def dims(self) -> tuple:
        return tuple(a.name for a in self.axes)

    @property
    def shape(self) -> tuple:
        return tuple(len(a) for a in self.axes)

    @property
    def size(self) -> int:
        return math.prod(self.shape)

    def position(self, index: int) -> tuple:
        """Position along each axis of flat (C-order) point ``index``."""
        return tuple(int(i) for i in np.unravel_index(index, self.shape))

    def overrides(self, index: int) -> dict:
        """Parameter overrides of point ``index``: ``[params]`` plus every axis's settings."""
        out = dict(self.base)
        for axis, pos in zip(self.axes, self.position(index)):
            for key, vals in axis.sets.items():
                out[key] = vals[pos]
        return out

    def coords(self, index: int) -> dict:
        """Coordinate value on each axis of point ``index``."""
        return {a.name: a.values[pos] for a, pos in zip(self.axes, self.position(index))}

    def describe(self, index: int) -> str:
        """``"axial_impact_amplitude = 5000, mode = 'cpd'"`` for point ``index``."""
        return ", ".join(f"{k} = {_fmt(v)}" for k, v in self.coords(index).items())


def _fmt(v) -> str:
    return repr(v) if isinstance(v, str) else f"{v:g}"


_KEY = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


def _source(grid: Grid, key: str, index: int) -> str:
    """Where in the sweep file parameter ``key`` of point ``index`` comes from."""
    for axis in grid.axes:
        if key in axis.sets:  # the message goes on with " = value", so no index is needed
            own = axis.kind == "parameter" and key == axis.name
            return f"axes.{axis.name}" + ("" if own else f".{key}")
    return f"params.{key}"


def groups(grid: Grid, axes) -> tuple[np.ndarray, int]:
    """One point (flat index) per combination of the axes numbered ``axes``, the other axes at
    their first value, in C order; and how many grid points share each combination."""
    axes = sorted(axes)
    sub_shape = [len(grid.axes[k]) for k in axes]
    n = math.prod(sub_shape)
    pos = np.zeros((len(grid.axes), n), np.int64)
    if axes:
        pos[axes] = np.indices(sub_shape).reshape(len(axes), n)
    return np.ravel_multi_index(pos, grid.shape), grid.size // n


def axes_setting(grid: Grid, keys) -> list[int]:
    """Numbers of the axes that set at least one parameter of ``keys``."""
    keys = {same_parameter(k) for k in keys}
    return [k for k, a in enumerate(grid.axes) if keys & {same_parameter(s) for s in a.sets}]


def cost_groups(grid: Grid, solver) -> tuple[np.ndarray, int]:
    """:func:`groups` of the points that share their string and their step: every
    combination of the axes that set anything but :data:`FORCING` (with ``dt = "stable"`` or
    "auto" the impacts' frequency and amplitudes set the step, or its cap, too)."""
    ignored = set(FORCING) - (set(AUTO_DT_FORCING) if chosen_step(solver.dt) else set())
    return groups(grid, [k for k, a in enumerate(grid.axes)
                         if not {same_parameter(s) for s in a.sets} <= ignored])


def _validate_point(grid: Grid, preset: str | None, index: int, check=None) -> None:
    try:
        p = merged_params(preset, grid.overrides(index), prefix="")
        if check is not None:
            check(p)
    except ValueError as exc:
        msg = str(exc).removeprefix("params.")
        m = _KEY.match(msg)
        if m:
            msg = _source(grid, m.group(0), index) + msg[m.end():]
        raise ValueError(f"{msg} (at grid point {grid.describe(index)})") from None


def validate_points(grid: Grid, preset: str | None) -> None:
    """Build and validate the grid points' parameters; raise ValueError naming the key path.

    Single values were range-checked when the axes were read; this catches what the merge with
    the preset and ``[params]`` or a combination breaks (an inner diameter above the outer one,
    an element longer than the string...). Each axis value is built once (the other axes at
    their first value), then every combination of the axes that set a parameter of
    ``params.CROSS_FIELD``, the only ones a cross-field check reads: the work grows with the
    axis lengths, not with the grid size. The message names the file key (``axes.<axis>`` or
    ``params.<key>``) and the point.
    """
    once = {0: None}
    for k, axis in enumerate(grid.axes):
        for index in groups(grid, [k])[0]:
            once[int(index)] = None
    for index in once:
        _validate_point(grid, preset, index)
    crossing = axes_setting(grid, CROSS_FIELD)
    if len(crossing) > 1:
        for index in groups(grid, crossing)[0]:
            _validate_point(grid, preset, int(index))


def validate_steady(grid: Grid, preset: str | None, keys, check) -> None:
    """Run ``check(params)`` (``model.linear.check_steady``) on every combination of the axes
    that set one of ``keys`` (the parameters it reads), the other axes at their first value;
    raise its ValueError with the file key (``axes.<axis>`` or ``params.<key>``) and the point."""
    for index in groups(grid, axes_setting(grid, keys))[0]:
        _validate_point(grid, preset, int(index), check)


@dataclass(frozen=True)
class Costs:
    """Size of the work, from :func:`point_costs`, per group of points that share their string
    and step (:func:`cost_groups`; every group has ``count`` points).

    index : int array, a representative point of each group (flat C order)
    n_steps : int array, RK4 steps; n_states : int array, state variables (4 per node);
    dt : float array [s] (NaN where the points will fail); errors : dict representative
    index -> message
    """

    index: np.ndarray
    count: int
    n_steps: np.ndarray
    n_states: np.ndarray
    dt: np.ndarray
    errors: dict

    @property
    def total_steps(self) -> int:
        return int(self.n_steps.sum()) * self.count

    @property
    def state_steps(self) -> float:
        return float(np.sum(self.n_steps.astype(float) * self.n_states)) * self.count

    @property
    def n_failing(self) -> int:
        return len(self.errors) * self.count

    def seconds(self) -> float:
        """Rough kernel time [s] of the whole grid on one core."""
        ok = np.isfinite(self.dt)
        return (self.state_steps * NS_PER_STATE_STEP * 1e-9
                + POINT_SETUP_S * int(ok.sum()) * self.count)


def point_costs(grid: Grid, preset: str | None, solver, exact: bool = True) -> Costs:
    """Steps and states of the points, and the points whose settings ``run_point`` rejects,
    one representative per :func:`cost_groups` group (the time grows with the number of
    distinct strings and steps, not with the grid size).

    ``exact=True`` resolves each group's step as ``run_point`` will (stability limit from the
    eigenvalues), so a ``dt`` above a point's limit is reported here. ``exact=False`` is the
    cheap estimate used for chunk sizes: the requested ``dt``, or for ``dt = "stable"`` the
    first group's step for all. For ``dt = "auto"`` the step is its cap, the "stable" step
    (the pilot's choice is known only once it runs): the steps are a lower bound.
    """
    from cpd_sweep.model.plan import plan_point, step_count  # heavy-ish: only when priced

    index, count = cost_groups(grid, solver)
    n = index.size
    steps, states = np.zeros(n, np.int64), np.zeros(n, np.int64)
    dts = np.full(n, np.nan)
    errors = {}
    fallback = None
    for g, point in enumerate(index.tolist()):
        p = merged_params(preset, grid.overrides(point), prefix="")
        if exact or (chosen_step(solver.dt) and fallback is None):
            plan = plan_point(p, solver)
            dt = plan.error or plan.dt
            fallback = dt if isinstance(dt, float) else fallback
        else:
            plan = plan_point(p)
            dt = fallback if chosen_step(solver.dt) else float(solver.dt)
        states[g] = plan.n_states
        if isinstance(dt, str):
            errors[point] = dt
            continue
        if dt is None:  # auto dt and the first point failed: any positive guess will do
            dt = solver.t_end / 1e5
        dts[g] = dt
        steps[g] = step_count(solver.t_end, dt)
    return Costs(index, count, steps, states, dts, errors)
