"""Faults during a run: bad run arguments, -o naming the input, two writers on one output,
--resume with nothing to resume, a failed start, a full disk, a damaged journal, kill -9 at
random moments. In each, no result is ever replaced by a worse one."""
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import xarray as xr
from test_io_cli import TINY as CASE
from test_sweep_files import TINY
from test_sweep_resume import KILL, data_only

from cpd_sweep import cli
from cpd_sweep.io import OutputError
from cpd_sweep.lock import lock_path, output_lock
from cpd_sweep.sweep import engine as sweep_mod
from cpd_sweep.sweep import schedule
from cpd_sweep.sweep.engine import IncompleteSweep, execute
from cpd_sweep.sweep.tasks import run_chunk
from cpd_sweep.sweep.journal import MAGIC, Journal, journal_path, read_journal
from cpd_sweep.sweep.store import header_for
from cpd_sweep.sweep.sweepfile import parse_sweep

PREVIOUS = b"previous results"
# The kill sweep cut to 100 points (about 0.5 s of compute): the random-kill runs' size.
KILL_100 = KILL.replace("stop = 1000.0, num = 16", "stop = 1000.0, num = 4")
assert KILL_100 != KILL


def sweep_cli(*args):
    return [sys.executable, "-m", "cpd_sweep", *map(str, args)]


@pytest.fixture
def tiny(tmp_path):
    """The tiny sweep file and an output path holding a previous result."""
    f, out = tmp_path / "tiny.toml", tmp_path / "tiny.nc"
    f.write_text(TINY)
    out.write_bytes(PREVIOUS)
    return f, out


@pytest.fixture(scope="module")
def tiny_reference(tmp_path_factory):
    """The tiny sweep run straight through (synchronous)."""
    out = tmp_path_factory.mktemp("ref") / "tiny.nc"
    return xr.load_dataset(execute(parse_sweep(TINY), out, quiet=True).path)


# --- 1. run arguments; pending points are never "ok" ---------------------------------------

