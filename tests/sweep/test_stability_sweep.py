"""Stability sweeps (``[output] analysis = "stability"``): the grid machinery runs the leading
characteristic root per point. Its numbers are stability_roots' own, point by point; the
scheduler and an interruption change nothing; bad input is refused naming the key."""
import numpy as np
import pytest
import xarray as xr

from cpd_sweep import stability_roots
from cpd_sweep.config import merged_params
from cpd_sweep.sweep.engine import execute
from cpd_sweep.sweep.journal import Journal, journal_path
from cpd_sweep.sweep.records import PointStatus
from cpd_sweep.sweep.store import header_for
from cpd_sweep.sweep.sweepfile import parse_sweep
from cpd_sweep.sweep.tasks import root_chunk

# 6 points of a 300 m string (17 nodes): unstable and stable ones (the stable band of the
# paper string lies near 130-140 rpm; on this short string the roots differ, any mix will do)
STAB = """
[sweep]
name = "stab"
preset = "paper"
[params]
pipe_length = 300.0
[axes]
feed_velocity = [1.5e-3, 3e-3]
rotary_speed_rpm = [60.0, 120.0, 180.0]
[output]
analysis = "stability"
"""


def data_only(ds):
    return ds.drop_attrs(deep=False)


@pytest.fixture(scope="module")
def synchronous(tmp_path_factory):
    out = tmp_path_factory.mktemp("stab") / "stab.nc"
    execute(parse_sweep(STAB, "stab.toml"), out, scheduler="synchronous", quiet=True)
    return xr.load_dataset(out)


def test_values_are_stability_roots_per_point(synchronous):
    ds = synchronous
    assert ds.attrs["analysis"] == "stability"
    assert (ds.status == PointStatus.ok).all()
    for feed in ds.feed_velocity.values:
        for rpm in ds.rotary_speed_rpm.values:
            p = merged_params("paper", {"pipe_length": 300.0, "feed_velocity": float(feed),
                                        "rotary_speed_rpm": float(rpm)})
            ref = stability_roots(p, count=1)
            point = ds.sel(feed_velocity=feed, rotary_speed_rpm=rpm)
            assert float(point.growth_rate) == float(ref.growth_rate[0])
            assert float(point.frequency) == float(ref.frequency[0])
            assert int(point.unstable_roots) == int(ref.unstable_roots)
    assert ds.growth_rate.attrs["units"] == "s-1" and ds.frequency.attrs["units"] == "Hz"
    assert (ds.unstable_roots > 0).any()  # the grid is not trivially one-sided


def test_distributed_scheduler_gives_the_same_file(synchronous, tmp_path):
    out = tmp_path / "stab.nc"
    execute(parse_sweep(STAB, "stab.toml"), out, scheduler="distributed", workers=2,
            chunk_size=2, quiet=True)
    xr.testing.assert_identical(data_only(xr.load_dataset(out)), data_only(synchronous))


def test_resume_after_an_interruption_gives_the_same_file(synchronous, tmp_path):
    out = tmp_path / "stab.nc"
    s = parse_sweep(STAB, "stab.toml")
    j = Journal.create(journal_path(out), header_for(s))  # as after a kill: 2 points on disk
    j.event("run: test (killed after two points)")
    j.add(root_chunk([(i, s.grid.overrides(i)) for i in (1, 4)], s.preset))
    j.close()
    run = execute(s, out, resume=True, scheduler="synchronous", quiet=True)
    assert run.n_on_disk_before == 2 and run.n_computed == 4
    xr.testing.assert_identical(data_only(xr.load_dataset(out)), data_only(synchronous))
    assert not journal_path(out).exists()


def test_a_simulation_journal_is_not_resumed_as_a_stability_sweep(tmp_path):
    sim = parse_sweep(STAB.replace('analysis = "stability"', ""), "stab.toml")
    assert header_for(sim)["summary_names"] != header_for(parse_sweep(STAB))["summary_names"]


@pytest.mark.parametrize("edit, key", [
    (('analysis = "stability"', 'analysis = "stabilty"'), "output.analysis"),
    (('analysis = "stability"', 'analysis = "stability"\ntraces = ["bit_rotary_speed"]'),
     "output.traces"),
    (('analysis = "stability"', 'analysis = "stability"\nsave_state = true'),
     "output.save_state"),
    (('[output]', '[solver]\nt_end = 1.0\n[output]'), "solver:"),
    (('[output]', '[continuation]\naxis = "rotary_speed_rpm"\n[output]'), "continuation:"),
    (('pipe_length = 300.0', 'pipe_length = 300.0\ntorsional_impact_amplitude = 500.0'),
     "params.torsional_impact_amplitude = 500.0"),
    (('rotary_speed_rpm = [60.0', 'axial_impact_amplitude = [0.0, 1e3]\n'
                                  'rotary_speed_rpm = [60.0'),
     "axes.axial_impact_amplitude = 1000.0"),
])
def test_bad_input_is_refused_naming_the_key(edit, key):
    with pytest.raises(ValueError) as err:
        parse_sweep(STAB.replace(*edit))
    assert str(err.value).startswith(key), str(err.value)


def test_a_point_without_steady_state_is_refused_before_it_runs_and_failed_in_a_task():
    # refused at parse time, with the grid point named
    text = STAB.replace('rotary_speed_rpm = [60.0', 'axial_impact_amplitude = [0.0, 1e3]\n'
                                                    'rotary_speed_rpm = [60.0')
    with pytest.raises(ValueError, match=r"impact load has no steady.*at grid point"):
        parse_sweep(text)
    # and should such a point reach a task anyway, it is a failed point naming the key
    [rec] = root_chunk([(0, {"pipe_length": 300.0, "axial_impact_amplitude": 1e3})], "paper")
    assert rec.status == PointStatus.failed
    assert "axial_impact_amplitude" in rec.message and np.isnan(rec.summary).all()
    assert rec.summary.size == 3


def test_plot_command_draws_the_stability_map(synchronous, tmp_path):
    from cpd_sweep.study.regime_plots import plot_any
    src = tmp_path / "stab.nc"
    synchronous.to_netcdf(src)
    [png] = plot_any(src)
    assert png.exists() and png.read_bytes()[:4] == b"\x89PNG"


def test_plot_of_a_one_axis_stability_sweep_says_it_needs_two(synchronous, tmp_path):
    from cpd_sweep.study.regime_plots import plot_any
    src = tmp_path / "line.nc"
    synchronous.isel(feed_velocity=0).to_netcdf(src)
    with pytest.raises(ValueError, match="two axes"):
        plot_any(src)
