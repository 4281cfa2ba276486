"""Figures: parameter studies and traces render to PNG with unit-bearing labels in display
units (rpm, rev, MPa, kN), every panel the file holds, and no label outside the figure."""
import re

import numpy as np
import pytest
import xarray as xr

pytest.importorskip("matplotlib")
from shipped_sweeps import run_shortened  # noqa: E402

from cpd_sweep.study.plots import plot_file, plot_study, plot_traces  # noqa: E402

ALL_TRACES = ["bit_axial_velocity", "bit_rotary_speed", "bit_axial_displacement", "bit_angle",
              "weight_on_bit", "torque_on_bit"]


def study():
    fa = xr.DataArray([0.0, 5e3, 1e4], dims="axial_impact_amplitude",
                      attrs={"units": "N", "long_name": "axial impact load amplitude Fa"})
    ft = xr.DataArray([0.0, 1e3], dims="torsional_impact_amplitude",
                      attrs={"units": "N m", "long_name": "torsional impact load amplitude Ft"})
    sa = xr.DataArray(np.array([[1.9, 0.1], [0.2, 0.3], [0.4, 0.5]]), dims=(fa.dims[0], ft.dims[0]),
                      attrs={"units": "1", "long_name": "RMS bit axial acceleration in g"})
    s1 = sa * 0.8
    s1.attrs = {"units": "1", "long_name": "S1"}
    return xr.Dataset({"Sa": sa, "S1": s1},
                      coords={"axial_impact_amplitude": fa, "torsional_impact_amplitude": ft},
                      attrs={"title": "fig11"})


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    """Small real result files: fig07_08 with every plotted trace, fig05 (speeds, forces of one
    point) and the fig14 rock-strength study."""
    d = tmp_path_factory.mktemp("results")
    return {"fig07_08": run_shortened("fig07_08", d / "fig07_08.nc", 0.5, 0.25, ALL_TRACES),
            "fig05": run_shortened("fig05", d / "fig05.nc", 0.5, 0.25),
            "fig14": run_shortened("fig14", d / "fig14.nc", 0.5, 0.25)}


def ylabel(ax) -> str:
    return ax.get_ylabel().replace("\n", " ")


def panels(fig, pattern: str):
    return [ax for ax in fig.axes if re.search(pattern, ylabel(ax))]


def assert_nothing_clipped(fig):
    """Every axis label, title and the suptitle lie inside the figure, and no two y-labels
    (nor a y-label and the suptitle) overlap."""
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    page = fig.bbox
    texts = [t for ax in fig.axes for t in (ax.xaxis.label, ax.yaxis.label, ax.title)
             if t.get_text()] + [fig._suptitle]
    for text in texts:
        box = text.get_window_extent(renderer)
        assert box.x0 >= page.x0 - 1 and box.x1 <= page.x1 + 1, text.get_text()
        assert box.y0 >= page.y0 - 1 and box.y1 <= page.y1 + 1, text.get_text()
    boxes = [ax.yaxis.label.get_window_extent(renderer) for ax in fig.axes
             if ax.get_ylabel()] + [fig._suptitle.get_window_extent(renderer)]
    for i, a in enumerate(boxes):
        for b in boxes[i + 1:]:
            assert not a.overlaps(b), (a, b)


def test_study_labels_carry_units():
    fig = plot_study(study())
    assert fig.axes[0].get_xlabel() == "axial impact load amplitude Fa [kN]"  # N -> kN
    assert list(fig.axes[0].lines[0].get_xdata()) == [0.0, 5.0, 10.0]
    assert [t.get_text() for t in fig.axes[0].get_legend().get_texts()] == [
        "torsional_impact_amplitude = 0 kN m", "torsional_impact_amplitude = 1 kN m"]
    assert len(fig.axes[0].lines) == 2
    assert ylabel(fig.axes[0]) == "Sa, RMS bit axial acceleration [g]"
    assert ylabel(fig.axes[1]).startswith("S1, ")
    assert_nothing_clipped(fig)


