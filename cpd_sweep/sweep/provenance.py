"""Every parameter of every point in the results file, and a point's run again from the file.

A sweep file names its preset; the preset can change later. So the results hold the resolved
parameter set: the swept parameters are coordinates already (the axes and the parameters
zipped or tied to them), every other one is a 0-d variable with its schema ``units`` and
``long_name`` (:func:`parameter_variables`; ``sections`` and ``lumped``, when set, as JSON
text), listed in the global attribute ``fixed_parameters``. The solver's settings go to
``solver_json`` and the trace stride to ``trace_stride``; the package version, git commit and
whether the source tree had uncommitted changes (``git_dirty``) come with
``model.dataset.provenance_attrs``. :func:`point_inputs` reads a point's ``Params``,
``Solver`` and ``Output`` back from a results file alone (no preset, no sweep file), so that
``run_point`` reproduces the point bit for bit.
"""
from __future__ import annotations

import dataclasses
import json

from cpd_sweep.config import merged_params
from cpd_sweep.model.params import FIELDS, GEOMETRY_SHORTCUTS, SCHEMA, make_params
from cpd_sweep.model.solver import Output, Solver
from cpd_sweep.sweep.grid import field_of, same_parameter

JSON_PARAMETERS = ("sections", "lumped")  # structured parameters, stored as JSON text


def swept(grid) -> set:
    """The parameters the axes set (canonical names: ``rotary_speed_rpm`` is rotary_speed)."""
    return {same_parameter(k) for axis in grid.axes for k in axis.sets}


def parameter_variables(sweep) -> dict:
    """``name -> ((), value, attrs)``: every parameter no axis sets, resolved (defaults <-
    preset <- ``[params]``), for the results Dataset. Geometry shortcuts are left out when
    ``sections`` replaces them."""
    p = merged_params(sweep.preset, sweep.grid.base, prefix="")
    skip = swept(sweep.grid) | (set(GEOMETRY_SHORTCUTS) if p.sections is not None else set())
    out = {}
    for f in SCHEMA:
        if f.name in skip:
            continue
        attrs = {"units": f.units} if f.units else {}
        out[f.name] = ((), getattr(p, f.name), {**attrs, "long_name": f.long_name})
    for name in JSON_PARAMETERS:
        value = getattr(p, name)
        if value is not None:
            out[name] = ((), json.dumps(value), {"long_name": f"{name} of the string (JSON; "
                                                 "SI units, see cpd_sweep/model/params.py)"})
    return out


def sweep_attrs(sweep, fixed: dict | None = None) -> dict:
    """Global attributes: which variables are fixed parameters (``fixed``: the sweep's
    :func:`parameter_variables`, if already made), the solver, the trace stride."""
    return {"fixed_parameters": " ".join(parameter_variables(sweep) if fixed is None
                                         else fixed),
            "solver_json": json.dumps(dataclasses.asdict(sweep.solver)),
            "trace_stride": int(sweep.output.stride if sweep.output.traces else 0)}


def point_inputs(ds, **coords):
    """``(Params, Solver, Output)`` of the one point of results ``ds`` at ``coords`` (a value
    on every axis, e.g. ``axial_impact_amplitude=5e3, mode="cpd"``), from the file alone.

    Refused (ValueError) for a point that started from a saved state (its start is in another
    file) and for continuation sweeps (each point starts from the one before it)."""
    if "continuation" in ds.attrs:
        raise ValueError("a point of a continuation sweep starts from the final state of the "
                         "point before it; rerun its line (sweep_toml), not one point")
    point = ds.sel(coords) if coords else ds
    left = list(point["status"].dims)
    if left:
        raise ValueError(f"give a value on every axis; missing: {', '.join(left)}")
    values = {}
    for name in ds.attrs["fixed_parameters"].split():
        value = point[name].values.item()
        if name in JSON_PARAMETERS:
            values[name] = json.loads(value)
        elif value != FIELDS[name].default:  # a default may be one no input takes (inf)
            values[name] = value
    for name, coord in point.coords.items():
        if field_of(name) is not None and coord.ndim == 0:
            values[name] = coord.values.item()
    p = make_params(values)
    if p.initial_state == "file":
        raise ValueError("this point started from a saved state of another file (the "
                         "[initial] from_file of sweep_toml); read it with read_state")
    solver = Solver(**json.loads(ds.attrs["solver_json"]))
    return p, solver, Output(stride=int(ds.attrs["trace_stride"]))

