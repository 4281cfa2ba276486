"""Random and Latin-hypercube axes (a seed in the file: one grid per file) and user summaries
of the Python API (a function of the stored traces per point, with its units)."""
import math

import numpy as np
import pytest
import xarray as xr
from test_grid_api import TINY_ARGS
from test_sweep_files import TINY, edit

from cpd_sweep import UserSummary, run_grid
from cpd_sweep.sweep.api import make_sweep
from cpd_sweep.sweep.sweepfile import parse_sweep

LHS = edit(TINY, """[axes]
axial_impact_amplitude = [5e3, 0.0]""", """[axes.draw]
sample = "latin_hypercube"
num = 16
seed = 7
wear_flat_length = {low = 1e-4, high = 2e-3}
intrinsic_specific_energy = {low = 50e6, high = 200e6, scale = "log"}""")


def strata(values, low, high, n):
    return sorted(int(math.floor((v - low) / (high - low) * n)) for v in values)


def test_a_latin_hypercube_axis_has_one_draw_per_stratum_and_the_seed_fixes_it():
    draw = parse_sweep(LHS).grid.axes[0]
    assert draw.kind == "sample" and draw.values == tuple(range(16))
    assert strata(draw.sets["wear_flat_length"], 1e-4, 2e-3, 16) == list(range(16))
    logs = [math.log(v) for v in draw.sets["intrinsic_specific_energy"]]
    assert strata(logs, math.log(50e6), math.log(200e6), 16) == list(range(16))
    assert parse_sweep(LHS).grid.axes[0].sets == draw.sets  # the file names one grid
    other = parse_sweep(LHS.replace("seed = 7", "seed = 8")).grid.axes[0]
    assert other.sets["wear_flat_length"] != draw.sets["wear_flat_length"]


def test_a_random_axis_draws_uniformly_from_the_seeded_generator():
    draw = parse_sweep(LHS.replace('"latin_hypercube"', '"random"')).grid.axes[0]
    u = np.random.default_rng(7).random((16, 2))
    np.testing.assert_array_equal(draw.sets["wear_flat_length"], 1e-4 + u[:, 0] * (2e-3 - 1e-4))
    assert all(50e6 <= v <= 200e6 for v in draw.sets["intrinsic_specific_energy"])


@pytest.mark.parametrize("old, new, start", [
    ('sample = "latin_hypercube"', 'sample = "sobol"', "axes.draw.sample = 'sobol': must be"),
    ("seed = 7\n", "", "axes.draw.seed: missing"),
    ("num = 16", "num = 0", "axes.draw.num = 0: must be a whole number >= 1"),
    ("wear_flat_length = {low = 1e-4, high = 2e-3}", "blade_count = {low = 2, high = 6}",
     "axes.draw.blade_count: only a real-valued parameter"),
    ("high = 2e-3", "high = 1e-5", "axes.draw.wear_flat_length.high = 1e-05: must be above"),
    ("high = 2e-3", "hihg = 2e-3", "axes.draw.wear_flat_length.hihg: unknown key"),
    ("low = 50e6", "low = -1.0", "axes.draw.intrinsic_specific_energy.low = -1.0: out of range"),
    ("wear_flat_length =", "wear_flat_lenght =", "axes.draw.wear_flat_lenght: unknown key"),
    ("[axes.draw]", "[axes.bit_radius]", "axes.bit_radius: 'bit_radius' is a parameter"),
    ("[axes.draw]", "[axes.status]", "axes.status: a sampled axis needs a plain name that is "
                                     "not a parameter or output variable (e.g. draw)"),
])
def test_bad_sampled_axes_name_the_key(old, new, start):
    with pytest.raises(ValueError) as err:
        parse_sweep(edit(LHS, old, new))
    assert str(err.value).startswith(start), str(err.value)


def peak_wob(traces):
    return traces["weight_on_bit"].max()


SAMPLED = dict(TINY_ARGS, axes={
    "draw": {"sample": "latin_hypercube", "num": 3, "seed": 1,
             "axial_impact_amplitude": {"low": 0.0, "high": 1e4}},
    "bit_mass": [100.0, 0.01]})  # 0.01 kg: RK4 unstable at this dt, those points fail
