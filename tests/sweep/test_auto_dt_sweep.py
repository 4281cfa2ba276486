"""A dt = "auto" sweep stores each point's chosen step (``dt``) and the pilot's error estimate
(``dt_error_estimate``), checked against run_point's own choice for the same point, through
the journal (resume) and in NetCDF and zarr alike; fixed-step sweeps have no such variable."""
import numpy as np
import pytest
import xarray as xr
from test_sweep_files import TINY, edit

from cpd_sweep.config import merged_params
from cpd_sweep.model.point import run_point
from cpd_sweep.model.solver import Output
from cpd_sweep.sweep.engine import execute
from cpd_sweep.sweep.records import PointRecord, decode_point, encode_point
from cpd_sweep.sweep.store import Journal, header_for, journal_path
from cpd_sweep.sweep.sweepfile import parse_sweep
from cpd_sweep.sweep.tasks import run_chunk

AUTO = edit(edit(edit(TINY, 'traces = ["bit_rotary_speed", "weight_on_bit"]\n', ""),
                 "dt = 2e-4", 'dt = "auto"\ntolerance = 0.05\npilot_time = 0.1'),
            "reference = {mode = \"none\"}\n", "")


@pytest.fixture(scope="module")
def auto_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("auto") / "a.nc"
    return parse_sweep(AUTO), execute(parse_sweep(AUTO), out, scheduler="synchronous",
                                      quiet=True).dataset


def test_each_point_stores_its_chosen_step_and_error_estimate(auto_run):
    sweep, ds = auto_run
    var = ds["dt_error_estimate"]
    assert var.dims == ds["dt"].dims and var.attrs["units"] == "1"
    assert var.attrs["tolerance"] == 0.05
    flat_dt, flat_err = ds["dt"].values.ravel(), var.values.ravel()
    for i in range(sweep.grid.size):
        p = merged_params(sweep.preset, sweep.grid.overrides(i), prefix="")
        choice = run_point(p, sweep.solver, Output(stride=0)).step_choice
        assert flat_dt[i] == choice.dt and flat_err[i] == choice.estimate
    assert np.all(flat_err > 0) and len(set(flat_dt)) > 1  # not all one default value


def test_the_estimate_survives_the_journal_and_a_resume(auto_run, tmp_path):
    sweep, whole = auto_run
    record = PointRecord(3, 0, "", np.zeros(2), dt=1e-4, dt_error=0.0123)
    assert decode_point(encode_point(record)).dt_error == 0.0123
    out = tmp_path / "r.nc"
    journal = Journal.create(journal_path(out), header_for(sweep))  # two points on disk
    journal.add(run_chunk([(i, sweep.grid.overrides(i)) for i in (0, 3)], sweep.preset,
                          sweep.solver, sweep.output.kernel_output, ()))
    journal.close()
    resumed = execute(sweep, out, resume=True, scheduler="synchronous", quiet=True).dataset
    assert "2 of 4 points on disk, 2 to compute" in resumed.attrs["history"]
    xr.testing.assert_identical(resumed["dt_error_estimate"], whole["dt_error_estimate"])


def test_zarr_stores_the_same_estimate(auto_run, tmp_path):
    _, whole = auto_run
    execute(parse_sweep(AUTO), tmp_path / "a.zarr", scheduler="synchronous", quiet=True)
    stored = xr.open_zarr(tmp_path / "a.zarr")
    np.testing.assert_array_equal(stored["dt_error_estimate"].values,
                                  whole["dt_error_estimate"].values)
    assert stored["dt_error_estimate"].attrs["units"] == "1"


def test_a_fixed_step_sweep_has_no_estimate_variable(tmp_path):
    ds = execute(parse_sweep(edit(AUTO, 'dt = "auto"', "dt = 2e-4")), tmp_path / "f.nc",
                 scheduler="synchronous", quiet=True).dataset
    assert "dt_error_estimate" not in ds and "dt" in ds


def test_an_extension_keeps_the_old_points_estimates(auto_run, tmp_path):
    # --extend reads the old points back from the results file (sweep/extend.py), the
    # estimate too: only the new points are computed, the old ones keep theirs bit for bit
    _, whole = auto_run
    out = tmp_path / "e.nc"
    execute(parse_sweep(AUTO), out, scheduler="synchronous", quiet=True)
    more = edit(AUTO, "axial_impact_amplitude = [5e3, 0.0]",
                "axial_impact_amplitude = [5e3, 0.0, 2.5e3]")
    run = execute(parse_sweep(more), out, extend=True, scheduler="synchronous", quiet=True)
    assert run.n_computed == 2 and run.n_on_disk_before == 4
    ext = run.dataset["dt_error_estimate"]
    old = whole["dt_error_estimate"]
    xr.testing.assert_identical(ext.sel(axial_impact_amplitude=old.axial_impact_amplitude), old)
    assert np.all(ext.sel(axial_impact_amplitude=2.5e3).values > 0)  # the new points: theirs
