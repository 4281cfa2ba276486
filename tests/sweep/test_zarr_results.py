"""Zarr results (-o x.zarr): a store allocated at the start that shows finished points while
the sweep runs, survives a kill -9 with exactly the computed points ok, and resumes to the
uninterrupted run bit for bit; an unknown suffix is refused."""
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import xarray as xr
from test_sweep_files import TINY, edit
from test_sweep_resume import KILL, data_only, sweep_cli

from cpd_sweep import cli
from cpd_sweep.sweep.engine import execute
from cpd_sweep.sweep.journal import journal_path, read_journal
from cpd_sweep.sweep.sweepfile import parse_sweep



def same_values(a, b, names=None):
    """Every variable of ``a`` (or those in ``names``) equal in ``b`` bit for bit (NaN equal
    to NaN); strings compared as text (zarr reads them back as numpy StringDType)."""
    for name in names or a.variables:
        x, y = a[name].values, b[name].values
        if x.dtype.kind in "fiub":
            assert x.dtype == y.dtype and np.array_equal(x, y, equal_nan=x.dtype.kind == "f"), name
        else:
            assert list(map(str, x.ravel())) == list(map(str, y.ravel())), name


def ok_count(out):
    try:
        with xr.open_zarr(out) as ds:
            return int((ds.status.values == 0).sum())
    except Exception:  # noqa: BLE001 (not allocated yet)
        return 0


@pytest.mark.parametrize("text", [TINY, edit(TINY, "[output]\n", "[output]\nsave_state = true\n")],
                         ids=["tiny", "saved_states"])  # states: the store is swapped at the end
def test_a_zarr_store_not_an_hdf5_file_and_the_same_values_as_netcdf(tmp_path, text):
    s = parse_sweep(text)
    out = tmp_path / "tiny.zarr"
    run = execute(s, out, quiet=True)
    assert out.is_dir() and (out / "zarr.json").is_file()  # a zarr v3 store, not HDF5
    assert not journal_path(out).exists()
    nc = xr.load_dataset(execute(s, tmp_path / "tiny.nc", quiet=True).path)
    with xr.open_zarr(out) as z:
        assert set(z.variables) == set(nc.variables)
        same_values(nc, z.load())
        assert z.attrs["n_ok"] == 4 and z.attrs["n_pending"] == 0
        assert "finished: 4 points computed" in z.attrs["history"]
    same_values(run.dataset, nc)


def test_a_case_run_writes_zarr_too(tmp_path):
    from test_io_cli import TINY as CASE
    f, out = tmp_path / "case.toml", tmp_path / "case.zarr"
    f.write_text(CASE)
    assert cli.main(["run", str(f), "-o", str(out)]) == 0
    assert (out / "zarr.json").is_file()
    with xr.open_zarr(out) as ds:
        assert ds.sizes["time"] > 1


@pytest.mark.parametrize("name", ["x.h5", "x.zar", "x.netcdf"])
def test_an_unknown_suffix_is_refused_naming_the_key(tmp_path, capsys, name):
    f = tmp_path / "tiny.toml"
    f.write_text(TINY)
    assert cli.main([str(f), "-o", str(tmp_path / name)]) == 2
    err = capsys.readouterr().err
    assert "-o" in err and ".nc, .zarr" in err and os.path.splitext(name)[1] in err
    f.write_text(edit(TINY, "[output]\n", f"[output]\npath = \"{tmp_path / name}\"\n"))
    assert cli.main([str(f)]) == 2
    err = capsys.readouterr().err
    assert "output.path" in err and ".nc, .zarr" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["tiny.toml"]  # nothing created


def test_output_path_in_the_file_chooses_the_store(tmp_path):
    f, out = tmp_path / "tiny.toml", tmp_path / "from_file.zarr"
    f.write_text(edit(TINY, "[output]\n", f"[output]\npath = \"{out}\"\n"))
    assert cli.main([str(f), "-q"]) == 0
    assert (out / "zarr.json").is_file()


