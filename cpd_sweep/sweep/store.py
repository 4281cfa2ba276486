"""The results file of a sweep: built from the journal, written atomically, resumable.

While a sweep runs, finished points go to the journal (:mod:`cpd_sweep.sweep.journal`). At the end
the driver builds one labelled Dataset from it (:func:`build_dataset`) and writes it to a
temporary file in the target folder, moved over the target with ``os.replace``
(:func:`cpd_sweep.io.write_netcdf`), so the target is at every moment either absent, the
previous file, or the complete new one. The journal is removed only after that.
"""
from __future__ import annotations

from functools import partial
from pathlib import Path

import numpy as np
import xarray as xr

from cpd_sweep.calendar_time import EPOCH_ATTR
from cpd_sweep.io import results_format, write_netcdf
from cpd_sweep.model.dataset import TIME_ATTRS, provenance_attrs
from cpd_sweep.model.grading import GRADE_VARS, LEVEL_FLAGS, grade, load_table
from cpd_sweep.model.metrics import SUMMARY_NAMES, SUMMARY_VARS, var_attrs, window_coords
from cpd_sweep.model.outputs import TRACE_NAMES, TRACE_VARS
from cpd_sweep.model.regime import regime_variables
from cpd_sweep.sweep.grid import field_of
from cpd_sweep.sweep.provenance import parameter_variables, sweep_attrs
from cpd_sweep.sweep.states import state_data
from cpd_sweep.sweep.journal import Journal, journal_path, read_journal
from cpd_sweep.sweep.records import STATUS_ATTRS, PointRecord, PointStatus

__all__ = ["build_dataset", "header_for", "read_partial", "results_writer", "write_results",
           # the journal's names, so that one import serves the results-file API
           "Journal", "PointRecord", "PointStatus", "STATUS_ATTRS", "journal_path",
           "read_journal"]

def header_for(sweep) -> dict:
    """The journal header: what must match for ``--resume`` to continue a journal."""
    out = sweep.output
    n_time = 0
    if out.traces:
        n_steps = int(np.ceil(sweep.solver.t_end / float(sweep.solver.dt) - 1e-9))
        n_time = n_steps // out.stride + 1
    return {"format": 1, "sweep_name": sweep.name, "sweep_sha256": sweep.sha256,
            "n_points": sweep.grid.size, "shape": list(sweep.grid.shape),
            "summary_names": list(SUMMARY_NAMES if out.analysis == "simulation"
                                  else out.summary), "trace_names": list(out.traces),
            "n_time": n_time, "save_state": out.save_state}


def axis_coords(grid) -> dict:
    """The coordinates of the grid's axes (and of the parameters zipped or tied to them)."""
    coords = {}
    for axis in grid.axes:
        vals = np.array(axis.values, dtype=object if axis.kind == "label" or
                        isinstance(axis.values[0], str) else None)
        coords[axis.name] = (axis.name, vals, {"units": axis.units, "long_name": axis.long_name}
                             if axis.units else {"long_name": axis.long_name})
        for key, vals in axis.sets.items():
            if key != axis.name:  # zipped and tied parameters: coordinates along the axis
                f = field_of(key)
                coords[key] = (axis.name, np.array(vals), {"units": f.units,
                                                           "long_name": f.long_name})
    return coords