SAMPLED["output"] = {k: v for k, v in SAMPLED["output"].items() if k != "reference"}
SUMMARIES = [UserSummary("wob_peak", peak_wob, "N", "peak weight on bit"),
             UserSummary("spin", lambda tr: np.mean(tr["bit_rotary_speed"]), "rad s-1")]


@pytest.fixture(scope="module")
def sampled():
    return run_grid(**SAMPLED, summaries=SUMMARIES, quiet=True)


def test_a_sampled_axis_runs_as_the_same_values_on_a_label_axis(sampled):
    draws = make_sweep(**SAMPLED).grid.axes[0].sets["axial_impact_amplitude"]
    assert list(sampled.draw.values) == [0, 1, 2]
    np.testing.assert_array_equal(sampled.axial_impact_amplitude.values, draws)
    assert sampled.axial_impact_amplitude.dims == ("draw",)
    assert sampled.axial_impact_amplitude.attrs["units"] == "N"
    labelled = run_grid(**dict(SAMPLED, axes={
        "draw": {"labels": ["a", "b", "c"], "axial_impact_amplitude": draws},
        "bit_mass": [100.0, 0.01]}), quiet=True)
    keep = [v for v in labelled.data_vars]
    xr.testing.assert_identical(sampled[keep].drop_vars("draw").drop_attrs(deep=False),
                                labelled[keep].drop_vars("draw").drop_attrs(deep=False))
    # its sweep_toml holds the seed, not the values: it draws the same grid again
    again = parse_sweep(sampled.attrs["sweep_toml"]).grid.axes[0]
    assert again.sets["axial_impact_amplitude"] == tuple(draws)


def test_user_summaries_are_functions_of_the_stored_traces_with_units(sampled):
    ok = sampled.status == 0
    assert int(ok.sum()) == 3  # the light bit's points failed
    xr.testing.assert_equal(sampled.wob_peak.where(ok),
                            sampled.weight_on_bit.max("time").where(ok).astype(float))
    assert np.isnan(sampled.wob_peak.where(~ok, drop=True)).all()
    assert sampled.wob_peak.attrs["units"] == "N"
    assert sampled.wob_peak.attrs["long_name"] == "peak weight on bit"
    np.testing.assert_array_equal(sampled.spin.where(ok, drop=True),
                                  sampled.bit_rotary_speed.where(ok, drop=True).mean("time"))
    assert sampled.spin.attrs["units"] == "rad s-1"


@pytest.mark.parametrize("summaries, start", [
    ([UserSummary("S1", peak_wob, "N")], "summaries[0].name = 'S1': needs a plain name"),
    ([UserSummary("a", 5, "N")], "summaries[0].function: must be callable"),
    ([UserSummary("a", peak_wob, None)], "summaries[0].units = None: must be a units"),
    (peak_wob, "summaries: must be a list"),
])
def test_bad_user_summaries_name_the_argument(summaries, start):
    with pytest.raises(ValueError) as err:
        make_sweep(**TINY_ARGS, summaries=summaries)
    assert str(err.value).startswith(start), str(err.value)
    with pytest.raises(ValueError, match=r"^summaries: a user summary is a function of the "
                                         r"stored traces; name them in output\['traces'\]"):
        make_sweep(**dict(TINY_ARGS, output={}), summaries=[UserSummary("a", peak_wob, "N")])


def test_a_failing_user_summary_names_itself_and_keeps_the_journal(tmp_path):
    def broken(traces):
        raise KeyError("no_such_trace")
    out = tmp_path / "x.nc"
    with pytest.raises(ValueError, match=r"summaries: bad failed at grid point "
                                         r"axial_impact_amplitude = 0, mode = 'none'"):
        run_grid(**TINY_ARGS, out=out, summaries=[UserSummary("bad", broken, "1")], quiet=True)
    assert not out.exists() and (tmp_path / "x.nc.journal").exists()
    fixed = run_grid(**TINY_ARGS, out=out, resume=True, summaries=SUMMARIES[:1], quiet=True)
    assert "0 to compute" in fixed.attrs["history"] and "wob_peak" in fixed
