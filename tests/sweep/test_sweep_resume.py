"""Interrupted sweeps: killed (SIGKILL) mid-run or mid-final-write, then resumed to the same file
without recomputing what was on disk; a changed sweep file refuses to resume."""
import os
import signal
import subprocess
import sys
import time

import pytest
import xarray as xr
from test_sweep_files import TINY, edit

from cpd_sweep import cli
from cpd_sweep.sweep.engine import execute
from cpd_sweep.sweep.tasks import run_chunk
from cpd_sweep.sweep.store import Journal, header_for, journal_path, read_journal
from cpd_sweep.sweep.sweepfile import parse_sweep

# 400 points of about 3 ms each (41 nodes, 0.9 s simulated): over a second of work, so the kill
# lands part-way even on a loaded machine, and short enough for the suite.
KILL = """
[sweep]
name = "kill"
preset = "hard"
[params]
element_length = 50.0
initial_bit_rotary_speed_perturbation = 0.5
[axes]
axial_impact_amplitude = {start = 0.0, stop = 5e3, num = 25}
torsional_impact_amplitude = {start = 0.0, stop = 1000.0, num = 16}
[solver]
dt = 2e-4
t_end = 0.9
t_transient = 0.1
[output]
traces = ["bit_rotary_speed"]
stride = 50
"""


def data_only(ds):
    return ds.drop_attrs(deep=False)


def sweep_cli(*args, cwd):
    return [sys.executable, "-m", "cpd_sweep", *map(str, args)]


