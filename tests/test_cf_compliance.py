"""The result files against the CF conventions 1.10, as compliance-checker (IOOS) reads them:
a single-run file and a sweep file (numeric and label axes, traces, the reference gain).

By default one failure is allowed: compliance-checker's own rule that a dimension called
``time`` must carry ``standard_name = "time"``, which requires calendar units ("s since
<epoch>") and turns the simulated time into dates in every reader; CF itself identifies a time
coordinate by such units and names no dimension. With ``[output] time_epoch`` the files take
that calendar form and must pass with no message at all, and ``io.open_results`` must give back
the same seconds (docs/sweeps.md, "CF conventions of the result files").
"""
import json

import numpy as np
import pytest
import xarray as xr
from sweep.test_sweep_files import TINY as SWEEP
from test_io_cli import TINY as CASE

from cpd_sweep.io import open_results
from cpd_sweep.run import run_case
from cpd_sweep.sweep.engine import execute
from cpd_sweep.sweep.sweepfile import parse_sweep

runner = pytest.importorskip(
    "compliance_checker.runner",
    reason="compliance-checker is not installed (pip install -e '.[test]')")

ALLOWED = {"Coordinate variable 'time' should have standard_name='time', found: 'None'"}


def cf_problems(path, tmp_path) -> dict:
    """``{"errors": [...], "warnings": [...]}``: the messages of the failed high- and
    medium-priority CF 1.10 checks (what the command line prints as errors and warnings)."""
    suite = runner.CheckSuite()
    suite.load_all_available_checkers()
    report = tmp_path / f"{path.stem}_cf.json"
    runner.ComplianceChecker.run_checker(str(path), ["cf:1.10"], 0, "normal",
                                         output_filename=str(report),
                                         output_format="json_new")
    result = json.loads(report.read_text())[str(path)]["cf:1.10"]
    out = {}
    for key, level in (("errors", "high_priorities"), ("warnings", "medium_priorities")):
        out[key] = sorted({m for r in result[level] if r["value"][0] < r["value"][1]
                           for m in r["msgs"]})
    return out


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("cf")
    case = tmp / "case.toml"
    case.write_text(CASE)
    run_case(case, tmp / "case.nc")
    execute(parse_sweep(SWEEP), tmp / "sweep.nc", quiet=True)
    epoch = '[output]\ntime_epoch = "2000-01-01"\n'
    case.write_text(CASE.replace("[output]\n", epoch))
    run_case(case, tmp / "case_epoch.nc")
    execute(parse_sweep(SWEEP.replace("[output]\n", epoch)), tmp / "sweep_epoch.nc", quiet=True)
    return tmp


@pytest.mark.parametrize("name", ["case", "sweep"])
def test_result_files_pass_the_cf_checker(files, name, tmp_path):
    found = cf_problems(files / f"{name}.nc", tmp_path)
    assert found["warnings"] == []
    assert set(found["errors"]) <= ALLOWED, found["errors"]


@pytest.mark.parametrize("name", ["case", "sweep"])
def test_the_cf_attributes_a_reader_relies_on(files, name):
    with xr.open_dataset(files / f"{name}.nc") as ds:
        assert "_FillValue" not in ds.time.encoding or ds.time.encoding["_FillValue"] is None
        assert ds.attrs["history"] and ds.attrs["references"] and ds.attrs["comment"]
        assert ds.Sa.attrs["units"] == "gravity"
        assert ds.Sa.attrs["cell_methods"] == "analysis_time: root_mean_square"
        assert ds.bit_speed_max.attrs["cell_methods"] == "analysis_time: maximum"
        assert ds.analysis_time.attrs["window_start"] == pytest.approx(0.1)
        assert list(ds.axial_level.attrs["flag_values"]) == list(range(-1, 8))
        assert ds.axial_level.attrs["flag_meanings"].split()[0] == "undefined"
        assert ds.axial_level.dtype.kind == "i"  # -1 stays -1: no _FillValue masking


@pytest.mark.parametrize("name", ["case", "sweep"])
def test_calendar_time_files_pass_the_cf_checker_without_a_message(files, name, tmp_path):
    assert cf_problems(files / f"{name}_epoch.nc", tmp_path) == {"errors": [], "warnings": []}


@pytest.mark.parametrize("name", ["case", "sweep"])
def test_calendar_time_reads_back_as_the_same_seconds(files, name):
    plain, epoch = open_results(files / f"{name}.nc"), open_results(files / f"{name}_epoch.nc")
    for coord in ("time", "analysis_time"):
        assert epoch[coord].attrs["units"] == "s"
        np.testing.assert_array_equal(epoch[coord].values, plain[coord].values)
    with xr.open_dataset(files / f"{name}_epoch.nc") as raw:  # a plain reader: dates
        assert raw.time.attrs["standard_name"] == "time"
        t0 = np.datetime64("2000-01-01T00:00:00")
        seconds = (raw.time.values - t0) / np.timedelta64(1, "s")
        np.testing.assert_allclose(seconds, plain.time.values, rtol=0, atol=1e-6)