def build_roots(sweep, points: dict, history: str, git=None) -> xr.Dataset:
    """The results Dataset of a stability sweep (``output.analysis = "stability"``): the
    leading characteristic root's ``growth_rate`` [1/s], ``frequency`` [Hz] and
    ``unstable_roots`` over the axes, with ``status`` and ``message``; pending points NaN.
    ``git``: as in :func:`build_dataset`."""
    grid = sweep.grid
    n, shape, dims = grid.size, grid.shape, grid.dims
    status = np.full(n, PointStatus.pending, np.int8)
    message = np.full(n, "pending", dtype=object)
    values = np.full((len(sweep.output.summary), n), np.nan)
    for i, r in points.items():
        status[i], message[i] = r.status, r.message
        if r.summary.size == values.shape[0]:  # a task that died leaves a longer NaN vector
            values[:, i] = r.summary
    unstable = np.where(np.isfinite(values[2]), values[2], -1).astype(np.int64)
    data = {name: (dims, vals.reshape(shape), attrs) for name, vals, attrs in (
        ("growth_rate", values[0], {"units": "s-1", "long_name": "growth rate of the leading "
                                                                  "root"}),
        ("frequency", values[1], {"units": "Hz", "long_name": "frequency of the leading root"}),
        ("unstable_roots", unstable, {"units": "1", "long_name": "roots in Re s > 0 "
                                      "(conjugates counted; -1 where the point failed)"}),
        ("status", status, STATUS_ATTRS),
        ("message", message, {"long_name": "why a point failed, or a warning"}))}
    fixed = parameter_variables(sweep)
    data.update(fixed)  # every fixed parameter, with units
    ds = xr.Dataset(data, coords=axis_coords(grid))
    counts = {s.name: int(np.count_nonzero(status == s)) for s in PointStatus}
    ds.attrs.update(provenance_attrs(git))
    ds.attrs.update({
        "title": f"{sweep.name}: {sweep.description}".rstrip(": "),
        "sweep_name": sweep.name, "sweep_file": sweep.path, "sweep_toml": sweep.text,
        "sweep_sha256": sweep.sha256, "preset": sweep.preset or "", "analysis": "stability",
        "method": "leading characteristic root of the model linearised about steady "
                  "drilling (cpd_sweep.stability_roots, count=1; docs/model.md)",
        "n_points": n, **{f"n_{k}": v for k, v in counts.items()}, "history": history,
        **sweep_attrs(sweep, fixed)})
    return ds


def rop_gain(rop: np.ndarray, ds: xr.Dataset, dims: tuple, reference: dict) -> tuple:
    """The ``rop_gain`` variable ``(dims, values, attrs)``: the rate of penetration ``rop``
    [m/s] (over the grid, NaN where not known) over that of the point with the ``reference``
    coordinates and the same other coordinates, minus 1 [1]; ``ds`` gives the axes'
    coordinates."""
    rop = xr.DataArray(rop, coords={d: ds[d] for d in dims}, dims=dims)
    gain = (rop / rop.sel(reference) - 1.0).transpose(*dims)
    ref = ", ".join(f"{k} = {v!r}" for k, v in reference.items())
    return dims, gain.values, {
        "units": "1", "long_name": f"rate of penetration over that of the point with "
                                   f"{ref} (same other coordinates), minus 1"}


def dt_error_attrs(solver) -> dict:
    """The attributes of ``dt_error_estimate`` (a ``dt = "auto"`` sweep's per-point error
    estimate, ``PointRecord.dt_error``)."""
    return {"units": "1", "long_name": "estimated largest relative error of the judged "
            "summaries at the point's dt (dt = auto pilot, Richardson)",
            "tolerance": float(solver.tolerance),
            "accuracy_summaries": " ".join(solver.accuracy_summaries),
            "pilot_time": float(solver.pilot_time),
            "comment": "NaN where the point failed before its step was chosen; over "
                       "solver.tolerance where the tolerance was not met (see message)"}