def kill_mid_run(cmd, jpath, cwd, records=20):
    """Start the sweep command ``cmd`` and SIGKILL it once its journal ``jpath`` holds
    ``records`` points: the driver, mid-run (no handler, no flush, no cleanup)."""
    proc = subprocess.Popen(cmd, cwd=cwd, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 90
    while time.monotonic() < deadline and proc.poll() is None:
        if jpath.exists() and len(read_journal(jpath)[2]) >= records:
            break
        time.sleep(0.01)
    assert proc.poll() is None, f"finished before it could be killed: {proc.stderr.read()}"
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()


def test_killed_sweep_resumes_to_the_same_file_without_recomputing(tmp_path):
    f, out = tmp_path / "kill.toml", tmp_path / "kill.nc"
    f.write_text(KILL)
    jpath = journal_path(out)
    kill_mid_run(sweep_cli(f, "-o", out, "--scheduler", "synchronous", "--chunk-size", "1",
                           "-q", cwd=tmp_path), jpath, tmp_path)
    assert not out.exists()
    on_disk = len(read_journal(jpath)[2])
    assert 20 <= on_disk < 400
    with open(jpath, "ab") as fh:  # and a record torn by the kill, as if cut mid-write
        fh.write(b"CPJ1P\x40\x00\x00\x00\x00\x00\x00\x00half a record")
    proc = subprocess.run(sweep_cli(f, "-o", out, "--resume", "--scheduler", "threads", "-q",
                                    cwd=tmp_path), cwd=tmp_path, capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert f"({on_disk} already on disk, {400 - on_disk} computed)" in proc.stderr
    assert not jpath.exists()
    resumed = xr.load_dataset(out)
    history = resumed.attrs["history"].splitlines()
    assert len(history) == 3
    assert "run:" in history[0] and "0 of 400 points on disk, 400 to compute" in history[0]
    assert "resume:" in history[1]
    assert f"{on_disk} of 400 points on disk, {400 - on_disk} to compute" in history[1]
    assert f"finished: {400 - on_disk} points computed" in history[2]
    straight = execute(parse_sweep(KILL), tmp_path / "straight.nc", scheduler="synchronous",
                       quiet=True)
    xr.testing.assert_identical(data_only(resumed),
                                data_only(xr.load_dataset(straight.path)))
    assert resumed.attrs["sweep_sha256"] == straight.dataset.attrs["sweep_sha256"]


KILL_IN_WRITE = """
import os, signal, sys
import cpd_sweep.io
from cpd_sweep.sweep.engine import execute

def dies_half_way(ds, path, encoding):
    with open(path, "wb") as fh:
        fh.write(b"\\x89HDF half a file")
    os.kill(os.getpid(), signal.SIGKILL)

cpd_sweep.io.to_netcdf4 = dies_half_way  # what writes the NetCDF file
execute(sys.argv[1], sys.argv[2], scheduler="synchronous", quiet=True)
"""


def test_a_kill_during_the_final_write_leaves_the_old_file_and_the_journal(tmp_path):
    f, out = tmp_path / "tiny.toml", tmp_path / "tiny.nc"
    f.write_text(TINY)
    out.write_bytes(b"previous results")
    proc = subprocess.run([sys.executable, "-c", KILL_IN_WRITE, str(f), str(out)],
                          cwd=tmp_path, capture_output=True, timeout=120)
    assert proc.returncode == -signal.SIGKILL
    assert out.read_bytes() == b"previous results"   # never a torn target
    assert len(read_journal(journal_path(out))[2]) == 4   # every point is safe
    run = execute(f, out, resume=True, scheduler="synchronous", quiet=True)
    assert run.n_computed == 0 and run.n_on_disk_before == 4
    ds = xr.load_dataset(out)
    assert int((ds.status == 0).sum()) == 4 and "0 to compute" in ds.attrs["history"]
    assert not journal_path(out).exists()
    assert not list(tmp_path.glob("tiny.nc.*.tmp"))  # the torn temporary file is cleared


@pytest.fixture
def interrupted(tmp_path):
    """A sweep file and a journal holding one finished point, as after a kill."""
    f, out = tmp_path / "tiny.toml", tmp_path / "tiny.nc"
    f.write_text(TINY)
    s = parse_sweep(TINY, str(f))
    j = Journal.create(journal_path(out), header_for(s))
    j.event("run: test (killed after one point)")
    j.add(run_chunk([(2, s.grid.overrides(2))], s.preset, s.solver,
                    s.output.kernel_output, (5, 6)))
    j.close()
    return f, out


def test_resume_is_refused_when_the_sweep_file_changed(interrupted, capsys):
    f, out = interrupted
    before = journal_path(out).read_bytes()
    f.write_text(edit(TINY, "t_end = 0.3", "t_end = 0.4"))
    assert cli.main([str(f), "-o", str(out), "--resume"]) == 2
    err = capsys.readouterr().err
    assert "--resume" in err and "another version of the sweep file" in err and "sha256" in err
    assert journal_path(out).read_bytes() == before and not out.exists()
    f.write_text(TINY)  # the original file again: resumes, computing the 3 missing points
    assert cli.main([str(f), "-o", str(out), "--resume", "-q"]) == 0
    assert "1 of 4 points on disk, 3 to compute" in xr.load_dataset(out).attrs["history"]


def test_an_interrupted_run_needs_resume_or_fresh(interrupted, capsys):
    f, out = interrupted
    assert cli.main([str(f), "-o", str(out)]) == 2
    assert "holds an interrupted run" in capsys.readouterr().err
    assert cli.main([str(f), "-o", str(out), "--fresh", "-q"]) == 0
    history = xr.load_dataset(out).attrs["history"]
    assert "0 of 4 points on disk" in history and "killed after one point" not in history


def test_partial_results_mark_missing_points_pending(interrupted):
    from cpd_sweep.sweep.store import read_partial
    f, out = interrupted
    ds = read_partial(out, parse_sweep(TINY, str(f)))
    assert ds.status.dtype.kind == "i" and sorted(ds.status.values.ravel()) == [0, 3, 3, 3]
    assert (ds.message.values == "pending").sum() == 3
    assert int(ds.attrs["n_pending"]) == 3 and "killed after one point" in ds.attrs["history"]
