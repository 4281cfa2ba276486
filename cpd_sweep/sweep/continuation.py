"""Continuation sweeps: along one named axis, each point starts from the previous point's final
state (the ``[continuation]`` table of a sweep file; docs/sweeps.md, "Continuation sweeps").

A *line* is the points that share every coordinate but the continuation axis (and, with
``direction = "both"``, the same ``direction``), in the order they run: the axis ascending
for ``up`` (a label or string axis: the file's order), descending for ``down``. The first point
of a line starts as its parameters say (``steady``, ``rest`` or ``file``); every later point
starts from the final state of the one before it. Lines are independent and run in parallel;
the points of one line run in order, as a chain of dask tasks of up to ``chunk_size``
consecutive points (:func:`line_segments`, :func:`run_segment`).

Time: every point runs ``solver.t_end`` seconds from its own start (its start state's time, 0
for a built start), its summaries over ``t >= start + solver.t_transient``; the time axis and
the integer step count continue from point to point (``state.continued_time``), so a line is
bit for bit the chain of ``run_point`` calls with :func:`point_solver`.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from cpd_sweep.config import merged_params
from cpd_sweep.model.params import check_keys, suggest
from cpd_sweep.model.plan import plan_point
from cpd_sweep.model.point import history_span
from cpd_sweep.model.stability import remember_limits
from cpd_sweep.sweep.grid import Axis, Grid, groups
from cpd_sweep.sweep.records import PointRecord, PointStatus
from cpd_sweep.sweep.tasks import _nan_summary, _point_record, single_threaded_blas

KEYS = ("axis", "direction")
DIRECTIONS = ("up", "down", "both")
DIRECTION_AXIS = "direction"
# parameters that act only at a built start (steady / rest): a continued point has none
START_ONLY = ("initial_state", "initial_bit_axial_velocity_perturbation",
              "initial_bit_rotary_speed_perturbation")


@dataclass(frozen=True)
class Continuation:
    """``axis``: the name of the axis the state is carried along; ``direction``: up, down or
    both (both adds the ``direction`` axis, labels up and down, to the grid)."""

    axis: str
    direction: str = "up"


def direction_axis() -> Axis:
    """The grid axis that ``direction = "both"`` adds (it sets no parameter)."""
    return Axis(DIRECTION_AXIS, ("up", "down"), {}, "direction")


def point_solver(solver, start_time: float):
    """The solver of a continuation point that starts at ``start_time`` [s]: ``t_end`` and
    ``t_transient`` are durations from its start, on the continued time axis."""
    return dataclasses.replace(solver, t_end=start_time + solver.t_end,
                               t_transient=start_time + solver.t_transient)


def parse_continuation(table, grid: Grid, preset, solver, output) -> tuple:
    """``(Continuation, grid)`` of a ``[continuation]`` table, the grid with the ``direction``
    axis added for ``both``; raises ValueError naming the key and the allowed values."""
    if not isinstance(table, dict):
        raise ValueError("continuation: must be a table, e.g. [continuation] axis = "
                         "\"axial_impact_amplitude\", direction = \"both\"")
    check_keys(table, KEYS, "continuation.")
    names = [a.name for a in grid.axes]
    axis = table.get("axis")
    if not isinstance(axis, str) or axis not in names:
        raise ValueError(f"continuation.axis = {axis!r}: must name an axis of [axes]"
                         f"{suggest(axis, names) if isinstance(axis, str) else ''}; axes: "
                         f"{', '.join(names)}")
    direction = table.get("direction", "up")
    if direction not in DIRECTIONS:
        raise ValueError(f"continuation.direction = {direction!r}: must be one of "
                         f"{', '.join(DIRECTIONS)}")
    k = names.index(axis)
    start_only = [s for s in grid.axes[k].sets if s in START_ONLY]
    if start_only:
        raise ValueError(f"continuation.axis = {axis!r}: the axis sets {start_only[0]}, which "
                         "acts only at a built start; along a continuation axis every point "
                         "after the first starts from the previous point's state")
    _check_line_structure(grid, k, preset, solver)
    if output.traces:
        raise ValueError("output.traces: a continuation sweep keeps summaries only (each "
                         "point's time axis starts where the previous point's ended); remove "
                         "output.traces, or run single points from the saved states")
    if direction == "both":
        if DIRECTION_AXIS in names:
            raise ValueError(f"axes.{DIRECTION_AXIS}: the name is taken by continuation."
                             "direction = \"both\" (its up / down dimension); rename the axis")
        grid = Grid(grid.axes + (direction_axis(),), grid.base)
    return Continuation(axis, direction), grid


def _check_line_structure(grid: Grid, k: int, preset, solver) -> None:
    """The points along axis ``k`` must keep the string (node count) and the delay history
    span, or a state could not pass from one to the next."""
    axis = grid.axes[k]
    seen = {}
    for index in groups(grid, [k])[0].tolist():
        p = merged_params(preset, grid.overrides(index), prefix="")
        seen[(plan_point(p).n_nodes, history_span(p, solver))] = grid.coords(index)[axis.name]
    if len(seen) > 1:
        (n0, s0), (n1, s1) = list(seen)[:2]
        what = (f"strings of {n0} and {n1} nodes" if n0 != n1 else
                f"delay histories spanning {s0:.4g} and {s1:.4g} rad (blade_count, delay_rule, "
                "deepest_cut_passes)")
        raise ValueError(f"continuation.axis = {axis.name!r}: its points have {what} (at "
                         f"{axis.name} = {', '.join(map(repr, list(seen.values())[:2]))}); a "
                         "state can only be carried along an axis that keeps the string and "
                         "its delay history")


def lines(grid: Grid, cont: Continuation) -> list:
    """Every line of the grid: a list of flat point indices in the order they run."""
    k = grid.dims.index(cont.axis)
    idx = np.moveaxis(np.arange(grid.size).reshape(grid.shape), k, -1)
    rows = idx.reshape(-1, grid.shape[k]).tolist()
    d = grid.dims.index(DIRECTION_AXIS) if cont.direction == "both" else None
    out = []
    for row in rows:
        down = (cont.direction == "down" if d is None
                else grid.axes[d].values[grid.position(row[0])[d]] == "down")
        out.append(row[::-1] if down else row)
    return out


def line_segments(sweep, done: dict, size: int) -> tuple[list, list]:
    """The tasks of the points of ``sweep`` not in ``done`` (grid index -> finished record):
    ``(chunks, after)``. Chunk ``k`` runs up to ``size`` consecutive points of one line as
    ``(index, overrides, label of the point before it)``; ``after[k]`` is what its first point
    continues from: None (the line's own start), the number of the chunk before it, or a list
    holding the finished record (from the journal) of the point before it."""
    grid = sweep.grid
    chunks, after = [], []
    for line in lines(grid, sweep.continuation):
        first = next((n for n, i in enumerate(line) if i not in done), None)
        if first is None:
            continue
        prev = [done[line[first - 1]]] if first else None
        for s in range(first, len(line), size):
            chunks.append([(i, grid.overrides(i),
                            grid.describe(line[n - 1]) if n else "")
                           for n, i in enumerate(line[s:s + size], start=s)])
            after.append(prev)
            prev = len(chunks) - 1
    return chunks, after


def segment_size(sweep, todo: list) -> int:
    """Points per task for ``chunk_size = "auto"``: consecutive points of one line up to about
    ``schedule.TARGET_TASK_S`` of estimated compute (at most the whole line)."""
    from cpd_sweep.sweep.schedule import chunk_size_for  # schedule imports the sweep file
    line = sweep.grid.shape[sweep.grid.dims.index(sweep.continuation.axis)]
    return max(1, min(chunk_size_for(sweep, todo, 1), line))


def run_segment(points: list, previous, preset, solver, output, trace_rows: tuple,
                limits: dict | None = None, start_state=None, keep_state: bool = True) -> list:
    """Run consecutive points of one continuation line (the dask task); never raises.

    ``previous``: None for a line's first point (it starts as its parameters say, from
    ``start_state`` for ``initial_state = "file"``), else the records of the task before
    (the last one's final state is where this task starts). A point after one that did not end
    ok is not run: it fails with a message naming that point. Other arguments as
    :func:`cpd_sweep.sweep.tasks.run_chunk`.
    """
    with single_threaded_blas:
        remember_limits(limits or {})
        prev = previous[-1] if previous else None
        records = []
        for index, overrides, before in points:
            if prev is None:
                t = 0.0 if start_state is None else _start_time(preset, overrides, start_state)
                rec = _point_record(index, overrides, preset, point_solver(solver, t), output,
                                    trace_rows, start_state, keep_state)
            elif prev.status != PointStatus.ok or prev.state is None:
                rec = _not_run(index, prev, before)
            else:
                rec = _point_record(index, dict(overrides, initial_state="file"), preset,
                                    point_solver(solver, prev.state.time), output, trace_rows,
                                    prev.state, keep_state)
            records.append(rec)
            prev = rec
        return records


def _start_time(preset, overrides, start_state) -> float:
    """When the first point of a line starts [s]: the file's time for a file start, else 0
    (parameters that do not merge fail in ``_point_record``, with their message)."""
    try:
        from_file = merged_params(preset, overrides).initial_state == "file"
    except ValueError:
        from_file = False
    return start_state.time if from_file else 0.0


NOT_RUN = "not run: "


def _not_run(index: int, prev: PointRecord, before: str) -> PointRecord:
    """The record of a point whose predecessor on its line did not end ok."""
    if prev.message.startswith(NOT_RUN):  # the cause further up the line
        msg = prev.message
    else:
        msg = (f"{NOT_RUN}the point before it on its continuation line ({before}) ended "
               f"{PointStatus(prev.status).name}; the line cannot go on without its final "
               "state")
    return PointRecord(index, PointStatus.failed, msg, _nan_summary())
