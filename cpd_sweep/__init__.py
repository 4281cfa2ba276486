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
from importlib import import_module

# The public names, imported on first use (PEP 562) so that ``import cpd_sweep`` and the
# command line's first output (``--help``, ``--version``, a sweep's first progress line) do not
# wait seconds for numba, xarray and dask.
_API = {"simulate": "cpd_sweep.run", "run_case": "cpd_sweep.run",
        "run_sweep": "cpd_sweep.sweep.engine", "load_sweep": "cpd_sweep.sweep.sweepfile",
        "run_grid": "cpd_sweep.sweep.api", "make_sweep": "cpd_sweep.sweep.api",
        "UserSummary": "cpd_sweep.sweep.summaries",
        "make_params": "cpd_sweep.model.params", "Params": "cpd_sweep.model.params",
        "Solver": "cpd_sweep.model.solver", "Output": "cpd_sweep.model.solver",
        "Status": "cpd_sweep.model.solver", "load_case": "cpd_sweep.config",
        "stability_roots": "cpd_sweep.model.root_dataset"}
__all__ = list(_API)
__version__ = "0.1.0"


def __getattr__(name: str):
    if name in _API:
        value = getattr(import_module(_API[name]), name)
        globals()[name] = value
        return value
    try:  # a subpackage or module as an attribute (``cpd_sweep.study``), as before
        return import_module(f"{__name__}.{name}")
    except ModuleNotFoundError as exc:
        if exc.name != f"{__name__}.{name}":  # a module that exists but fails to import
            raise
        raise AttributeError(f"module 'cpd_sweep' has no attribute {name!r}") from None


def __dir__():
    return sorted(list(globals()) + list(_API))
