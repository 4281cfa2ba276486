"""Case file -> NetCDF, end to end: labels, units, provenance, atomic replacement, the CLI."""
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

import cpd_sweep.io
from cpd_sweep.run import run_case

ROOT = Path(__file__).resolve().parents[1]
TINY = """
[case]
name = "tiny"
description = "hard rock CPD, a short run"
preset = "hard"
[params]
axial_impact_amplitude = 5e3
torsional_impact_amplitude = 1000.0
[solver]
dt = 2e-4
t_end = 0.5
t_transient = 0.1
[output]
stride = 5
"""


def test_netcdf_round_trip(tmp_path):
    case = tmp_path / "tiny.toml"
    case.write_text(TINY)
    ds = run_case(case, tmp_path / "tiny.nc")
    back = xr.open_dataset(tmp_path / "tiny.nc")
    assert back.sizes["time"] == 2500 // 5 + 1
    for name in ("bit_axial_velocity", "bit_rotary_speed", "weight_on_bit", "hook_load",
                 "surface_torque", "depth_of_cut", "Sa", "S1"):
        assert back[name].attrs["units"] and back[name].attrs["long_name"]
    assert back["bit_rotary_speed"].attrs["units"] == "rad s-1"
    assert back["status"].dtype == np.int8 and int(back["status"]) == 0
    assert back["status"].attrs["flag_meanings"] == "ok non_finite"
    assert back.attrs["case_toml"] == TINY
    assert back.attrs["Conventions"] == "CF-1.10"
    assert "numba=" in back.attrs["package_versions"]
    np.testing.assert_array_equal(back["bit_rotary_speed"].values, ds["bit_rotary_speed"].values)


def test_failed_run_leaves_the_existing_file_alone(tmp_path, monkeypatch):
    target = tmp_path / "out.nc"
    target.write_bytes(b"precious")
    case = tmp_path / "tiny.toml"
    case.write_text(TINY)

    def broken(ds, path, encoding):  # the writer dies half-way through the file
        Path(path).write_bytes(b"half")
        raise OSError("disk full")
    monkeypatch.setattr(cpd_sweep.io, "to_netcdf4", broken)  # what writes the NetCDF file
    with pytest.raises(OSError):
        run_case(case, target)
    assert target.read_bytes() == b"precious"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.nc", "tiny.toml"]
    bad = tmp_path / "bad.toml"
    bad.write_text(TINY.replace("t_end = 0.5", "t_end = 0.05"))  # t_transient >= t_end
    with pytest.raises(ValueError, match="solver.t_transient"):
        run_case(bad, target)
    assert target.read_bytes() == b"precious"


def test_cli_end_to_end(tmp_path):
    case = tmp_path / "tiny.toml"
    case.write_text(TINY)
    out = tmp_path / "res" / "tiny.nc"
    proc = subprocess.run([sys.executable, "-m", "cpd_sweep", "run", str(case), "-o", str(out)],
                          capture_output=True, text=True, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert "status ok" in proc.stderr
    assert xr.open_dataset(out).sizes["time"] == 501
    bad = tmp_path / "bad.toml"
    bad.write_text(TINY.replace("blade_count", "x").replace("[params]", "[params]\nblade_cnt = 4"))
    proc = subprocess.run([sys.executable, "-m", "cpd_sweep", "run", str(bad)],
                          capture_output=True, text=True, cwd=tmp_path)
    assert proc.returncode == 2 and "params.blade_cnt" in proc.stderr
    assert "did you mean 'blade_count'" in proc.stderr


@pytest.mark.parametrize("name", ["soft_none", "soft_cpd", "hard_none", "hard_cpd"])
def test_shipped_case_files_are_valid(name):
    from cpd_sweep.config import load_case
    case = load_case(ROOT / "sweeps" / f"{name}.toml")
    assert case.name == name
    cpd = name.endswith("cpd")
    assert (case.params.axial_impact_amplitude, case.params.torsional_impact_amplitude) == \
        ((5e3, 1000.0) if cpd else (0.0, 0.0))
    assert case.params.intrinsic_specific_energy == (50e6 if name.startswith("soft") else 120e6)


def test_grades_in_the_file_follow_the_case_severity_table(tmp_path):
    case = tmp_path / "tiny.toml"
    case.write_text(TINY)
    default = run_case(case, tmp_path / "a.nc")
    sa = float(default["Sa"])
    assert int(default["axial_level"]) >= 0 and str(default["axial_band"].values) in (
        "safe", "moderate", "severe")
    # a user table that puts this run's Sa exactly on a level boundary: level 4, "moderate"
    thresholds = [0.0, sa / 16, sa / 8, sa / 4, sa, 2 * sa, 4 * sa, 8 * sa]
    user = TINY + f"""
[severity]
bands = ["safe", "safe", "safe", "moderate", "moderate", "severe", "severe", "severe"]
Sa = {{thresholds = {thresholds}}}
S1 = {{thresholds = [0.0, 0.1, 0.2, 0.4, 0.6, 0.8, 1.0, 1.5]}}
S2 = {{thresholds = [0.0, 0.0, 1.0, 2.0, 5.0, 10.0, 15.0, 20.0]}}
"""
    case.write_text(user)
    graded = xr.open_dataset(run_case(case, tmp_path / "b.nc") and tmp_path / "b.nc")
    assert int(graded["axial_level"]) == 4 and str(graded["axial_band"].values) == "moderate"
    case.write_text(user.replace("bands = [", "bands = [\"calm\", "))
    with pytest.raises(ValueError, match="severity.bands"):
        run_case(case, tmp_path / "c.nc")


def test_result_files_get_the_usual_permissions(tmp_path):
    """The atomic writer's temporary file is private (mkstemp, 0600); the final file must
    not be: it gets 0666 less the umask, like any file the user creates."""
    import os

    from cpd_sweep.io import write_netcdf
    old = os.umask(0o022)
    try:
        path = write_netcdf(xr.Dataset({"x": ("t", np.arange(3.0))}), tmp_path / "a.nc")
    finally:
        os.umask(old)
    assert path.stat().st_mode & 0o777 == 0o644


def test_strings_are_written_uncompressed_and_numbers_compressed():
    # HDF5 cannot filter variable-length strings; netCDF4 < 1.7 (the declared floor is 1.6)
    # refuses the request with "Filter error" on every sweep file's band labels
    from cpd_sweep.io import encoding_for
    ds = xr.Dataset({"axial_band": ("point", np.array(["safe", "severe"], dtype=object)),
                     "label": ("point", np.array(["a", "b"])),
                     "Sa": ("point", np.array([0.1, 0.2]))})
    enc = encoding_for(ds)
    assert "zlib" not in enc["axial_band"] and "zlib" not in enc["label"]
    assert enc["Sa"]["zlib"] is True


@pytest.mark.parametrize("command", ["sweep", "calibrate"])
def test_workers_is_checked_by_the_parser_for_every_command(command, capsys):
    # one check (cli.common.count) for the sweep and calibrate commands alike
    from cpd_sweep.cli import main
    with pytest.raises(SystemExit) as exc:
        main([command, "no_such_file.toml", "--workers", "0"])
    assert exc.value.code == 2
    assert "argument --workers: '0': must be a whole number >= 1" in capsys.readouterr().err