def test_small_forces_stay_in_newton():
    fa = ("axial_impact_amplitude", [0.0, 250.0, 500.0], {"units": "N", "long_name": "Fa"})
    ds = study().assign_coords(axial_impact_amplitude=fa)
    assert plot_study(ds).axes[0].get_xlabel() == "Fa [N]"


def test_rock_strength_study_in_mpa(results):
    """Fig. 14 sweeps intrinsic_specific_energy in Pa: the axis shows 100-140 MPa, no 1e8."""
    with xr.open_dataset(results["fig14"]) as ds:
        fig = plot_study(ds)
    for ax in fig.axes:
        assert ax.get_xlabel() == "rock intrinsic specific energy epsilon [MPa]"
        assert ax.lines[0].get_xdata() == pytest.approx([100, 110, 120, 130, 140])
        assert ax.xaxis.get_major_formatter().get_offset() == ""  # drawn by _fit_labels
        assert [t.get_text() for t in ax.get_legend().get_texts()] == ["mode = none",
                                                                      "mode = cpd"]
    assert_nothing_clipped(fig)


def test_traces_show_every_panel_with_units(results):
    with xr.open_dataset(results["fig07_08"]) as ds:
        fig = plot_traces(ds)
        speed_rpm = ds["bit_rotary_speed"].sel(mode="cpd").values * 60 / (2 * np.pi)
        u = ds["bit_axial_displacement"].values
        turns = ds["bit_angle"].values / (2 * np.pi)
        wob, tob = (float(abs(ds[n]).max()) for n in ("weight_on_bit", "torque_on_bit"))
    assert wob >= 1e3 > tob  # soft rock: kN, but the torque stays below 1 kN m
    labels = [ylabel(ax) for ax in fig.axes if ax.get_ylabel()]
    assert labels == ["bit rotary speed [rpm]",
                      "bit axial velocity (positive downward) [m s-1]",
                      "bit axial displacement (positive downward), since t = 0 s [m]",
                      "bit angle, since t = 0 s [rev]",
                      "weight on bit (bit-rock axial force) [kN]",
                      "torque on bit (bit-rock torque) [N m]"]
    assert [ax.get_title() for ax in fig.axes if ax.get_title()] == ["mode = none", "mode = cpd"]
    # speeds and forces: one column per mode (shared y); displacements: one axis, both modes
    assert len(fig.axes) == 4 * 2 + 2
    speed = panels(fig, r"^bit rotary speed")[0]
    cpd_speed = [ax for ax in fig.axes if ax.get_shared_y_axes().joined(ax, speed)
                 and ax is not speed][0]
    assert cpd_speed.lines[0].get_ydata() == pytest.approx(speed_rpm, rel=1e-6)
    (disp,) = panels(fig, r"^bit axial displacement")
    assert [line.get_label() for line in disp.lines] == ["mode = none", "mode = cpd"]
    assert disp.lines[1].get_ydata() == pytest.approx(u[1] - u[1, 0], abs=1e-9)
    (angle,) = panels(fig, r"^bit angle")
    assert angle.lines[0].get_ydata() == pytest.approx(turns[0] - turns[0, 0], abs=1e-6)
    assert len(angle.lines) == 2
    assert_nothing_clipped(fig)


def test_trace_forces_in_kilonewton(results):
    with xr.open_dataset(results["fig05"]) as ds:
        fig = plot_traces(ds)
        wob = ds["weight_on_bit"].values.ravel()
        tob = ds["torque_on_bit"].values.ravel()
    assert wob.max() >= 1e3 and tob.max() >= 1e3  # the kN rule applies to this file
    labels = [ylabel(ax) for ax in fig.axes]
    assert labels == ["bit rotary speed [rpm]", "bit axial velocity (positive downward) [m s-1]",
                      "weight on bit (bit-rock axial force) [kN]",
                      "torque on bit (bit-rock torque) [kN m]"]  # no displacements stored
    assert panels(fig, r"\[kN\]$")[0].lines[0].get_ydata() == pytest.approx(wob / 1e3, rel=1e-6)
    assert panels(fig, r"\[kN m\]$")[0].lines[0].get_ydata() == pytest.approx(tob / 1e3,
                                                                             rel=1e-6)
    assert_nothing_clipped(fig)


