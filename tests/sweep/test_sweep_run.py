"""Running sweeps: identical numbers on every scheduler and chunk size, failures flagged per
point, the results file's labels and provenance, and the command line end to end."""
import hashlib
import subprocess
import sys

import netCDF4
import numpy as np
import pytest
import xarray as xr
from test_sweep_files import TINY, edit

import cpd_sweep
from cpd_sweep import cli
from cpd_sweep.model.solver import Status, chosen_step
from cpd_sweep.sweep.engine import execute
from cpd_sweep.sweep.sweepfile import parse_sweep

# 3 x 2 points, one with a light bit whose RK4 limit is far below dt: run_point raises for it.
FAILING = edit(TINY, "axial_impact_amplitude = [5e3, 0.0]",
               "bit_mass = [100.0, 0.01, 50.0]")


def data_only(ds):
    """The Dataset without global attributes (``created`` and ``history`` differ per run)."""
    return ds.drop_attrs(deep=False)


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    out = tmp_path_factory.mktemp("ref") / "tiny.nc"
    run = execute(parse_sweep(TINY), out, scheduler="synchronous", chunk_size=1, quiet=True)
    return run, xr.load_dataset(out)


@pytest.mark.parametrize("scheduler, chunk", [("synchronous", 3), ("threads", 1),
                                              ("threads", 2), ("processes", 3),
                                              ("distributed", "auto")])
def test_every_scheduler_and_chunk_size_gives_identical_numbers(reference, tmp_path, scheduler,
                                                                chunk):
    out = tmp_path / "tiny.nc"
    execute(parse_sweep(TINY), out, scheduler=scheduler, chunk_size=chunk, workers=2,
            quiet=True)
    xr.testing.assert_identical(data_only(xr.load_dataset(out)), data_only(reference[1]))


def test_a_running_dask_cluster_by_address_gives_identical_numbers(reference, tmp_path):
    from distributed import LocalCluster
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False, protocol="tcp",
                      dashboard_address=":0") as cluster:  # None means :8787 here
        assert cluster.scheduler_address.startswith("tcp://")
        execute(parse_sweep(TINY), tmp_path / "a.nc", scheduler=cluster.scheduler_address,
                quiet=True)
    xr.testing.assert_identical(data_only(xr.load_dataset(tmp_path / "a.nc")),
                                data_only(reference[1]))


def test_results_file_round_trip(reference, tmp_path):
    run, ds = reference
    assert dict(ds.sizes) == {"axial_impact_amplitude": 2, "mode": 2, "time": 61}
    assert list(ds.axial_impact_amplitude.values) == [0.0, 5000.0]     # sorted
    assert list(ds.mode.values) == ["none", "cpd"]
    assert ds.axial_impact_amplitude.attrs == {"units": "N",
                                               "long_name": "axial impact load amplitude Fa"}
    assert ds.impact_frequency.dims == ("mode",) and ds.impact_frequency.attrs["units"] == "Hz"
    assert ds.time.attrs["units"] == "s" and ds.time.values[1] == pytest.approx(25 * 2e-4)
    assert ds.Sa.dims == ("axial_impact_amplitude", "mode") and ds.Sa.attrs["units"] == "gravity"
    assert ds.rop.attrs["units"] == "m s-1" and ds.S2.attrs["units"] == "percent"
    assert ds.bit_rotary_speed.dims == ("axial_impact_amplitude", "mode", "time")
    assert ds.bit_rotary_speed.attrs["units"] == "rad s-1"
    assert ds.status.dtype == np.int8 and (ds.status.values == 0).all()
    assert list(ds.status.attrs["flag_values"]) == [0, 1, 2, 3]
    assert ds.status.attrs["flag_meanings"] == "ok non_finite failed pending"
    assert ds.axial_level.dtype == np.int8 and ds.axial_band.dtype.kind in "OU"
    # no failure; the 5 kN points' bit speed dips below zero at every blow and chatters there
    # by the paper's wear-flat switch (docs/model.md, "Numerical chatter"): a warning, not a
    # failure
    chatter = np.char.startswith(ds.message.values.astype(str), "numerical chatter")
    assert chatter.tolist() == [[False, False], [True, True]]  # Fa sorted: 0, 5 kN
    assert (ds.message.values[~chatter] == "").all()
    assert (ds.rop_gain.sel(mode="none") == 0).all()
    gain = ds.rop.sel(mode="cpd") / ds.rop.sel(mode="none") - 1
    np.testing.assert_array_equal(ds.rop_gain.sel(mode="cpd"), gain)
    assert (ds.n_nodes == 11).all() and (ds.dt == 2e-4).all()
    a = ds.attrs
    assert a["Conventions"] == "CF-1.10" and a["title"].startswith("tiny: ")
    assert a["sweep_toml"] == TINY
    assert a["sweep_sha256"] == hashlib.sha256(TINY.encode()).hexdigest()
    assert "numba=" in a["package_versions"] and "dask=" in a["package_versions"]
    assert a["git_commit"] and a["host_cpu"] and "t_end=0.3" in a["solver"]
    assert len(a["history"].splitlines()) == 2 and "run:" in a["history"]
    with netCDF4.Dataset(run.path) as nc:  # on disk: no fill on the flag, float32 traces, zlib
        assert "_FillValue" not in nc["status"].ncattrs()
        assert nc["status"].dtype == np.int8
        assert nc["bit_rotary_speed"].dtype == np.float32
        assert nc["Sa"].filters()["zlib"] and nc["bit_rotary_speed"].filters()["zlib"]


