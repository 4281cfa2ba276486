"""The result files against the CF conventions 1.10, as compliance-checker (IOOS) reads them:
a single-run file and a sweep file (numeric and label axes, traces, the reference gain).

The one failure allowed is compliance-checker's own rule that a dimension called ``time`` must
carry ``standard_name = "time"``, which would require calendar units ("s since <epoch>") and
turn the simulated time into dates in every reader; CF itself identifies a time coordinate by
such units and names no dimension (docs/sweeps.md, "CF conventions of the result files").
"""
import json

import pytest
import xarray as xr
from sweep.test_sweep_files import TINY as SWEEP
from test_io_cli import TINY as CASE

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
