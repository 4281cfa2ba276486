"""Hysteresis curves of a continuation sweep (study/hysteresis.py) on synthetic results whose
branches are known: a loop (stick-slip goes at 6 kN going up, comes back at 2 kN coming down)
and two identical branches."""
import matplotlib
import numpy as np
import pytest
import xarray as xr

from cpd_sweep.study.hysteresis import continued_axis, plot_hysteresis
from cpd_sweep.study.regime_plots import plot_any

matplotlib.use("Agg")
FA = np.array([0.0, 2e3, 4e3, 6e3, 8e3])


def result(up_stuck, down_stuck, extra_dim=False):
    stuck = np.stack([up_stuck, down_stuck], axis=-1)
    s1 = np.where(stuck > 0, 1.1, 0.05)
    dims = ("axial_impact_amplitude", "direction")
    coords = {"axial_impact_amplitude": ("axial_impact_amplitude", FA,
                                         {"units": "N", "long_name": "axial impact amplitude"}),
              "direction": ["up", "down"]}
    data = {"S1": (dims, s1), "stick_fraction": (dims, stuck)}
    ds = xr.Dataset(data, coords=coords,
                    attrs={"continuation": "axis=axial_impact_amplitude, direction=both",
                           "sweep_name": "loop"})
    if extra_dim:
        ds = xr.concat([ds, ds], dim=xr.DataArray([0.0, 1e3], dims="torsional_impact_amplitude",
                                                  attrs={"units": "N m"}))
    return ds


LOOP = result(np.array([0.2, 0.2, 0.2, 0.0, 0.0]), np.array([0.2, 0.0, 0.0, 0.0, 0.0]))


def test_each_panel_draws_both_branches_in_display_units():
    fig = plot_hysteresis(LOOP)
    s1_ax, stuck_ax = fig.axes[:2]
    up, down = stuck_ax.get_lines()
    assert np.array_equal(up.get_xdata(), FA / 1e3)  # kN
    assert np.array_equal(up.get_ydata(), LOOP.stick_fraction.sel(direction="up") * 100)
    assert np.array_equal(down.get_ydata(), LOOP.stick_fraction.sel(direction="down") * 100)
    assert (up.get_linestyle(), up.get_marker()) != (down.get_linestyle(), down.get_marker())
    assert "[kN]" in stuck_ax.get_xlabel() and "[%]" in stuck_ax.get_ylabel()
    # a loop is not called coinciding
    assert not any("coincide" in t.get_text() for ax in fig.axes for t in ax.texts)


def test_identical_branches_are_said_to_coincide():
    same = np.array([0.2, 0.2, 0.1, 0.0, 0.0])
    fig = plot_hysteresis(result(same, same))
    assert all(any("coincide" in t.get_text() for t in ax.texts) for ax in fig.axes)


def test_a_further_dimension_gets_its_own_pair_of_lines():
    fig = plot_hysteresis(result(LOOP.stick_fraction[:, 0].values,
                                 LOOP.stick_fraction[:, 1].values, extra_dim=True))
    lines = fig.axes[0].get_lines()
    assert len(lines) == 4
    assert any("1 kN m" in line.get_label() for line in lines)


def test_a_result_that_is_not_a_continuation_is_refused():
    with pytest.raises(ValueError, match="continuation"):
        continued_axis(LOOP.drop_attrs())
    with pytest.raises(ValueError, match="direction"):
        plot_hysteresis(LOOP.sel(direction="up"))


def test_the_plot_command_sends_a_two_way_continuation_here(tmp_path):
    path = tmp_path / "loop.nc"
    LOOP.to_netcdf(path)
    written = plot_any(path, tmp_path / "loop.png")
    assert [p.name for p in written] == ["loop.png"] and written[0].stat().st_size > 10_000


def test_panels_lettered_the_axis_named_by_its_symbol_and_failed_points_marked():
    broken = LOOP.copy(deep=True)
    broken["S1"][2, 1] = np.nan  # 4 kN coming down did not finish
    fig = plot_hysteresis(broken)
    assert [ax.get_title(loc="left") for ax in fig.axes] == ["(a)", "(b)"]
    assert "along axial impact amplitude (" in fig._suptitle.get_text()  # no parameter key
    marks = [ln for ln in fig.axes[0].lines if ln.get_marker() == "X"]
    assert [list(m.get_xdata()) for m in marks] == [[4.0]]
    assert not [ln for ln in fig.axes[1].lines if ln.get_marker() == "X"]
