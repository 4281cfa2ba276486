"""Sweeps from Python: :func:`run_grid` / :func:`make_sweep`, the same sweep as a file.

The keyword arguments are the tables of a sweep file (docs/sweeps.md): ``axes``, ``params``,
``solver``, ``output``, ``severity``, ``initial``, ``continuation``; ``name``, ``description``
and ``preset`` are the ``[sweep]`` table, ``scheduler``, ``workers`` and ``chunk_size`` the
``[compute]`` one. They go through the file's own validation
(:func:`cpd_sweep.sweep.sweepfile.build_sweep`), so a call and the equivalent file make the
same :class:`~cpd_sweep.sweep.sweepfile.Sweep` and the same numbers; an error names the
argument the way a file's error names the key (``axes['pipe_length'][1] = 25000.0: ...``
where the file says ``axes.pipe_length[1] = 25000.0: ...``). The sweep's ``sweep_toml`` is
the file the call stands for (:mod:`cpd_sweep.sweep.tomltext`): it runs again with
``python -m cpd_sweep``, and its sha256 lets ``resume=True`` continue a call's journal.
"""
from __future__ import annotations

import dataclasses
import re
import tempfile
from pathlib import Path

import numpy as np

from cpd_sweep.model.solver import Solver
from cpd_sweep.sweep.axes import MAX_POINTS
from cpd_sweep.sweep.sweepfile import build_sweep
from cpd_sweep.sweep.tomltext import toml_document

# file tables whose keys are arguments of their own: [sweep] name -> name=, [compute] ...
FLAT_TABLES = ("sweep", "compute")
NESTED_TABLES = ("params", "axes", "solver", "output", "severity", "initial", "continuation")
_PATH = re.compile(r"(?<![\w/.\[\]'\"-])(" + "|".join(FLAT_TABLES + NESTED_TABLES)
                   + r")((?:\.[A-Za-z_][\w\-]*|\[\d+\])+)")
_PART = re.compile(r"\.([A-Za-z_][\w\-]*)|(\[\d+\])")


def argument_path(message: str) -> str:
    """A sweep-file error as the Python arguments name it: ``axes.mode.impact_frequency`` ->
    ``axes['mode']['impact_frequency']``, ``sweep.preset`` -> ``preset``, ``compute.workers``
    -> ``workers``; list indices stay as they are."""
    def python(m):
        table, rest = m.group(1), m.group(2)
        parts = [(f"[{p[0]!r}]" if p[0] else p[1]) for p in _PART.findall(rest)]
        if table in FLAT_TABLES:
            return parts[0][2:-2] + "".join(parts[1:])
        return table + "".join(parts)
    return _PATH.sub(python, message)


def plain(value):
    """Python values from numpy arrays and scalars (and tuples as lists), recursively."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    if isinstance(value, dict):
        return {k: plain(v) for k, v in value.items()}
    return value


def sweep_document(axes, params=None, *, preset=None, solver=None, output=None,
                   scheduler=None, workers=None, chunk_size=None, name="grid",
                   description="", severity=None, initial=None, continuation=None) -> dict:
    """The sweep file's tables (a dict, in file order) that the arguments stand for."""
    if isinstance(solver, Solver):
        solver = dataclasses.asdict(solver)
    head = {"name": name, **({"description": description} if description else {}),
            **({"preset": preset} if preset is not None else {})}
    compute = {k: v for k, v in (("scheduler", scheduler), ("workers", workers),
                                 ("chunk_size", chunk_size)) if v is not None}
    doc = {"sweep": head, "params": params or {}, "axes": axes, "solver": solver or {},
           "output": output or {}, "compute": compute, "severity": severity,
           "initial": initial, "continuation": continuation}
    # empty optional tables are left out, as a file leaves them out
    return plain({k: v for k, v in doc.items() if v is not None and (v != {} or k == "axes")})


def make_sweep(axes, params=None, *, summaries=(), max_points: int = MAX_POINTS,
               **tables):
    """The validated :class:`~cpd_sweep.sweep.sweepfile.Sweep` of :func:`run_grid`'s
    arguments (nothing runs); ValueError naming the argument."""
    doc = sweep_document(axes, params, **tables)
    try:
        from cpd_sweep.sweep.summaries import check_summaries
        return build_sweep(doc, toml_document, "", max_points,
                           check_summaries(summaries, doc.get("output", {})))
    except ValueError as exc:
        raise ValueError(argument_path(str(exc))) from None


def run_grid(axes, params=None, *, preset=None, solver=None, output=None, scheduler=None,
             out=None, workers=None, chunk_size=None, name="grid", description="",
             severity=None, initial=None, continuation=None, summaries=(),
             resume=False, fresh=False, quiet=False, max_points=MAX_POINTS):
    """Run a sweep given as Python values; return its results as an xarray.Dataset.

    Parameters
    ----------
    axes : dict
        One entry per dimension, as ``[axes]`` in a file: ``{"axial_impact_amplitude": [0,
        5e3], "mode": {"labels": ["none", "cpd"], "impact_frequency": [20.0, 20.0]},
        "pipe_length": {"start": 1e3, "stop": 2e3, "num": 3}}`` (lists, numpy arrays, ranges,
        label axes, ties, sampled axes; SI units). The order is the order of the dimensions.
    params : dict, overrides of the preset (SI units), as ``[params]``
    preset : str, a shipped preset (``cpd_sweep/presets``); None: the schema's defaults
    solver : a :class:`~cpd_sweep.model.solver.Solver` or a dict as ``[solver]``
    output : dict as ``[output]`` (summary, traces, stride, reference, save_state, analysis)
    scheduler : "threads" (the default: the kernels release the GIL), "distributed" (a
        LocalCluster), "synchronous", "processes" or the address of a running dask scheduler;
        ``workers``, ``chunk_size`` as in ``[compute]``
    out : path of the results file (NetCDF); None keeps the results in memory only (the run
        goes through a temporary folder). With a path, ``resume=True`` continues an
        interrupted call with the same arguments, and ``fresh=True`` discards its journal.
    name, description : the ``[sweep]`` table (the title of the results)
    severity, initial, continuation : the tables of the same names
    summaries : user summaries, functions of the stored traces
        (:class:`cpd_sweep.sweep.summaries.UserSummary`), computed per point
    quiet : no progress line; max_points : the grid size limit (default 10**6)

    Returns
    -------
    xarray.Dataset : the results, the same as from the equivalent sweep file

    Errors name the argument: ``axes['axial_impact_amplitud']: unknown parameter ...``.
    With the "processes" or "distributed" scheduler, call it under
    ``if __name__ == "__main__":`` in scripts.
    """
    from cpd_sweep.sweep.engine import execute

    sweep = make_sweep(axes, params, preset=preset, solver=solver, output=output,
                       scheduler=scheduler, workers=workers, chunk_size=chunk_size, name=name,
                       description=description, severity=severity, initial=initial,
                       continuation=continuation, summaries=summaries, max_points=max_points)
    options = dict(resume=resume, fresh=fresh, quiet=quiet, command="run_grid")
    if out is not None:
        return execute(sweep, out, **options).dataset
    if resume or fresh:
        raise ValueError("resume, fresh: need out= (the results file whose journal to "
                         "continue or discard)")
    with tempfile.TemporaryDirectory(prefix=f"cpd_sweep_{sweep.name}.") as tmp:
        return execute(sweep, Path(tmp) / f"{sweep.name}.nc", **options).dataset
