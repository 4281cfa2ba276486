"""One-run entry points: :func:`simulate` (Python) and :func:`run_case` (a case file to NetCDF).

A single run is a sweep of size one in spirit: both call :func:`cpd_sweep.model.run_point`, the
function the sweep calls for each grid point.
"""
from __future__ import annotations

from pathlib import Path

import xarray as xr

from cpd_sweep.config import Case, load_case
from cpd_sweep.dataset import run_dataset
from cpd_sweep.io import refuse_input_as_output, write_netcdf
from cpd_sweep.lock import output_lock
from cpd_sweep.model import Output, Solver, run_point
from cpd_sweep.params import Params, make_params


def simulate(params: Params | dict | None = None, solver: Solver | None = None,
             output: Output | None = None, *, title: str = "cpd_sweep run",
             case_text: str = "", severity=None) -> xr.Dataset:
    """Simulate one parameter set and return a labelled Dataset.

    Parameters
    ----------
    params : Params, or a dict of overrides of the defaults (SI units; see ``params.SCHEMA``)
    solver : Solver (dt [s] or "auto", t_end [s], t_transient [s], ...); default ``Solver()``
    output : Output (trace stride); default ``Output()``
    severity : grading.SeverityTable for the levels and bands; default the shipped table

    Returns
    -------
    xarray.Dataset with bit and top traces over ``time`` [s], 0-d summary metrics over the
    window ``t >= t_transient``, their severity levels and bands, and a ``status`` flag
    (0 ok, 1 non_finite).
    """
    if not isinstance(params, Params):
        params = make_params(params)
    solver = solver or Solver()
    output = output or Output()
    result = run_point(params, solver, output)
    return run_dataset(result, params, solver, output, title=title, case_text=case_text,
                       severity=severity)


def run_case(case: Case | str | Path, out_path: str | Path,
             source: str | Path | None = None) -> xr.Dataset:
    """Run a case file (or a parsed :class:`Case`, read from ``source``) and write its NetCDF
    file atomically, holding the output's lock (:mod:`cpd_sweep.lock`) for the run.

    Refused (:class:`cpd_sweep.io.OutputError`) before anything runs if ``out_path`` is the
    case file itself, or another run is writing it."""
    if not isinstance(case, Case):
        source = source or case
        case = load_case(case)
    refuse_input_as_output(out_path, source)
    with output_lock(out_path):
        ds = simulate(case.params, case.solver, case.output,
                      title=f"{case.name}: {case.description}".rstrip(": "),
                      case_text=case.text, severity=case.severity)
        write_netcdf(ds, out_path)
    return ds
