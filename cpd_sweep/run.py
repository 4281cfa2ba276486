"""One-run entry points: :func:`simulate` (Python) and :func:`run_case` (a case file to NetCDF).

A single run is a sweep of size one in spirit: both call :func:`cpd_sweep.model.point.run_point`,
the function the sweep calls for each grid point.
"""
from __future__ import annotations

from pathlib import Path

import xarray as xr

from cpd_sweep.calendar_time import EPOCH_ATTR
from cpd_sweep.config import Case, load_case
from cpd_sweep.io import refuse_input_as_output, write_results_file
from cpd_sweep.lock import output_lock
from cpd_sweep.model.dataset import run_dataset
from cpd_sweep.model.params import Params, make_params
from cpd_sweep.model.point import run_point
from cpd_sweep.model.solver import Output, Solver
from cpd_sweep.model.state import State, read_state
from cpd_sweep.sweep.preflight import check_case, check_run


def simulate(params: Params | dict | None = None, solver: Solver | None = None,
             output: Output | None = None, *,
             initial: str | Path | xr.Dataset | State | None = None,
             initial_point: dict | None = None, title: str = "cpd_sweep run",
             case_text: str = "", severity=None, history: str = "",
             progress=None) -> xr.Dataset:
    """Simulate one parameter set and return a labelled Dataset.

    Parameters
    ----------
    params : Params, or a dict of overrides of the defaults (SI units; see ``params.SCHEMA``)
    solver : Solver (dt [s] or "auto", t_end [s], t_transient [s], ...); default ``Solver()``
    output : Output (trace stride); default ``Output()``
    severity : grading.SeverityTable for the levels and bands; default the shipped table
    history : the command that made the run, for the file's ``history`` attribute
    progress : called as ``progress(t, t_end)`` [s, simulated] every few seconds of simulated
        time (``model.point.PROGRESS_SLICE_S``; the result is the same, bit for bit)
    initial : start from a saved final state instead of ``params.initial_state``'s built one:
        a result file, a result Dataset or a ``state.State`` (``initial_state`` becomes
        "file"; the perturbation parameters do not apply). ``solver.t_end`` is then on the
        continued time axis (after the saved time).
    initial_point : for a result holding several states, the one to take, by coordinate
        values, e.g. ``{"axial_impact_amplitude": 5e3}``

    Returns
    -------
    xarray.Dataset with bit and top traces over ``time`` [s], 0-d summary metrics over the
    window ``t >= t_transient``, their severity levels and bands, and a ``status`` flag
    (0 ok, 1 non_finite), and the final state (``state_*`` variables) to restart from.
    """
    if not isinstance(params, Params):
        params = make_params(params)
    solver = solver or Solver()
    output = output or Output()
    check_run(params, solver, output)  # ValueError now, not a MemoryError after the run
    start = None
    if initial is not None:
        start = read_state(initial, initial_point)
        params = params.replace(initial_state="file")
    result = run_point(params, solver, output, start, progress=progress)
    return run_dataset(result, params, solver, output, title=title, case_text=case_text,
                       severity=severity, start_source=_describe(start, initial_point),
                       history=history)


def _describe(start: State | None, point: dict | None) -> str:
    if start is None:
        return ""
    where = f" at {point}" if point else ""
    return f"file {start.source}{where}: saved state at t = {start.time!r} s"


def run_case(case: Case | str | Path, out_path: str | Path,
             source: str | Path | None = None, history: str = "",
             progress=None) -> xr.Dataset:
    """Run a case file (or a parsed :class:`Case`, read from ``source``) and write its NetCDF
    file atomically, holding the output's lock (:mod:`cpd_sweep.lock`) for the run.
    ``history`` is the command line for the file's ``history`` attribute (default
    ``cpd_sweep.run_case <source>``); ``progress`` as in :func:`simulate`.

    Bad settings or an unusable ``out_path`` raise ValueError before anything runs;
    :class:`cpd_sweep.io.OutputError` if ``out_path`` is the case file itself, or another run
    is writing it."""
    if not isinstance(case, Case):
        source = source or case
        case = load_case(case)
    check_case(case, out_path)
    refuse_input_as_output(out_path, source)
    with output_lock(out_path):
        ds = simulate(case.params, case.solver, case.output, initial=case.initial,
                      initial_point=case.initial_point,
                      title=f"{case.name}: {case.description}".rstrip(": "),
                      case_text=case.text, severity=case.severity,
                      history=history or f"cpd_sweep.run_case {source or case.name}",
                      progress=progress)
        if case.time_epoch:
            ds.attrs[EPOCH_ATTR] = case.time_epoch
        write_results_file(ds, out_path)  # NetCDF, or a zarr store for -o x.zarr
    return ds
