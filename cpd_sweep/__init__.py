"""cpd_sweep: drill-string axial-torsional vibration under compound percussive drilling.

Public API: :func:`simulate` (one run -> xarray.Dataset), :func:`run_case` (case file -> NetCDF),
:func:`load_sweep` / :func:`run_sweep` (sweep file -> one NetCDF over the grid),
:func:`run_grid` / :func:`make_sweep` (the same sweep from Python arguments; :class:`UserSummary`),
:func:`make_params` / :class:`Params` (validated parameters), :class:`Solver`, :class:`Output`,
:func:`load_case`, :func:`stability_roots` (the characteristic roots of steady drilling ->
xarray.Dataset).

Layers, lowest first; each imports only its own and the ones below (tests/test_layering.py):
``numerics`` (physics-free njit), ``physics`` (njit models), ``kernels`` (the integration
loop); ``model`` (one run: parameters, chain, initial state, run_point, metrics, grading);
``config``, ``io``, ``lock`` (case files and presets, NetCDF, output locks); ``sweep`` (grids
on dask, journal, results store); ``study`` (the paper's claims, calibration, plots); and on
top ``run`` and ``cli``, which may import everything.
"""
from cpd_sweep.config import load_case
from cpd_sweep.model.params import Params, make_params
from cpd_sweep.model.root_dataset import stability_roots
from cpd_sweep.model.solver import Output, Solver, Status
from cpd_sweep.run import run_case, simulate
from cpd_sweep.sweep.api import make_sweep, run_grid
from cpd_sweep.sweep.engine import run_sweep
from cpd_sweep.sweep.summaries import UserSummary
from cpd_sweep.sweep.sweepfile import load_sweep

__all__ = ["simulate", "run_case", "run_sweep", "load_sweep", "run_grid", "make_sweep",
           "UserSummary", "make_params", "Params", "Solver",
           "Output", "Status", "load_case", "stability_roots"]
__version__ = "0.1.0"