def test_a_killed_zarr_sweep_shows_exactly_its_computed_points_and_resumes(tmp_path):
    f, out = tmp_path / "kill.toml", tmp_path / "kill.zarr"
    f.write_text(KILL)
    jpath = journal_path(out)
    proc = subprocess.Popen(sweep_cli(f, "-o", out, "--scheduler", "synchronous",
                                      "--chunk-size", "1", "-q", cwd=tmp_path),
                            cwd=tmp_path, stderr=subprocess.PIPE, text=True)
    deadline, seen = time.monotonic() + 120, 0
    while time.monotonic() < deadline and proc.poll() is None:
        seen = ok_count(out)  # a plain open_zarr, while the sweep runs
        if seen >= 20:
            break
        time.sleep(0.05)
    assert proc.poll() is None, f"finished before it could be killed: {proc.stderr.read()}"
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert seen >= 20
    journal = read_journal(jpath).points
    straight = execute(parse_sweep(KILL), tmp_path / "straight.zarr", scheduler="synchronous",
                       quiet=True)
    ref = xr.load_dataset(straight.path, engine="zarr")
    with xr.open_zarr(out) as killed:  # the store opens, and reads whole
        killed = killed.load()
    status = killed.status.values.ravel()
    ok = set(np.flatnonzero(status == 0).tolist())
    assert ok and ok <= set(journal) and len(ok) < 400
    assert set(np.unique(status).tolist()) <= {0, 3}  # ok or pending, nothing half-written
    flat = {n: v for n, v in killed.data_vars.items()}
    for name in ("S1", "Sa", "rop", "bit_rotary_speed", "dt", "n_steps"):
        mine = flat[name].values.reshape(400, -1)
        theirs = ref[name].values.reshape(400, -1)
        okl = sorted(ok)
        assert np.array_equal(mine[okl], theirs[okl]), name  # the computed values, bit for bit
        if mine.dtype.kind == "f":  # elsewhere NaN, or a value written before the kill cut
            assert (np.isnan(mine) | (mine == theirs)).all(), name  # its status write off
    proc = subprocess.run(sweep_cli(f, "-o", out, "--resume", "--scheduler", "threads", "-q",
                                    cwd=tmp_path), cwd=tmp_path, capture_output=True,
                          text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert f"({len(journal)} already on disk, {400 - len(journal)} computed)" in proc.stderr
    assert not jpath.exists()
    resumed = xr.load_dataset(out, engine="zarr")
    xr.testing.assert_identical(data_only(resumed), data_only(ref))
    assert len(resumed.attrs["history"].splitlines()) == 3


KILL_IN_A_WRITE = """
import os, signal, sys
from cpd_sweep.sweep import zarrstore
from cpd_sweep.sweep.engine import execute

real, calls = zarrstore.put, []

def dies_half_way(arrays, ds, names, region):
    calls.append(names)  # two calls per region write: the data, then the status
    if len(calls) == 2:
        os.kill(os.getpid(), signal.SIGKILL)
    return real(arrays, ds, names, region)

zarrstore.put = dies_half_way
execute(sys.argv[1], sys.argv[2], scheduler="synchronous", chunk_size=1, quiet=True)
"""


def test_a_kill_between_a_writes_data_and_its_status_leaves_no_false_ok(tmp_path):
    """Killed inside the first region write, after its data and before its status: the store
    opens, no point reads ok without its values, and --resume completes it computing
    nothing."""
    f, out = tmp_path / "tiny.toml", tmp_path / "tiny.zarr"
    f.write_text(TINY)
    proc = subprocess.run([sys.executable, "-c", KILL_IN_A_WRITE, str(f), str(out)],
                          cwd=tmp_path, capture_output=True, timeout=300)
    assert proc.returncode == -signal.SIGKILL, proc.stderr
    ref = xr.load_dataset(execute(parse_sweep(TINY), tmp_path / "ref.zarr", quiet=True).path,
                          engine="zarr")
    with xr.open_zarr(out) as ds:
        ds = ds.load()
    ok = ds.status.values == 0
    assert (ds.status.values[~ok] == 3).all()
    for name in ("S1", "rop", "weight_on_bit", "n_steps"):  # an ok point has its values
        assert np.array_equal(ds[name].values[ok], ref[name].values[ok]), name
    assert len(read_journal(journal_path(out)).points) == 4
    run = execute(f, out, resume=True, scheduler="synchronous", quiet=True)
    assert run.n_computed == 0 and run.n_on_disk_before == 4
    xr.testing.assert_identical(data_only(xr.load_dataset(out, engine="zarr")), data_only(ref))
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".tmp")]


def test_resume_from_the_status_of_a_store_whose_journal_is_gone(tmp_path):
    """A zarr store with pending points and no journal (deleted, or the store copied
    elsewhere): --resume takes the points the store shows as done and computes the rest."""
    import zarr
    f, out = tmp_path / "tiny.toml", tmp_path / "tiny.zarr"
    f.write_text(TINY)
    ref = execute(parse_sweep(TINY), tmp_path / "ref.zarr", quiet=True)
    execute(f, out, quiet=True)
    status = zarr.open_array(out / "status", mode="r+")
    status[1, :] = 3  # two points pending again (their values are overwritten on resume)
    assert not journal_path(out).exists()
    run = execute(f, out, resume=True, quiet=True)
    assert run.n_on_disk_before == 2 and run.n_computed == 2
    done = xr.load_dataset(out, engine="zarr")
    xr.testing.assert_identical(data_only(done), data_only(xr.load_dataset(ref.path,
                                                                           engine="zarr")))
    history = done.attrs["history"].splitlines()
    assert "run:" in history[0] and "resume:" in history[2] and len(history) == 4
    assert "2 of 4 points on disk, 2 to compute" in history[2]
