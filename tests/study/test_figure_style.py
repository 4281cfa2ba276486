"""What every figure shares (study/figure_style.py): report units (kN, kN m, MPa, m/s, rpm),
symbols in point tags (``Ft = 0.5 kN m``, ``CPD (Fa = 5 kN, ...)``), labels that do not repeat
their unit, titles without a repeated name, panel letters, failed points marked, coinciding
curves said to coincide."""
import numpy as np
import pytest
import xarray as xr

pytest.importorskip("matplotlib")
from cpd_sweep.study import figure_style as fs  # noqa: E402

FA, FT = "axial_impact_amplitude", "torsional_impact_amplitude"


def modes():
    """A mode axis with the amplitudes zipped along it, as sweeps/fig14.toml writes it."""
    return xr.Dataset(coords={
        "mode": ["none", "cpd"],
        FA: ("mode", [0.0, 5e3], {"units": "N", "long_name": "axial impact load amplitude Fa"}),
        FT: ("mode", [0.0, 1e3], {"units": "N m",
                                   "long_name": "torsional impact load amplitude Ft"}),
        "impact_frequency": ("mode", [20.0, 20.0], {"units": "Hz",
                                                    "long_name": "impact frequency f"}),
        "intrinsic_specific_energy": ("intrinsic_specific_energy", [1e8, 1.2e8],
                                      {"units": "Pa",
                                       "long_name": "rock intrinsic specific energy epsilon"}),
        "rotary_speed_rpm": ("rotary_speed_rpm", [60.0, 120.0],
                             {"units": "rpm", "long_name": "top-drive rotary speed Omega0 (rpm)"})})


def test_forces_are_in_kilonewton_whatever_their_size():
    assert fs.display_units("N", [250.0]) == (1e-3, "kN")  # consistent across figures
    assert fs.display_units("N m", [0.0, 500.0]) == (1e-3, "kN m")
    assert fs.display_units("Pa", [1e8]) == (1e-6, "MPa")
    assert fs.display_units("m s-1", [2e-3]) == (1.0, "m/s")
    factor, units = fs.display_units("rad s-1")
    assert units == "rpm" and 2 * np.pi * factor == pytest.approx(60.0)


def test_point_tags_are_symbols_with_units():
    ds = modes()
    assert fs.point_tag(ds, FT, 500.0) == "Ft = 0.5 kN m"
    assert fs.point_tag(ds, FA, 5e3) == "Fa = 5 kN"
    assert fs.point_tag(ds, "intrinsic_specific_energy", 1.2e8) == "ε = 120 MPa"
    assert fs.point_tag(ds, "mode", "none") == "non-impact drilling"  # no amplitudes listed
    assert fs.point_tag(ds, "mode", "cpd") == "CPD (Fa = 5 kN, Ft = 1 kN m, f = 20 Hz)"


def test_labels_do_not_repeat_the_unit_and_write_greek_letters():
    ds = modes()
    assert fs.label(ds["rotary_speed_rpm"]) == "top-drive rotary speed Ω0 [rpm]"
    assert fs.label(ds["intrinsic_specific_energy"], units="MPa") == \
        "rock intrinsic specific energy ε [MPa]"


def test_title_drops_the_repeated_figure_name():
    assert fs.figure_title(xr.Dataset(attrs={"title": "fig14: Fig. 14: rock strength"})) == \
        "Fig. 14: rock strength"
    assert fs.figure_title(xr.Dataset(attrs={"title": "cure_map: CPD on at 300 s"})) == \
        "cure_map: CPD on at 300 s"


def test_panel_letters_and_failed_points():
    plt = fs.pyplot()
    fig, axes = plt.subplots(1, 3)
    axes[2].set_title("kept", loc="left")
    fs.letter_panels(axes)
    assert [ax.get_title(loc="left") for ax in axes] == ["(a)", "(b)", "(c) kept"]
    n = fs.mark_failed(axes[0], [1.0, 2.0, 3.0], [0.5, np.nan, 0.7], ok=[True, True, False])
    assert n == 2
    (line,) = axes[0].lines
    assert list(line.get_xdata()) == [2.0, 3.0] and line.get_marker() == "X"
    assert fs.mark_failed(axes[1], [1.0, 2.0], [0.1, 0.2]) == 0 and not axes[1].lines
    plt.close(fig)


def test_coinciding_curves_are_said_to_coincide():
    plt = fs.pyplot()
    fig, ax = plt.subplots()
    a = np.array([1.0, 2.0, 3.0])
    assert fs.coincide_note(ax, {"A": a, "B": a * 1.005, "C": a * 2}, 6.0) == "coincide: A, B"
    assert fs.coincide_note(ax, {"A": a, "B": a * 1.5}, 6.0) == ""
    assert fs.coincide_note(ax, {"A": a, "B": a, "C": a}, 3.0) == "all curves coincide"
    plt.close(fig)