def test_a_failing_point_is_flagged_and_its_neighbours_are_unaffected(tmp_path):
    run = execute(parse_sweep(FAILING), tmp_path / "f.nc", scheduler="threads", quiet=True)
    ds = run.dataset
    st = ds.status.transpose("bit_mass", "mode").values
    assert (st[0] == 2).all() and (st[1:] == 0).all()   # bit_mass sorted: 0.01, 50, 100
    msg = str(ds.message.sel(bit_mass=0.01, mode="cpd").values)
    assert msg.startswith("ValueError: solver.dt = 0.0002 s: above the RK4 stability limit")
    assert np.isnan(ds.Sa.sel(bit_mass=0.01)).all()
    assert (ds.axial_level.sel(bit_mass=0.01) == -1).all()
    assert len(run.failures) == 2 and run.failures[0][1] == "failed"
    good = execute(parse_sweep(edit(FAILING, "0.01, ", "")), tmp_path / "g.nc",
                   scheduler="synchronous", quiet=True).dataset
    xr.testing.assert_identical(data_only(ds.sel(bit_mass=[50.0, 100.0])), data_only(good))


def test_a_non_finite_point_is_flagged(tmp_path, monkeypatch):
    import cpd_sweep.sweep.tasks as sweep_mod  # where the points are run
    real = sweep_mod.run_point

    def blows_up_at_30_hz(p, solver, output):
        r = real(p, solver, output)
        if p.impact_frequency == 30.0 and p.axial_impact_amplitude == 0.0:
            r.status = Status.non_finite
        return r
    monkeypatch.setattr(sweep_mod, "run_point", blows_up_at_30_hz)
    ds = execute(parse_sweep(TINY), tmp_path / "n.nc", scheduler="synchronous",
                 quiet=True).dataset
    assert int(ds.status.sel(mode="cpd", axial_impact_amplitude=0.0)) == 1
    assert "non-finite" in str(ds.message.sel(mode="cpd", axial_impact_amplitude=0.0).values)
    assert int((ds.status == 0).sum()) == 3


def test_python_api(tmp_path):
    f = tmp_path / "tiny.toml"
    f.write_text(TINY)
    s = cpd_sweep.load_sweep(f)
    assert s.grid.size == 4
    ds = cpd_sweep.run_sweep(s, tmp_path / "api.nc", quiet=True)
    assert ds.sizes["mode"] == 2 and (tmp_path / "api.nc").exists()
    assert not (tmp_path / "api.nc.journal").exists()


