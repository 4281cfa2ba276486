"""Sweep axes -> grid points: the Cartesian product of the axes, each axis possibly a zipped group.

An :class:`Axis` is one output dimension. Along it, one or more model parameters change
together: a *parameter axis* is named after the parameter it sweeps (its coordinate is that
parameter's value), a *label axis* has free string labels (e.g. ``mode = none | cpd``) and only
sets parameters zipped to it. Points are numbered in C order over the axes (the last axis
fastest), which is the order of ``numpy.reshape`` and of the output arrays.

Every point's parameters are checked with :func:`cpd_sweep.config.merged_params` before
anything runs (:func:`validate_points`); :func:`point_costs` gives the step count and state
size of each point for ``--dry-run`` and for chunking.
"""
from __future__ import annotations

import dataclasses
import math
import re
from dataclasses import dataclass, field

import numpy as np

from cpd_sweep.config import merged_params
from cpd_sweep.params import FIELDS, RPM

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
    kind : {"parameter", "label"}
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


def validate_points(grid: Grid, preset: str | None) -> None:
    """Build and validate every point's parameters; raise ValueError naming the key path.

    Single values were range-checked when the axes were read; this catches what only shows in
    combination (an inner diameter above the outer one, a zero speed with a steady start...).
    The message names the file key (``axes.<axis>`` or ``params.<key>``) and the point.
    """
    for index in range(grid.size):
        try:
            merged_params(preset, grid.overrides(index), prefix="")
        except ValueError as exc:
            msg = str(exc)
            m = _KEY.match(msg)
            if m:
                msg = _source(grid, m.group(0), index) + msg[m.end():]
            raise ValueError(f"{msg} (at grid point {grid.describe(index)})") from None


@dataclass(frozen=True)
class Costs:
    """Per-point size of the work (flat C order), from :func:`point_costs`.

    n_steps : int array, RK4 steps; n_states : int array, state variables (4 per node);
    dt : float array [s] (NaN where the point will fail); errors : dict index -> message
    """

    n_steps: np.ndarray
    n_states: np.ndarray
    dt: np.ndarray
    errors: dict

    @property
    def state_steps(self) -> float:
        return float(np.sum(self.n_steps.astype(float) * self.n_states))

    def seconds(self) -> float:
        """Rough kernel time [s] of the whole grid on one core."""
        ok = np.isfinite(self.dt)
        return self.state_steps * NS_PER_STATE_STEP * 1e-9 + POINT_SETUP_S * int(ok.sum())


def point_costs(grid: Grid, preset: str | None, solver, exact: bool = True) -> Costs:
    """Steps and states of every point, and the points whose settings ``run_point`` rejects.

    ``exact=True`` resolves each point's step as ``run_point`` will (stability limit from the
    eigenvalues), so a ``dt`` above a point's limit is reported here; points that differ only
    in :data:`FORCING` share one check when ``dt`` is fixed (with ``dt = "auto"`` the impact
    frequency sets the step too). ``exact=False`` is the cheap estimate used for chunk sizes:
    the requested ``dt``, or for ``dt = "auto"`` the first point's step for all.
    """
    from cpd_sweep.chain import build_chain  # heavy-ish imports only when costs are asked
    from cpd_sweep.model import resolve_dt

    n = grid.size
    steps, states = np.zeros(n, np.int64), np.zeros(n, np.int64)
    dts = np.full(n, np.nan)
    errors, memo = {}, {}
    fallback = None
    for index in range(n):
        p = merged_params(preset, grid.overrides(index), prefix="")
        chain = build_chain(p)
        states[index] = 4 * chain.n_nodes
        if exact or (solver.dt == "auto" and fallback is None):
            key = repr(p if solver.dt == "auto" else
                       p.replace(**{k: FIELDS[k].default for k in FORCING}))
            if key not in memo:
                try:
                    memo[key] = resolve_dt(p, chain, solver)
                except ValueError as exc:
                    memo[key] = str(exc)
            dt = memo[key]
            fallback = dt if isinstance(dt, float) else fallback
        else:
            dt = float(solver.dt) if solver.dt != "auto" else fallback
        if isinstance(dt, str):
            errors[index] = dt
            continue
        if dt is None:  # auto dt and the first point failed: any positive guess will do
            dt = solver.t_end / 1e5
        dts[index] = dt
        steps[index] = math.ceil(solver.t_end / dt - 1e-9)
    return Costs(steps, states, dts, errors)
