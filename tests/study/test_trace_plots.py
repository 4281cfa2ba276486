"""Trace figures (study/trace_plots.py): one short label per panel in report units (rpm, m/s,
m, rev, kN, kN m), a column per point, the displacements overlaid and told apart; over a long
window the slow motion as a min-max envelope with its bin mean and a raw 1 s zoom; non-finite
samples marked; panels lettered; nothing outside the figure."""
import numpy as np
import pytest
import xarray as xr

pytest.importorskip("matplotlib")
from figure_checks import assert_nothing_clipped, panels, ylabel  # noqa: E402
from shipped_sweeps import run_shortened  # noqa: E402

from cpd_sweep.study.trace_plots import envelope, plot_traces  # noqa: E402

ALL_TRACES = ["bit_axial_velocity", "bit_rotary_speed", "bit_axial_displacement", "bit_angle",
              "weight_on_bit", "torque_on_bit"]
CPD = "CPD (Fa = 5 kN, Ft = 1 kN m, f = 20 Hz)"


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    """Small real result files: fig07_08 with every plotted trace, fig05 (speeds and forces of
    one point)."""
    d = tmp_path_factory.mktemp("results")
    return {"fig07_08": run_shortened("fig07_08", d / "fig07_08.nc", 0.5, 0.25, ALL_TRACES),
            "fig05": run_shortened("fig05", d / "fig05.nc", 0.5, 0.25)}


def long_record(seconds=30.0, dt=1e-3):
    """``seconds`` of a slow 0.25 Hz swing with a 20 Hz impact ripple on top, two modes; the
    CPD speed turns NaN for the last 0.1 s (a run that diverged)."""
    t = np.round(np.arange(0.0, seconds + dt / 2, dt), 6)
    slow = 12.566 + 0.2 * np.sin(2 * np.pi * 0.25 * t)
    ripple = 0.4 * np.sin(2 * np.pi * 20.0 * t)
    speed = np.stack([slow, slow + ripple])
    speed[1, t > seconds - 0.1] = np.nan
    angle = np.stack([np.cumsum(slow) * dt, np.cumsum(slow) * dt])
    return xr.Dataset({"bit_rotary_speed": (("mode", "time"), speed,
                                            {"units": "rad s-1", "long_name": "bit speed"}),
                       "bit_angle": (("mode", "time"), angle, {"units": "rad"})},
                      coords={"time": ("time", t, {"units": "s", "long_name": "time"}),
                              "mode": ["none", "cpd"],
                              "axial_impact_amplitude": ("mode", [0.0, 5e3], {
                                  "units": "N", "long_name": "axial impact load amplitude Fa"})},
                      attrs={"title": "fig09_10: Figs. 9-10: hard rock"})


def test_traces_show_every_panel_with_units(results):
    with xr.open_dataset(results["fig07_08"]) as ds:
        fig = plot_traces(ds)
        speed_rpm = ds["bit_rotary_speed"].sel(mode="cpd").values * 60 / (2 * np.pi)
        u = ds["bit_axial_displacement"].values
        turns = ds["bit_angle"].values / (2 * np.pi)
        tob = float(abs(ds["torque_on_bit"]).max())
    assert tob < 1e3  # soft rock: still kN m, as in every figure
    labels = [ylabel(ax) for ax in fig.axes if ax.get_ylabel()]
    assert labels == ["bit speed [rpm]", "bit axial velocity [m/s]", "axial displacement [m]",
                      "bit angle [rev]", "WOB [kN]", "TOB [kN m]"]
    assert all("\n" not in ax.get_ylabel() for ax in fig.axes)
    assert [ax.get_title() for ax in fig.axes if ax.get_title()] == ["non-impact drilling", CPD]
    # a 0.25 s window: no zoom; speeds and forces one column per mode, displacements overlaid
    assert len(fig.axes) == 4 * 2 + 2
    letters = [ax.get_title(loc="left") for ax in fig.axes]
    assert letters == [f"({c})" for c in "abcdefghij"]
    speed = panels(fig, r"^bit speed")[0]
    cpd_speed = [ax for ax in fig.axes if ax.get_shared_y_axes().joined(ax, speed)
                 and ax is not speed][0]
    assert cpd_speed.lines[0].get_ydata() == pytest.approx(speed_rpm, rel=1e-6)
    (disp,) = panels(fig, r"^axial displacement")
    assert [line.get_label() for line in disp.lines] == ["non-impact drilling", CPD]
    assert disp.lines[1].get_ydata() == pytest.approx(u[1] - u[1, 0], abs=1e-9)
    looks = {(line.get_linestyle(), line.get_marker()) for line in disp.lines}
    assert len(looks) == 2  # overlaid curves told apart
    (angle,) = panels(fig, r"^bit angle")
    assert angle.lines[0].get_ydata() == pytest.approx(turns[0] - turns[0, 0], abs=1e-6)
    assert_nothing_clipped(fig)


