"""Huge grids (issue 10 item 8): validation and pricing visit one point per distinct structure,
not every point; a range's size is checked before it is allocated; grids above --max-points
are refused with the count."""
import tracemalloc

import pytest

from cpd_sweep import cli
from cpd_sweep.model.solver import Solver
from cpd_sweep.sweep import grid as grid_module
from cpd_sweep.sweep.grid import point_costs
from cpd_sweep.sweep.sweepfile import parse_sweep

BIG = """
[sweep]
name = "big"
preset = "paper"
[axes]
axial_impact_amplitude = {{start = 0.0, stop = 1e4, num = {n_fa}}}
torsional_impact_amplitude = {{start = 0.0, stop = 1e3, num = {n_ft}}}
{more}
[solver]
dt = 1e-4
t_end = 60.0
t_transient = 30.0
"""


@pytest.fixture
def builds(monkeypatch):
    """Counts the parameter sets grid.py builds (validation and pricing)."""
    calls = []
    real = grid_module.merged_params

    def counting(preset, overrides, prefix="params."):
        calls.append(1)
        return real(preset, overrides, prefix)
    monkeypatch.setattr(grid_module, "merged_params", counting)
    return calls


def test_validation_and_pricing_grow_with_the_axes_not_the_points(builds):
    s = parse_sweep(BIG.format(n_fa=100, n_ft=100, more=""))
    assert s.grid.size == 10_000
    assert len(builds) <= 100 + 100  # each axis value once (the forcing axes cross nothing)
    builds.clear()
    costs = point_costs(s.grid, s.preset, s.solver)
    assert len(builds) == 1  # one string, one step: amplitudes change neither
    assert costs.total_steps == 10_000 * 600_000 and costs.count == 10_000


def test_a_structural_axis_prices_each_of_its_strings(builds):
    s = parse_sweep(BIG.format(n_fa=50, n_ft=40, more="pipe_length = [800.0, 1800.0]"))
    builds.clear()
    costs = point_costs(s.grid, s.preset, s.solver)
    assert len(builds) == 2 and costs.count == 50 * 40
    assert sorted(int(n) // 4 for n in costs.n_states) == [41, 81]
    auto = point_costs(s.grid, s.preset, Solver(dt="auto", t_end=60.0))  # impacts set the step
    assert auto.index.size == 2 * 50 * 40 and auto.count == 1


def test_cross_field_checks_see_every_combination_of_their_axes():
    text = BIG.format(n_fa=2, n_ft=2, more="pipe_inner_diameter = [0.05, 0.11]\n[axes.od]\n"
                      "labels = ['wide', 'narrow']\npipe_outer_diameter = [0.12, 0.1]")
    with pytest.raises(ValueError, match=r"axes.pipe_inner_diameter = 0.11: must be smaller "
                                         r"than pipe_outer_diameter = 0.1 m.*od = 'narrow'"):
        parse_sweep(text)


def test_a_huge_range_is_refused_before_it_is_allocated():
    tracemalloc.start()
    try:
        with pytest.raises(ValueError, match=r"axes.axial_impact_amplitude.num = 1000000000: "
                                             r"more values than the grid may have points "
                                             r"\(1000000"):
            parse_sweep(BIG.format(n_fa=10 ** 9, n_ft=1, more=""))
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 50e6  # bytes; numpy.linspace of 1e9 values would take 8 GB


def test_grids_above_max_points_are_refused_with_the_count(tmp_path, capsys):
    f = tmp_path / "big.toml"
    f.write_text(BIG.format(n_fa=1000, n_ft=2000, more=""))
    assert cli.main([str(f), "--dry-run"]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: {f}: axes: the grid has 2000000 points "
                          "(axial_impact_amplitude 1000 x torsional_impact_amplitude 2000), more "
                          "than the limit of 1000000 (--max-points")


def test_a_dry_run_of_ten_million_points(tmp_path, capsys, monkeypatch):
    """Prints the report (in seconds: one string, 11 000 axis values) with --max-points."""
    monkeypatch.chdir(tmp_path)
    f = tmp_path / "big.toml"
    f.write_text(BIG.format(n_fa=1000, n_ft=10_000, more=""))
    import cpd_sweep.sweep.preflight as preflight
    monkeypatch.setattr(preflight, "available_memory", lambda: 10 ** 12)  # whatever the host
    assert cli.main([str(f), "--dry-run", "--max-points", "1e7"]) == 0
    out = capsys.readouterr().out
    assert "grid: 10000000 points = axial_impact_amplitude 1000 x torsional_impact_amplitude " \
           "10000" in out
    assert "cost: 6e+12 steps" in out and "nodes 81" in out
    assert "(9991 more)" in out  # long axes are abbreviated
    assert not (tmp_path / "results").exists()