def build_dataset(sweep, points: dict, history: str, git=None) -> xr.Dataset:
    """The results file's Dataset from finished points (grid index -> PointRecord).

    Dimensions are the sweep axes (plus ``time`` for traces); every point not in ``points``
    is ``pending`` with NaN metrics. Only deterministic values enter the data variables (not
    the wall times), so a resumed sweep gives the same variables as an uninterrupted one.
    ``git``: a ``model.dataset.GitQuery`` started earlier (the run's start), else git is asked
    now.
    """
    grid, out, solver = sweep.grid, sweep.output, sweep.solver
    if out.analysis == "stability":
        return build_roots(sweep, points, history, git)
    n, shape, dims = grid.size, grid.shape, grid.dims
    status = np.full(n, PointStatus.pending, np.int8)
    message = np.full(n, "pending", dtype=object)
    summary = np.full((len(SUMMARY_NAMES), n), np.nan)
    dt, dt_error, n_steps = np.full(n, np.nan), np.full(n, np.nan), np.zeros(n, np.int64)
    n_nodes, clamped = np.zeros(n, np.int32), np.zeros(n, np.int64)
    n_time = header_for(sweep)["n_time"]
    traces = np.full((len(out.traces), n, n_time), np.nan, np.float32)
    for i, r in points.items():
        status[i], message[i], summary[:, i] = r.status, r.message, r.summary
        dt[i], n_steps[i], n_nodes[i], clamped[i] = r.dt, r.n_steps, r.n_nodes, \
            r.history_out_of_range
        dt_error[i] = r.dt_error
        if n_time and r.traces is not None:
            traces[:, i, :] = r.traces
    # the solver's sample times, as the kernel computes them (step * dt), not a record's: a
    # point that diverged or never ran must not decide the shared axis
    time_axis = np.arange(n_time) * out.stride * float(solver.dt) if n_time else None

    def grid_var(a, attrs):
        return dims, a.reshape(shape), attrs

    coords = axis_coords(grid)
    window = (f"t >= {solver.t_transient} s" if sweep.continuation is None  # else relative
              else f"t >= the point's start + {solver.t_transient} s")
    data = {}
    by_name = dict(zip(SUMMARY_NAMES, summary))
    for var in SUMMARY_VARS:
        if var.name in out.summary:
            data[var.name] = grid_var(by_name[var.name], var_attrs(var, window=window))
    if out.summary:
        coords.update(window_coords(float(solver.t_transient), float(solver.t_end),
                                    relative=sweep.continuation is not None))
    table = sweep.severity or load_table()
    graded = grade({k: by_name[k] for k in ("Sa", "S1", "S2")}, table)
    for var in GRADE_VARS:
        vals = graded[var.name]
        vals = vals.astype(np.int8) if vals.dtype.kind == "i" else vals.astype(object)
        flags = LEVEL_FLAGS if var.name.endswith("_level") else {}
        data[var.name] = grid_var(vals, var_attrs(var, severity_table=table.description,
                                                  **flags))
    for name, (vals, attrs) in regime_variables(by_name).items():
        data[name] = grid_var(vals, attrs)
    for j, name in enumerate(out.traces):
        var = TRACE_VARS[TRACE_NAMES.index(name)]
        data[name] = (dims + ("time",), traces[j].reshape(shape + (n_time,)), var_attrs(var))
    data["status"] = grid_var(status, STATUS_ATTRS)
    data["message"] = grid_var(message, {"long_name": "why a point failed, or a warning"})
    data["dt"] = grid_var(dt, {"units": "s", "long_name": "RK4 time step of the point"})
    if solver.dt == "auto":  # only then: fixed and "stable" steps keep their files as they were
        data["dt_error_estimate"] = grid_var(dt_error, dt_error_attrs(solver))
    data["n_steps"] = grid_var(n_steps, {"units": "1", "long_name": "RK4 steps"})
    data["n_nodes"] = grid_var(n_nodes, {"units": "1", "long_name": "lumped nodes incl. bit"})
    data["history_out_of_range"] = grid_var(clamped, {
        "units": "1", "long_name": "delay-history look-ups clamped (deep backward rotation)"})
    if out.save_state:  # the points' final states, to start runs from (sweep.states)
        state_vars, state_dims = state_data(dims, shape, points)
        data.update(state_vars)
        coords.update(state_dims)
    fixed = parameter_variables(sweep)
    data.update(fixed)  # every fixed parameter, with units
    if n_time:
        coords["time"] = ("time", time_axis, TIME_ATTRS)
    ds = xr.Dataset(data, coords=coords)
    if out.reference:
        ds["rop_gain"] = rop_gain(by_name["rop"].reshape(shape), ds, dims, out.reference)
    counts = {s.name: int(np.count_nonzero(status == s)) for s in PointStatus}
    ds.attrs.update(provenance_attrs(git))
    ds.attrs.update({
        "title": f"{sweep.name}: {sweep.description}".rstrip(": "),
        "sweep_name": sweep.name, "sweep_file": sweep.path, "sweep_toml": sweep.text,
        "sweep_sha256": sweep.sha256, "preset": sweep.preset or "",
        "solver": (f"RK4 fixed step, requested dt={solver.dt!r} s (per point: variable dt), "
                   f"t_end={solver.t_end} s, t_transient={solver.t_transient} s, "
                   f"dt_safety={solver.dt_safety}, history_resolution="
                   f"{solver.history_resolution}, history_sectors={solver.history_sectors}"),
        "output": f"traces={','.join(out.traces) or 'none'}, stride={out.stride} steps"
                  + (", final states saved" if out.save_state else ""),
        **({"continuation": f"axis={sweep.continuation.axis}, direction="
                            f"{sweep.continuation.direction}; each point runs t_end from its "
                            "start (the previous point's final state)"}
           if sweep.continuation else {}),
        "n_points": n,
        **{f"n_{k}": v for k, v in counts.items()},
        "t_transient": float(solver.t_transient),  # s: start of the summaries' window
        "history": history,
        **sweep_attrs(sweep, fixed),  # fixed_parameters, solver_json, trace_stride
        **({EPOCH_ATTR: out.time_epoch} if out.time_epoch else {}),  # io writes calendar time
    })
    return ds


