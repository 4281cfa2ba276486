"""cpd_sweep: drill-string axial-torsional vibration under compound percussive drilling.

Public API: :func:`simulate` (one run -> xarray.Dataset), :func:`run_case` (case file -> NetCDF),
:func:`load_sweep` / :func:`run_sweep` (sweep file -> one NetCDF over the grid),
:func:`make_params` / :class:`Params` (validated parameters), :class:`Solver`, :class:`Output`,
:func:`load_case`.
"""
from cpd_sweep.config import load_case
from cpd_sweep.model import Output, Solver, Status
from cpd_sweep.params import Params, make_params
from cpd_sweep.run import run_case, simulate
from cpd_sweep.sweep import run_sweep
from cpd_sweep.sweepfile import load_sweep

__all__ = ["simulate", "run_case", "run_sweep", "load_sweep", "make_params", "Params", "Solver",
           "Output", "Status", "load_case"]
__version__ = "0.1.0"
