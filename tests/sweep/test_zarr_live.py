"""What a zarr store shows while its sweep runs: ``rop_gain`` wherever a point and its reference
point are done, and the user summaries of the points done, each equal bit for bit to the
finished run's; the rest NaN. Checked on a real sweep process killed after its second live
write (as the zarr kill test does), and write by write on a store fed the points in an order
where a point comes before its reference point (its gain is written when the reference
arrives, outside the region of that write)."""
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from test_grid_api import TINY_ARGS

from cpd_sweep.model.outputs import TRACE_NAMES
from cpd_sweep.sweep import store
from cpd_sweep.sweep.api import make_sweep, run_grid
from cpd_sweep.sweep.engine import execute
from cpd_sweep.sweep.journal import journal_path, read_journal
from cpd_sweep.sweep.summaries import UserSummary
from cpd_sweep.sweep.tasks import run_chunk

LIVE = ("rop_gain", "wob_peak")


def peak_wob(traces):
    return traces["weight_on_bit"].max()


SUMMARIES = [UserSummary("wob_peak", peak_wob, "N", "peak weight on bit")]

KILL_AFTER_TWO_POINTS = """
import os, signal, sys, time
sys.path.insert(0, sys.argv[2])
from test_grid_api import TINY_ARGS
from test_zarr_live import SUMMARIES
from cpd_sweep.sweep import zarrstore
from cpd_sweep.sweep.api import run_grid

real_write, real_add, written, queued = zarrstore.LiveStore._write, zarrstore.LiveStore.add, [], []

def write_then_die(self, batch):
    real_write(self, batch)
    written.extend(batch)
    done = {r.index for r in written}  # flat 2 k: (Fa k, none), the reference of 2 k + 1
    if any({2 * k, 2 * k + 1} <= done for k in (0, 1)):  # by the third point at the latest
        os.kill(os.getpid(), signal.SIGKILL)

def add_and_wait(self, records):  # the points take less than a write: wait for the writer
    real_add(self, records)
    queued.extend(records)
    while len(written) < len(queued) and self.error is None:
        time.sleep(0.01)

zarrstore.LiveStore._write, zarrstore.LiveStore.add = write_then_die, add_and_wait
run_grid(**TINY_ARGS, out=sys.argv[1], summaries=SUMMARIES, chunk_size=1, quiet=True)
"""


def reference_of(ds, name="mode", ref="none"):
    """Per point, whether the point with ``name = ref`` and the same other coordinates is ok."""
    ok = ds.status == 0
    return (ok.sel({name: ref}) & ok).transpose(*ds.status.dims).values


def assert_live_values(live, final):
    ok = live.status.values == 0
    ref_ok = reference_of(live)
    np.testing.assert_array_equal(live.wob_peak.values[ok], final.wob_peak.values[ok])
    assert np.isnan(live.wob_peak.values[~ok]).all()
    gain = live.rop_gain.values
    np.testing.assert_array_equal(gain[ref_ok], final.rop_gain.values[ref_ok])
    assert np.isnan(gain[~ref_ok]).all()
    return ok, ref_ok


def test_a_killed_sweep_shows_rop_gain_and_user_summaries_of_its_points(tmp_path):
    out = tmp_path / "killed.zarr"
    proc = subprocess.run([sys.executable, "-c", KILL_AFTER_TWO_POINTS, str(out),
                           str(Path(__file__).parent)], cwd=tmp_path, capture_output=True,
                          text=True, timeout=300)
    assert proc.returncode == -signal.SIGKILL, proc.stderr
    final = run_grid(**TINY_ARGS, summaries=SUMMARIES, quiet=True)
    with xr.open_zarr(out) as live:
        live = live.load()
    assert set(LIVE) <= set(live.data_vars)
    ok, ref_ok = assert_live_values(live, final)
    assert 2 <= ok.sum() < 4 and len(read_journal(journal_path(out)).points) >= 2
    pairs = [k for k in range(2) if ok[k].all()]  # Fa k: none and cpd both done
    assert pairs
    for k in pairs:  # the reference point's own gain is 0, CPD's is not
        assert live.rop_gain.values[k, 0] == 0.0 and live.rop_gain.values[k, 1] != 0.0


def wait_for(writer, n):
    deadline = time.monotonic() + 60
    while len(writer.writes) < n and writer.error is None and time.monotonic() < deadline:
        time.sleep(0.01)
    assert writer.error is None and len(writer.writes) == n


def test_a_point_before_its_reference_gets_its_gain_when_the_reference_arrives(tmp_path):
    sweep = make_sweep(**TINY_ARGS, summaries=SUMMARIES)
    records = {r.index: r for r in run_chunk(
        [(i, sweep.grid.overrides(i)) for i in range(sweep.grid.size)], sweep.preset,
        sweep.solver, sweep.output.kernel_output,
        tuple(TRACE_NAMES.index(n) for n in sweep.output.traces))}
    final = execute(sweep, tmp_path / "final.nc", quiet=True).dataset
    out = tmp_path / "live.zarr"
    writer = store.results_writer(out, sweep)
    writer.begin({}, "")
    try:
        seen = []
        for n, index in enumerate((1, 0, 3, 2), 1):  # each point before its reference
            writer.add([records[index]])
            wait_for(writer, n)
            with xr.open_zarr(out) as live:
                live = live.load()
            assert_live_values(live, final)
            seen.append(int(np.isfinite(live.rop_gain.values).sum()))
    finally:
        writer.close()
    assert seen == [0, 2, 2, 4]  # a cpd point's gain comes with its reference point


def test_each_points_user_summary_is_computed_once_on_a_zarr_run(tmp_path):
    # the final write takes the live store's values (before: every point computed twice),
    # the same numbers as a NetCDF run, where the summaries are computed at the end only
    calls = []

    def counted(traces):
        calls.append(1)
        return peak_wob(traces)

    counting = [UserSummary("wob_peak", counted, "N", "peak weight on bit")]
    zarr_ds = run_grid(**TINY_ARGS, out=tmp_path / "a.zarr", summaries=counting, chunk_size=1,
                       quiet=True)
    n_ok = int((zarr_ds.status == 0).sum())
    assert n_ok > 0 and len(calls) == n_ok
    nc_ds = run_grid(**TINY_ARGS, out=tmp_path / "a.nc", summaries=SUMMARIES, quiet=True)
    np.testing.assert_array_equal(zarr_ds.wob_peak.values, nc_ds.wob_peak.values)
    stored = xr.open_zarr(tmp_path / "a.zarr")
    np.testing.assert_array_equal(stored.wob_peak.values, nc_ds.wob_peak.values)


def test_a_user_summary_failing_at_one_point_fails_the_zarr_runs_final_write(tmp_path):
    # live, the batch of that point is left without the summary; the final write computes it
    # again and raises, naming the summary, as a NetCDF run does
    peaks = run_grid(**TINY_ARGS, summaries=SUMMARIES, quiet=True).wob_peak.values
    worst = np.nanmax(peaks)

    def broken(traces):
        peak = peak_wob(traces)
        if peak == worst:
            raise RuntimeError("this point")
        return peak

    with pytest.raises(ValueError, match=r"summaries: bad failed at grid point .*this point"):
        run_grid(**TINY_ARGS, out=tmp_path / "b.zarr", chunk_size=1, quiet=True,
                 summaries=[UserSummary("bad", broken, "N")])
    assert journal_path(tmp_path / "b.zarr").exists()
