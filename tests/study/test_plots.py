"""Figures of the parameter studies (study/plots.py) and plot_file: legends in symbols and
units, panel letters, the severity bands said to be a reconstruction, coinciding curves told
apart, failed points marked, every label on one line inside the figure; files render to PNG.
The trace figures: test_trace_plots.py."""
import numpy as np
import pytest
import xarray as xr

pytest.importorskip("matplotlib")
from figure_checks import assert_nothing_clipped, ylabel  # noqa: E402
from shipped_sweeps import run_shortened  # noqa: E402

from cpd_sweep.study.figure_style import BAND_NOTE, FAILED_LABEL  # noqa: E402
from cpd_sweep.study.plots import plot_file, plot_study  # noqa: E402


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
    """Small real result files: fig05 (speeds, forces of one point) and the fig14
    rock-strength study."""
    d = tmp_path_factory.mktemp("results")
    return {"fig05": run_shortened("fig05", d / "fig05.nc", 0.5, 0.25),
            "fig14": run_shortened("fig14", d / "fig14.nc", 0.5, 0.25)}


def test_study_labels_carry_units():
    fig = plot_study(study())
    assert fig.axes[0].get_xlabel() == "axial impact load amplitude Fa [kN]"  # N -> kN
    assert list(fig.axes[0].lines[0].get_xdata()) == [0.0, 5.0, 10.0]
    for ax in fig.axes:  # symbols and units, not parameter names
        assert [t.get_text() for t in ax.get_legend().get_texts()] == ["Ft = 0 kN m",
                                                                      "Ft = 1 kN m"]
    assert len(fig.axes[0].lines) == 2
    assert ylabel(fig.axes[0]) == "Sa, RMS bit axial acceleration [g]"
    assert ylabel(fig.axes[1]).startswith("S1, ")
    assert "\n" not in fig.axes[1].get_ylabel()  # one line
    assert_nothing_clipped(fig)


def test_study_panels_lettered_bands_noted_title_once():
    fig = plot_study(study().assign_attrs(title="fig11: Fig. 11: amplitudes"))
    assert [ax.get_title(loc="left") for ax in fig.axes] == ["(a)", "(b)"]
    assert fig.legends[0].get_title().get_text() == BAND_NOTE
    assert "reconstruction" in BAND_NOTE
    assert fig._suptitle.get_text() == "Fig. 11: amplitudes"


def test_curves_that_coincide_are_told_apart_and_said_to_coincide():
    ds = study()
    ds["Sa"][:] = np.array([[0.4, 0.4], [0.5, 0.5], [0.6, 0.6]])  # Ft changes nothing in Sa
    fig = plot_study(ds)
    sa, s1 = fig.axes
    looks = {(line.get_marker(), line.get_linestyle()) for line in sa.lines}
    assert len(looks) == 2  # each curve its own marker and line style
    assert [t.get_text() for t in sa.texts] == ["curves coincide"]
    assert not s1.texts  # S1 = 0.8 Sa of the original: apart


def test_failed_and_non_finite_points_are_marked():
    ds = study()
    ds["Sa"][1, 0] = np.nan  # non-finite at Fa 5 kN, Ft 0
    ds["S1"][1, 0] = np.nan
    ds["status"] = (ds["Sa"].dims, np.array([[0, 0], [1, 0], [0, 2]], dtype=np.int8))
    fig = plot_study(ds)
    for ax in fig.axes:
        marks = [line for line in ax.lines if line.get_marker() == "X"]
        assert sorted(x for m in marks for x in m.get_xdata()) == [5.0, 10.0]
    assert FAILED_LABEL in [t.get_text() for t in fig.legends[0].get_texts()]
    clean = plot_study(study())
    assert not [line for ax in clean.axes for line in ax.lines if line.get_marker() == "X"]


def test_small_forces_are_kilonewton_too():
    fa = ("axial_impact_amplitude", [0.0, 250.0, 500.0], {"units": "N", "long_name": "Fa"})
    ds = study().assign_coords(axial_impact_amplitude=fa)
    fig = plot_study(ds)
    assert fig.axes[0].get_xlabel() == "Fa [kN]"  # the same unit in every figure
    assert list(fig.axes[0].lines[0].get_xdata()) == [0.0, 0.25, 0.5]


def test_rock_strength_study_in_mpa(results):
    """Fig. 14 sweeps intrinsic_specific_energy in Pa: the axis shows 100-140 MPa, no 1e8."""
    with xr.open_dataset(results["fig14"]) as ds:
        fig = plot_study(ds)
    fig.canvas.draw()  # the tick formatters' offsets are set at draw time
    for ax in fig.axes:
        assert ax.get_xlabel() == "rock intrinsic specific energy ε [MPa]"
        assert ax.lines[0].get_xdata() == pytest.approx([100, 110, 120, 130, 140])
        assert ax.xaxis.get_major_formatter().get_offset() == ""  # no "1e8" offset
        assert [t.get_text() for t in ax.get_legend().get_texts()] == [
            "non-impact drilling", "CPD (Fa = 5 kN, Ft = 1 kN m, f = 20 Hz)"]
    assert_nothing_clipped(fig)


def test_files_render_to_png(tmp_path):
    study().to_netcdf(tmp_path / "s.nc")
    png = plot_file(tmp_path / "s.nc")
    assert png == tmp_path / "s.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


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