@pytest.mark.parametrize("value", ["0", "-3", "x", "1.5", ""])
def test_a_bad_chunk_size_is_refused_and_runs_nothing(tiny, capsys, value):
    f, out = tiny
    assert cli.main([str(f), "-o", str(out), "--chunk-size", value]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: --chunk-size: ") and "Traceback" not in err
    assert out.read_bytes() == PREVIOUS and not journal_path(out).exists()


@pytest.mark.parametrize("value", [0, -3, "x", 1.5, True])
def test_a_bad_chunk_size_from_python_names_the_argument(tiny, value):
    f, out = tiny
    with pytest.raises(ValueError, match="chunk_size"):
        execute(f, out, chunk_size=value, quiet=True)
    with pytest.raises(ValueError, match="workers"):
        execute(f, out, workers=0, quiet=True)
    assert out.read_bytes() == PREVIOUS and not journal_path(out).exists()


def test_a_run_ending_with_pending_points_fails_and_keeps_the_old_file(tiny, monkeypatch,
                                                                       capsys):
    f, out = tiny
    real = sweep_mod._fan_out

    def loses_chunks(chunks, *args, **kw):  # as if the scheduler dropped all but one task
        real(chunks[:1], *args, **kw)
    monkeypatch.setattr(sweep_mod, "_fan_out", loses_chunks)
    with pytest.raises(IncompleteSweep, match="3 of 4 points"):
        execute(f, out, chunk_size=1, quiet=True)
    assert out.read_bytes() == PREVIOUS
    assert len(read_journal(journal_path(out)).points) == 1
    assert cli.main([str(f), "-o", str(out), "--resume", "-q"]) == 1  # still loses them
    assert "not computed" in capsys.readouterr().err and out.read_bytes() == PREVIOUS
    monkeypatch.setattr(sweep_mod, "_fan_out", real)
    assert cli.main([str(f), "-o", str(out), "--resume", "-q"]) == 0
    assert int(xr.load_dataset(out).attrs["n_ok"]) == 4


# --- 2. -o is the input file -------------------------------------------------------------

@pytest.mark.parametrize("kind", ["same", "symlink", "hardlink"])
@pytest.mark.parametrize("text", [TINY, CASE], ids=["sweep", "case"])
def test_an_output_that_is_the_input_file_is_refused(tmp_path, capsys, kind, text):
    f = tmp_path / "in.toml"
    f.write_text(text)
    out = {"same": f, "symlink": tmp_path / "out.nc", "hardlink": tmp_path / "out.nc"}[kind]
    if kind == "symlink":
        out.symlink_to(f)
    elif kind == "hardlink":
        os.link(f, out)
    assert cli.main([str(f), "-o", str(out)]) == 2
    opening, err = capsys.readouterr().err.split("\n", 1)  # "tiny: reading ..., then ...", then
    assert opening.startswith(f"tiny: reading {f}, then ")
    assert err.startswith(f"error: -o {out}: is the input file") and "Traceback" not in err
    assert f.read_text() == text and not journal_path(out).exists()


# --- 3. one writer per output --------------------------------------------------------------

def test_a_second_run_on_a_live_output_is_refused_and_touches_nothing(tmp_path, capsys):
    f, out = tmp_path / "kill.toml", tmp_path / "kill.nc"
    f.write_text(KILL)
    out.write_bytes(PREVIOUS)
    jpath = journal_path(out)
    live = subprocess.Popen(sweep_cli(f, "-o", out, "--scheduler", "synchronous",
                                      "--chunk-size", "1", "-q"), cwd=tmp_path,
                            stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 90
    while time.monotonic() < deadline and live.poll() is None:
        if jpath.exists() and len(read_journal(jpath).points) >= 5:
            break
        time.sleep(0.01)
    assert live.poll() is None, f"finished before the second run: {live.stderr.read()}"
    for extra in ([], ["--fresh"], ["--resume"]):
        before = jpath.read_bytes()
        assert cli.main([str(f), "-o", str(out), "-q", *extra]) == 2
        err = capsys.readouterr().err
        assert f"another run (pid {live.pid}, started " in err and f"is writing {out}" in err
        assert jpath.read_bytes().startswith(before)  # not truncated, only grown by the live run
        assert out.read_bytes() == PREVIOUS
    os.kill(live.pid, signal.SIGKILL)  # the kernel drops the lock: no stale lock after kill -9
    live.wait()
    on_disk = len(read_journal(jpath).points)
    assert cli.main([str(f), "-o", str(out), "--resume", "--scheduler", "threads", "-q"]) == 0
    ds = xr.load_dataset(out)
    assert int(ds.attrs["n_ok"]) == 400 and f"{on_disk} of 400 points on disk" in \
        ds.attrs["history"]
    assert not lock_path(out).exists() and not jpath.exists()


def test_a_case_run_takes_the_same_lock(tmp_path, capsys):
    f, out = tmp_path / "case.toml", tmp_path / "case.nc"
    f.write_text(CASE)
    out.write_bytes(PREVIOUS)
    with output_lock(out):
        assert cli.main([str(f), "-o", str(out)]) == 2
        assert f"another run (pid {os.getpid()}, started " in capsys.readouterr().err
        with pytest.raises(OutputError, match="another run"):
            execute(parse_sweep(TINY), out, quiet=True)
    assert out.read_bytes() == PREVIOUS and not journal_path(out).exists()
    assert not lock_path(out).exists()  # released and removed


def test_a_rival_that_opened_the_lock_file_before_its_removal_does_not_hold_it(tmp_path,
                                                                            monkeypatch):
    """The holder removes the lock file on release. A rival that opened the file just before
    (and got the CPU only after) locks a dead inode: it must notice and lock the live file,
    or two runs would both believe they hold the lock."""
    out = tmp_path / "x.nc"
    with output_lock(out):
        stale = os.open(lock_path(out), os.O_RDWR)  # the rival's open, before the removal
    real_open, calls = os.open, []

    def rival_open(*args, **kw):  # the rival's first open is the one it did back then
        if not calls:
            calls.append(args)
            return stale
        return real_open(*args, **kw)
    monkeypatch.setattr(os, "open", rival_open)
    with output_lock(out):
        monkeypatch.setattr(os, "open", real_open)
        with pytest.raises(OutputError, match="another run"):
            with output_lock(out):
                pass
    assert calls


# --- 4. --resume with nothing to resume ---------------------------------------------------

def test_resume_of_a_complete_result_leaves_it_untouched(tmp_path, capsys):
    f, out = tmp_path / "tiny.toml", tmp_path / "tiny.nc"
    f.write_text(TINY)
    assert cli.main([str(f), "-o", str(out), "-q"]) == 0
    done, mtime = out.read_bytes(), out.stat().st_mtime_ns
    assert cli.main([str(f), "-o", str(out), "--resume", "-q"]) == 0
    assert f"nothing to resume: {out} is complete" in capsys.readouterr().err
    assert out.read_bytes() == done and out.stat().st_mtime_ns == mtime
    f.write_text(TINY.replace("t_end = 0.3", "t_end = 0.4"))  # another sweep now
    assert cli.main([str(f), "-o", str(out), "--resume", "-q"]) == 2
    assert "no interrupted run of this sweep" in capsys.readouterr().err
    assert out.read_bytes() == done


def test_resume_with_no_journal_and_no_result_is_refused(tiny, capsys):
    f, out = tiny  # the previous file is not a result of this sweep
    assert cli.main([str(f), "-o", str(out), "--resume"]) == 2
    assert "no interrupted run of this sweep" in capsys.readouterr().err
    assert out.read_bytes() == PREVIOUS and not journal_path(out).exists()


# --- 6. a failed start leaves nothing behind -----------------------------------------------

def test_an_unreachable_scheduler_fails_fast_and_leaves_nothing_behind(tiny, capsys):
    f, out = tiny
    assert cli.main([str(f), "-o", str(out), "--scheduler", "tcp://127.0.0.1:1", "-q"]) == 2
    err = capsys.readouterr().err
    assert f"no dask scheduler answered within {schedule.CONNECT_TIMEOUT_S:g} s" in err
    assert schedule.CONNECT_TIMEOUT_S <= 10  # dask's own default would be 30 s
    assert not journal_path(out).exists() and not lock_path(out).exists()
    assert out.read_bytes() == PREVIOUS
    assert cli.main([str(f), "-o", str(out), "-q"]) == 0  # a clean run, no --fresh needed
    assert int(xr.load_dataset(out).attrs["n_ok"]) == 4


# --- 10. --fresh and stale temporaries; a damaged journal ---------------------------------

def test_fresh_clears_a_killed_writers_temporary_file(tiny):
    f, out = tiny
    stale = out.with_name(out.name + ".ab12_x9z.tmp")
    other = out.with_name(out.name + ".x.nc.ab12_x9z.tmp")  # another output's: kept
    stale.write_bytes(b"torn")
    other.write_bytes(b"someone else's")
    journal_path(out).write_bytes(b"")
    assert cli.main([str(f), "-o", str(out), "--fresh", "-q"]) == 0
    assert not stale.exists() and other.exists()


def _full_journal(out, s):
    """A journal of all four tiny points, written one record per point; their offsets."""
    j = Journal.create(journal_path(out), header_for(s))
    j.event("run: test")
    starts = []
    for i in range(4):
        starts.append(j._fh.tell())
        j.add(run_chunk([(i, s.grid.overrides(i))], s.preset, s.solver,
                        s.output.kernel_output, (5, 6)))
    j.close()
    return starts


@pytest.mark.parametrize("where", ["numbers", "magic", "length", "kind"])
def test_a_flipped_byte_costs_one_record_not_the_rest(tmp_path, tiny_reference, capsys, where):
    f, out = tmp_path / "tiny.toml", tmp_path / "tiny.nc"
    f.write_text(TINY)
    s = parse_sweep(TINY, str(f))
    starts = _full_journal(out, s)
    jpath = journal_path(out)
    data = bytearray(jpath.read_bytes())
    # point 1's record: a byte of its magic, kind, length, or of its numbers (the time row,
    # 500 bytes before the end: only the CRC can tell that a number changed)
    at = {"magic": 0, "kind": 4, "length": 5, "numbers": starts[2] - starts[1] - 500}[where]
    data[starts[1] + at] ^= 0x10
    jpath.write_bytes(bytes(data))
    found = read_journal(jpath)
    assert sorted(found.points) == [0, 2, 3] and found.skipped == 1
    assert found.header is not None and len(found.events) == 1
    assert cli.main([str(f), "-o", str(out), "--resume", "--scheduler", "synchronous",
                     "-q"]) == 0
    err = capsys.readouterr().err
    assert "(3 already on disk, 1 computed)" in err and "1 damaged records skipped" in err
    xr.testing.assert_identical(data_only(xr.load_dataset(out)), data_only(tiny_reference))


def test_a_kill_mid_record_is_a_torn_tail_not_a_skipped_record(tmp_path):
    out = tmp_path / "tiny.nc"
    _full_journal(out, parse_sweep(TINY))
    jpath = journal_path(out)
    data = jpath.read_bytes()
    jpath.write_bytes(data[:-100])
    found = read_journal(jpath)
    assert sorted(found.points) == [0, 1, 2] and found.skipped == 0
    assert found.good_bytes < len(data) - 100


def test_ctrl_c_while_the_sweep_file_is_read(tiny, monkeypatch, capsys):
    import cpd_sweep.sweep.sweepfile

    def interrupted(path, *args):
        raise KeyboardInterrupt
    monkeypatch.setattr(cpd_sweep.sweep.sweepfile, "load_sweep", interrupted)
    f, out = tiny
    assert cli.main([str(f), "-o", str(out)]) == 130
    assert f"{f}: interrupted" in capsys.readouterr().err


# --- 7. a full disk ------------------------------------------------------------------------

@pytest.fixture
def small_disk(tmp_path):
    """A 1 MiB tmpfs (needs root and mount); skipped with the reason otherwise."""
    mnt = tmp_path / "disk"
    mnt.mkdir()
    if os.geteuid() != 0:
        pytest.skip("a full disk needs a tmpfs mount, which needs root")
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=1m", "tmpfs", str(mnt)],
                       capture_output=True, text=True)
    if r.returncode:
        pytest.skip(f"cannot mount a tmpfs here: {r.stderr.strip()}")
    try:
        yield mnt
    finally:
        subprocess.run(["umount", "-l", str(mnt)], check=False)


def fill(folder: Path, leave: int) -> Path:
    """Fill ``folder``'s file system up to ``leave`` bytes free; the filler file."""
    filler = folder / "filler"
    st = os.statvfs(folder)
    filler.write_bytes(b"\0" * max(st.f_bavail * st.f_frsize - leave, 0))
    return filler


def test_a_full_disk_at_the_final_write_keeps_the_old_file_and_the_journal(small_disk, capsys,
                                                                           tiny_reference):
    f, out = small_disk / "tiny.toml", small_disk / "tiny.nc"
    f.write_text(TINY)
    out.write_bytes(PREVIOUS)
    filler = fill(small_disk, 32 << 10)  # room for the journal (~6 kB), not the file (~160 kB)
    assert cli.main([str(f), "-o", str(out), "-q"]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: no space left on device while writing {out}\n")
    assert out.read_bytes() == PREVIOUS
    assert len(read_journal(journal_path(out)).points) == 4
    assert not list(small_disk.glob("tiny.nc.*.tmp")) and not lock_path(out).exists()
    filler.unlink()
    assert cli.main([str(f), "-o", str(out), "--resume", "-q"]) == 0
    assert "(4 already on disk, 0 computed)" in capsys.readouterr().err
    xr.testing.assert_identical(data_only(xr.load_dataset(out)), data_only(tiny_reference))


def test_a_full_disk_while_journaling_keeps_what_reached_the_journal(small_disk, capsys,
                                                                     tiny_reference):
    f, out = small_disk / "tiny.toml", small_disk / "tiny.nc"
    f.write_text(TINY)
    out.write_bytes(PREVIOUS)
    jpath = journal_path(out)
    filler = fill(small_disk, 8192)  # a page for the lock, one for the header and 2 points
    assert cli.main([str(f), "-o", str(out), "--chunk-size", "1", "-q"]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: no space left on device while writing {jpath}\n")
    assert out.read_bytes() == PREVIOUS
    kept = len(read_journal(jpath).points)
    assert 1 <= kept < 4
    filler.unlink()
    assert cli.main([str(f), "-o", str(out), "--resume", "-q"]) == 0
    assert f"({kept} already on disk, {4 - kept} computed)" in capsys.readouterr().err
    xr.testing.assert_identical(data_only(xr.load_dataset(out)), data_only(tiny_reference))


@pytest.mark.parametrize("leave, written", [(0, ".lock"), (4096, ".journal")])
def test_a_full_disk_at_the_start_leaves_nothing_behind(small_disk, capsys, leave, written):
    f, out = small_disk / "tiny.toml", small_disk / "tiny.nc"
    f.write_text(TINY)
    out.write_bytes(PREVIOUS)
    filler = fill(small_disk, leave)  # 4096: a page for the lock file, none for the journal
    assert cli.main([str(f), "-o", str(out), "-q"]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: no space left on device while writing {out}{written}\n")
    assert not lock_path(out).exists()
    assert out.read_bytes() == PREVIOUS and not journal_path(out).exists()
    filler.unlink()
    assert cli.main([str(f), "-o", str(out), "-q"]) == 0  # nothing blocks the next run


# --- kill -9 at random moments -------------------------------------------------------------

@pytest.fixture(scope="module")
def kill_reference(tmp_path_factory):
    out = tmp_path_factory.mktemp("kill_ref") / "kill.nc"
    return xr.load_dataset(execute(parse_sweep(KILL_100), out, scheduler="synchronous",
                                   quiet=True).path)


def kill_and_recover(tmp_path, seed, reference):
    """Kill a sweep at a moment drawn from ``seed``, recover as a user would (``--resume``
    if anything is on disk, else a plain run), and compare with the straight run bit for
    bit."""
    rng = random.Random(seed)
    f, out = tmp_path / "kill.toml", tmp_path / "kill.nc"
    f.write_text(KILL_100)
    jpath = journal_path(out)
    # the phase cycles with the seed: start-up (imports, lock, journal creation), the run, or
    # its end (the last records, the final write, the journal's removal)
    phase = ("start", "run", "end")[seed % 3]
    target = {"start": None, "run": rng.randrange(0, 100), "end": 100}[phase]
    pause = rng.uniform(0.0, 3.0 if phase == "start" else 0.3)
    chunk = rng.choice(["1", "7", "auto"])
    proc = subprocess.Popen(sweep_cli(f, "-o", out, "--scheduler", "synchronous",
                                      "--chunk-size", chunk, "-q"), cwd=tmp_path,
                            stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 90
    while target is not None and time.monotonic() < deadline and proc.poll() is None:
        if jpath.exists() and jpath.read_bytes().count(MAGIC + b"P") >= target:  # cheap
            break
        time.sleep(0.005)
    time.sleep(pause)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert not list(tmp_path.glob("kill.nc.*.tmp")) or jpath.exists()  # a torn write: resume
    moment = (f"{len(read_journal(jpath).points)} points journaled" if jpath.exists() else
              "after the final write" if out.exists() else "before the journal")
    print(f"seed {seed}: killed {moment} ({phase}, target {target}, pause {pause:.2f} s, "
          f"chunk {chunk})")  # seen with pytest -s
    recover = ["--resume"] if jpath.exists() or out.exists() else []
    r = subprocess.run(sweep_cli(f, "-o", out, "--scheduler", "threads", "-q", *recover),
                       cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, (seed, r.stderr)
    assert not jpath.exists() and not lock_path(out).exists()
    assert not list(tmp_path.glob("kill.nc.*.tmp"))
    xr.testing.assert_identical(data_only(xr.load_dataset(out)), data_only(reference))


@pytest.mark.parametrize("seed", range(3))
def test_kill_at_a_random_moment_then_recover(tmp_path, kill_reference, seed):
    kill_and_recover(tmp_path, seed, kill_reference)


@pytest.mark.stress
@pytest.mark.parametrize("seed", range(100, 140))
def test_kill_at_a_random_moment_then_recover_many(tmp_path, kill_reference, seed):
    kill_and_recover(tmp_path, seed, kill_reference)