def write_results(ds: xr.Dataset, out: str | Path) -> Path:
    """Write the final file atomically (``io.write_netcdf``), traces as float32."""
    return write_netcdf(ds, out, float32=True)


class FileWriter:
    """The results writer of a NetCDF file: nothing while the sweep runs (the journal holds
    the points), the whole file atomically at the end (see :func:`results_writer`)."""

    def __init__(self, out: Path, summarise=None):
        self.out, self.summarise = out, summarise

    def summarised(self, ds: xr.Dataset) -> xr.Dataset:
        """The final Dataset with the user summaries (``summaries.add_summaries``)."""
        return self.summarise(ds) if self.summarise is not None else ds

    def begin(self, points: dict, history: str) -> None:
        """Called once the journal exists, with the points it holds."""

    def add(self, records) -> None:
        """Called with each task's finished points, after the journal has them."""

    def finish(self, ds: xr.Dataset) -> Path:
        return write_results(ds, self.out)

    def close(self) -> None:
        """Called when the run stops before :meth:`finish`."""


def results_writer(out: str | Path, sweep, git=None):
    """The writer the engine feeds for the output ``out``: :class:`FileWriter` for NetCDF,
    ``zarrstore.LiveStore`` (written as points finish) for a ``.zarr`` store; ``git``: the
    run's :class:`cpd_sweep.model.dataset.GitQuery`, answered once for every live write.
    Its ``summarised(ds)`` adds the sweep's user summaries to the final Dataset."""
    from cpd_sweep.sweep.summaries import add_summaries
    out = Path(out)
    summarise = partial(add_summaries, sweep=sweep) if sweep.summaries else None
    if results_format(out) == "zarr":
        from cpd_sweep.sweep.zarrstore import LiveStore
        return LiveStore(out, partial(build_dataset, sweep, git=git), sweep.grid.dims,
                         sweep.grid.shape, reference=sweep.output.reference,
                         summarise=summarise)
    return FileWriter(out, summarise)


def read_partial(out: str | Path, sweep) -> xr.Dataset:
    """The results so far of a running or interrupted sweep, from its journal: the same
    Dataset as the final file, with ``status = pending`` where no point is on disk yet."""
    found = read_journal(journal_path(out))
    return build_dataset(sweep, found.points,
                         "\n".join(f"{e['time']}: {e['text']}" for e in found.events))