def test_files_render_to_png(tmp_path):
    study().to_netcdf(tmp_path / "s.nc")
    png = plot_file(tmp_path / "s.nc")
    assert png == tmp_path / "s.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    t = np.linspace(0, 1, 50)
    tr = xr.Dataset({"bit_rotary_speed": (("mode", "time"), np.ones((2, 50)) * 12.566,
                                          {"units": "rad s-1", "long_name": "bit rotary speed"}),
                     "bit_axial_velocity": (("mode", "time"), np.ones((2, 50)) * 2e-3,
                                            {"units": "m s-1", "long_name": "bit axial velocity"})},
                    coords={"time": ("time", t, {"units": "s", "long_name": "time"}),
                            "mode": ["none", "cpd"]})
    fig = plot_traces(tr)
    assert len(fig.axes) == 4  # two panels x one column per mode
    speed = panels(fig, r"^bit rotary speed \[rpm\]$")
    assert len(speed) == 1  # labelled in the first column, the row shares its y axis
    assert speed[0].lines[0].get_ydata()[0] == pytest.approx(120.0, rel=1e-4)
    assert [ax.get_title() for ax in fig.axes if ax.get_title()] == ["mode = none", "mode = cpd"]
    tr.to_netcdf(tmp_path / "t.nc")
    assert plot_file(tmp_path / "t.nc", tmp_path / "t.png").stat().st_size > 1000


def test_plot_file_into_a_directory(tmp_path):
    study().to_netcdf(tmp_path / "fig11.nc")
    new = tmp_path / "figures"  # not there yet, no suffix: a directory
    assert plot_file(tmp_path / "fig11.nc", new) == new / "fig11.png"
    assert (new / "fig11.png").read_bytes()[:4] == b"\x89PNG"
    assert plot_file(tmp_path / "fig11.nc", str(new) + "/") == new / "fig11.png"  # existing


def test_cli_plot(tmp_path):
    import subprocess
    import sys
    study().to_netcdf(tmp_path / "s.nc")
    for out, png in (("fig.png", "fig.png"), ("figures/", "figures/s.png")):
        proc = subprocess.run([sys.executable, "-m", "cpd_sweep", "plot", str(tmp_path / "s.nc"),
                               "-o", str(tmp_path / out)], capture_output=True, text=True)
        assert proc.returncode == 0, proc.stderr
        assert (tmp_path / png).read_bytes()[:4] == b"\x89PNG"
        assert proc.stderr.strip() == f"-> {tmp_path / png}"


def test_traces_default_to_the_summaries_window(results):
    """The paper shows 30 s windows: trace figures start at the file's t_transient unless
    asked for the whole record or a span."""
    from cpd_sweep.study.plots import time_window
    with xr.open_dataset(results["fig05"]) as ds:
        assert ds.attrs["t_transient"] == 0.25
        t_end = float(ds["time"].values[-1])
        assert time_window(ds) == (0.25, t_end)
        assert time_window(ds, "all") == (0.0, t_end)
        assert time_window(ds, (0.1, 0.2)) == (0.1, 0.2)
        for bad in ((0.3, 0.2), (5.0, 6.0)):
            with pytest.raises(ValueError, match="time window"):
                time_window(ds, bad)


def test_cli_plot_time_span(results, tmp_path):
    from cpd_sweep.cli import main
    png = tmp_path / "a.png"
    assert main(["plot", str(results["fig05"]), "-o", str(png), "--time", "0.1:0.2"]) == 0
    assert png.read_bytes()[:4] == b"\x89PNG"
    assert main(["plot", str(results["fig05"]), "-o", str(png), "--time", "later"]) == 2