def test_cli_end_to_end(tmp_path):
    f = tmp_path / "failing.toml"
    f.write_text(FAILING)
    proc = subprocess.run([sys.executable, "-m", "cpd_sweep", str(f)], capture_output=True,
                          text=True, cwd=tmp_path, timeout=120)
    assert proc.returncode == 1, proc.stderr                   # some points failed
    assert "6/6 points" in proc.stderr and "points/s" in proc.stderr and "ETA" in proc.stderr
    assert "2 failed" in proc.stderr
    assert "failed at bit_mass = 0.01, mode = 'none': ValueError: solver.dt" in proc.stderr
    ds = xr.open_dataset(tmp_path / "results" / "tiny.nc")    # default results/<name>.nc
    assert ds.sizes["bit_mass"] == 3 and ds.status.dtype == np.int8
    ok = tmp_path / "ok.toml"
    ok.write_text(TINY)
    proc = subprocess.run([sys.executable, "-m", "cpd_sweep", "sweep", str(ok), "-o", "x/y.nc",
                           "-q", "--scheduler", "threads"], capture_output=True, text=True,
                          cwd=tmp_path, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert "points/s" not in proc.stderr and "4 points" in proc.stderr   # --quiet: no progress
    assert (tmp_path / "x" / "y.nc").exists()


def test_cli_keeps_case_files_and_rejects_sweep_options_for_them(tmp_path, capsys):
    case = tmp_path / "case.toml"
    case.write_text("[case]\nname = 'c'\n[solver]\nt_end = 0.01\n[output]\nstride = 0\n")
    assert cli.main([str(case), "--dry-run"]) == 2
    assert "--dry-run apply to sweep files" in capsys.readouterr().err
    assert cli.main(["sweep", str(case)]) == 2
    assert "this is a case file" in capsys.readouterr().err  # not "not both": it has one


def test_a_severity_table_in_the_sweep_file_grades_the_points(reference, tmp_path):
    strict = TINY + """
[severity]
description = "everything severe"
bands = ["safe", "moderate", "severe", "severe", "severe", "severe", "severe", "severe"]
Sa = {thresholds = [0.0, 1e-12, 2e-12, 3e-12, 4e-12, 5e-12, 6e-12, 7e-12]}
S1 = {thresholds = [0.0, 0.1, 0.2, 0.4, 0.6, 0.8, 1.0, 1.5]}
S2 = {thresholds = [0.0, 0.0, 1.0, 2.0, 5.0, 10.0, 15.0, 20.0]}
"""
    ds = execute(parse_sweep(strict), tmp_path / "s.nc", scheduler="synchronous",
                 quiet=True).dataset
    assert (ds.axial_level == 7).all() and (ds.axial_band == "severe").all()
    assert ds.axial_level.attrs["severity_table"] == "everything severe"
    assert not (reference[1].axial_level == 7).all()   # the default table grades differently
    with pytest.raises(ValueError, match="severity.Sa.thresholds"):
        parse_sweep(strict.replace("7e-12]", "1e-13]"))


def test_a_point_that_really_diverges_first_leaves_the_time_axis_intact(tmp_path, monkeypatch):
    """A light bit, its RK4 check disabled, diverges for real (dt far above its stability
    limit); every point has it, so the first to finish is a diverged one, on any scheduler."""
    from cpd_sweep.model import point as model
    text = edit(TINY, "axial_impact_amplitude = [5e3, 0.0]", "bit_mass = [0.01]")
    checked = model.resolve_dt
    monkeypatch.setattr(model, "resolve_dt", lambda p, chain, solver: (
        checked(p, chain, solver) if chosen_step(solver.dt) else float(solver.dt)))
    run = execute(parse_sweep(text), tmp_path / "d.nc", scheduler="synchronous",
                  chunk_size=1, quiet=True)
    ds = xr.load_dataset(run.path)
    st = ds.status.transpose("bit_mass", "mode").values
    assert (st == 1).all()
    assert np.isnan(ds.bit_rotary_speed.isel(time=-1)).all()
    # the sample times k stride dt, computed here
    np.testing.assert_allclose(ds.time.values, np.arange(61) * 25 * 2e-4, rtol=1e-12, atol=0)


def test_a_sweep_gives_the_session_its_blas_threads_back(tmp_path):
    """Sweeps hold BLAS to one thread while they run; a notebook session keeps its own count."""
    from threadpoolctl import threadpool_info, threadpool_limits

    def blas_threads():
        return [i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"]
    with threadpool_limits(limits=2, user_api="blas"):
        before = blas_threads()
        if not before or max(before) < 2:
            pytest.skip("this BLAS runs one thread only: nothing to give back")
        execute(parse_sweep(TINY), tmp_path / "b.nc", scheduler="threads", quiet=True)
        assert blas_threads() == before
