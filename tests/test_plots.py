"""Figures: a parameter study and traces render to PNG with unit-bearing labels."""
import numpy as np
import pytest
import xarray as xr

pytest.importorskip("matplotlib")
from cpd_sweep.plots import plot_file, plot_study, plot_traces  # noqa: E402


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


def test_study_labels_carry_units(tmp_path):
    fig = plot_study(study())
    assert fig.axes[0].get_xlabel() == "axial impact load amplitude Fa [N]"
    assert [t.get_text() for t in fig.axes[0].get_legend().get_texts()] == [
        "torsional_impact_amplitude = 0.0 N m", "torsional_impact_amplitude = 1000.0 N m"]
    assert len(fig.axes[0].lines) == 2


def test_files_render_to_png(tmp_path):
    study().to_netcdf(tmp_path / "s.nc")
    png = plot_file(tmp_path / "s.nc")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    t = np.linspace(0, 1, 50)
    tr = xr.Dataset({"bit_rotary_speed": (("mode", "time"), np.ones((2, 50)) * 12.566,
                                          {"units": "rad s-1", "long_name": "bit rotary speed"}),
                     "bit_axial_velocity": (("mode", "time"), np.ones((2, 50)) * 2e-3,
                                            {"units": "m s-1", "long_name": "bit axial velocity"})},
                    coords={"time": ("time", t, {"units": "s", "long_name": "time"}),
                            "mode": ["none", "cpd"]})
    fig = plot_traces(tr)
    speed = [ax for ax in fig.axes if ax.get_ylabel() == "bit rotary speed [rpm]"]
    assert len(speed) == 2  # one column per mode
    assert speed[0].lines[0].get_ydata()[0] == pytest.approx(120.0, rel=1e-4)
    assert [ax.get_title() for ax in fig.axes if ax.get_title()] == ["mode = none", "mode = cpd"]
    tr.to_netcdf(tmp_path / "t.nc")
    assert plot_file(tmp_path / "t.nc", tmp_path / "t.png").stat().st_size > 1000


def test_cli_plot(tmp_path):
    import subprocess
    import sys
    study().to_netcdf(tmp_path / "s.nc")
    proc = subprocess.run([sys.executable, "-m", "cpd_sweep", "plot", str(tmp_path / "s.nc"),
                           "-o", str(tmp_path / "fig.png")], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "fig.png").read_bytes()[:4] == b"\x89PNG"