def test_trace_forces_in_kilonewton(results):
    with xr.open_dataset(results["fig05"]) as ds:
        fig = plot_traces(ds)
        wob = ds["weight_on_bit"].values.ravel()
        tob = ds["torque_on_bit"].values.ravel()
    labels = [ylabel(ax) for ax in fig.axes]
    assert labels == ["bit speed [rpm]", "bit axial velocity [m/s]", "WOB [kN]",
                      "TOB [kN m]"]  # no displacements stored
    assert fig.axes[0].get_title() == "Ω0 = 120 rpm"
    assert panels(fig, r"\[kN\]$")[0].lines[0].get_ydata() == pytest.approx(wob / 1e3, rel=1e-6)
    assert panels(fig, r"\[kN m\]$")[0].lines[0].get_ydata() == pytest.approx(tob / 1e3,
                                                                             rel=1e-6)
    assert_nothing_clipped(fig)


def test_envelope_holds_each_bins_extremes_and_mean():
    t = np.arange(1000) * 1e-3
    y = np.sin(2 * np.pi * 20 * t) + t
    mid, lo, hi, mean = envelope(t, y, n_bins=10)
    assert mid.size == 10
    for k in range(10):
        part = y[100 * k:100 * (k + 1)]
        assert (lo[k], hi[k], mean[k]) == pytest.approx((part.min(), part.max(), part.mean()))
    mid, lo, hi, mean = envelope(t[:-3], y[:-3], n_bins=10)  # the remainder joins the last bin
    assert hi[-1] == y[891:997].max() and mid.size == 10
    assert envelope(t[:30], y[:30], n_bins=10) is None  # too short: drawn raw


def test_a_long_window_is_an_envelope_with_a_raw_zoom():
    ds = long_record()
    fig = plot_traces(ds)
    speed_row = [ax for ax in fig.axes if ax.get_shared_y_axes().joined(ax, fig.axes[0])]
    window, zoom = speed_row[0], speed_row[1]
    assert window.collections, "no min-max envelope"
    mean = window.lines[0]
    assert mean.get_xdata().size == 150  # bin means, not 30000 samples
    assert zoom.get_title() == "last 1 s, raw"
    t_zoom = zoom.lines[0].get_xdata()
    assert t_zoom.min() == pytest.approx(29.0) and t_zoom.max() == pytest.approx(30.0)
    cpd_zoom = speed_row[3]
    ripple = np.nanmax(cpd_zoom.lines[0].get_ydata()) - np.nanmin(cpd_zoom.lines[0].get_ydata())
    assert ripple > 2 * 0.4 * 60 / (2 * np.pi) * 0.9  # the 20 Hz ripple is visible in the zoom
    # the CPD speed's NaN tail is marked with a red X where it starts
    marks = [line for ax in speed_row for line in ax.lines if line.get_marker() == "X"]
    assert marks and all(m.get_xdata()[0] == pytest.approx(29.901) for m in marks)
    # the overlaid angles coincide: distinct styles and the note
    (angle,) = panels(fig, r"^bit angle")
    assert [t.get_text() for t in angle.texts] == ["curves coincide"]
    legend = [t.get_text() for t in fig.legends[0].get_texts()]
    assert legend == ["min-max in bins of 0.2 s", "bin mean", "span of the 1 s zoom"]
    assert fig._suptitle.get_text() == "Figs. 9-10: hard rock, 0-30 s"
    assert_nothing_clipped(fig)


def test_a_short_synthetic_record_one_column_per_mode():
    t = np.linspace(0, 1, 50)
    tr = xr.Dataset({"bit_rotary_speed": (("mode", "time"), np.ones((2, 50)) * 12.566,
                                          {"units": "rad s-1", "long_name": "bit rotary speed"}),
                     "bit_axial_velocity": (("mode", "time"), np.ones((2, 50)) * 2e-3,
                                            {"units": "m s-1", "long_name": "bit axial velocity"})},
                    coords={"time": ("time", t, {"units": "s", "long_name": "time"}),
                            "mode": ["none", "cpd"]})
    fig = plot_traces(tr)
    assert len(fig.axes) == 4  # two panels x one column per mode
    speed = panels(fig, r"^bit speed \[rpm\]$")
    assert len(speed) == 1  # labelled in the first column, the row shares its y axis
    assert speed[0].lines[0].get_ydata()[0] == pytest.approx(120.0, rel=1e-4)
    assert [ax.get_title() for ax in fig.axes if ax.get_title()] == ["non-impact drilling",
                                                                     "CPD"]
