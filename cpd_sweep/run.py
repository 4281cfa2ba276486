"""One-run entry points: :func:`simulate` (Python) and :func:`run_case` (a case file to NetCDF).

A single run is a sweep of size one in spirit: both call :func:`cpd_sweep.model.run_point`, the
function the sweep calls for each grid point.
"""
from __future__ import annotations

from pathlib import Path

import xarray as xr

from cpd_sweep.config import Case, load_case
from cpd_sweep.dataset import run_dataset
from cpd_sweep.io import write_netcdf
from cpd_sweep.model import Output, Solver, run_point
from cpd_sweep.params import Params, make_params
from cpd_sweep.preflight import check_case, check_run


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
    check_run(params, solver, output)  # ValueError now, not a MemoryError after the run
    result = run_point(params, solver, output)
    return run_dataset(result, params, solver, output, title=title, case_text=case_text,
                       severity=severity)


def run_case(case: Case | str | Path, out_path: str | Path) -> xr.Dataset:
    """Run a case file (or a parsed :class:`Case`) and write its NetCDF file atomically; bad
    settings or an unusable ``out_path`` raise ValueError before anything runs."""
    if not isinstance(case, Case):
        case = load_case(case)
    check_case(case, out_path)
    ds = simulate(case.params, case.solver, case.output,
                  title=f"{case.name}: {case.description}".rstrip(": "), case_text=case.text,
                  severity=case.severity)
    write_netcdf(ds, out_path)
    return ds
