"""The stability map: the leading root over a grid, and its figure."""
import math

import numpy as np
import pytest

import cpd_sweep
from cpd_sweep.config import merged_params
from cpd_sweep.study.stability_map import plot_stability_map, stability_map

pytest.importorskip("matplotlib")


def test_map_is_the_roots_at_each_point_and_crosses_the_closed_form_boundary(tmp_path):
    """One axial DOF with rotation imposed (constant delay): at the rotary speed of the
    least-gain lobe the boundary is kappa = 2 k z (1 + z) (tests/model/test_roots.py); the map
    changes sign across it, and each cell is ``stability_roots`` at that point."""
    m, k, c, a, zeta, n = 100.0, 1e6, 400.0, 0.108, 0.6, 5
    z = c / (2 * math.sqrt(k * m))
    w = math.sqrt(k / m) * math.sqrt(1 + 2 * z)
    g = 1 / (k - m * w * w + 1j * c * w)
    tau = ((2 * np.angle(g) - math.pi) % (2 * math.pi) + 2 * math.pi) / w
    omega = 2 * math.pi / (n * tau)
    eps_lim = 2 * k * z * (1 + z) / (a * zeta * n)
    base = dict(lumped=dict(node_mass=[m], node_inertia=[1.0], element_axial_stiffness=[],
                            element_torsional_stiffness=[]),
                top_axial_stiffness=k, top_axial_damping=c, torsional_motion="imposed",
                bit_radius=a, cutter_inclination=zeta, blade_count=n)
    ds = stability_map(("rotary_speed", [0.97 * omega, omega, 1.03 * omega]),
                       ("intrinsic_specific_energy", [0.99 * eps_lim, 1.01 * eps_lim]),
                       overrides=base)
    assert ds.growth_rate.dims == ("intrinsic_specific_energy", "rotary_speed")
    assert ds.growth_rate.values[0, 1] < 0 < ds.growth_rate.values[1, 1]
    assert list(ds.unstable_roots.values[:, 1]) == [0, 2]
    one = cpd_sweep.stability_roots(merged_params(None, dict(
        base, rotary_speed=1.03 * omega, intrinsic_specific_energy=1.01 * eps_lim)), 1)
    assert ds.growth_rate.values[1, 2] == float(one.growth_rate[0])
    assert ds.frequency.values[1, 2] == float(one.frequency[0])
    out = plot_stability_map(ds, tmp_path / "map.png", frequency_contours=True)
    assert out.stat().st_size > 10_000 and out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def synthetic_map():
    """A stability sweep's result over rotary speed x feed velocity: decay rates 100x smaller
    than the growth rates, one failed point, on preset paper (120 rpm, 2.22e-3 m/s)."""
    import xarray as xr
    rpm = np.array([60.0, 100.0, 140.0, 180.0])
    vf = np.array([1.5e-3, 2.5e-3, 3.5e-3])
    g = np.array([[2.0, -0.01, -0.02, 3.0], [2.0, -0.01, 1.0, 3.0], [2.0, np.nan, 1.0, 3.0]])
    status = np.where(np.isfinite(g), 0, 2).astype(np.int8)
    dims = ("feed_velocity", "rotary_speed_rpm")
    return xr.Dataset(
        {"growth_rate": (dims, g, {"units": "s-1"}), "frequency": (dims, np.ones_like(g)),
         "status": (dims, status)},
        coords={"rotary_speed_rpm": ("rotary_speed_rpm", rpm, {
                    "units": "rpm", "long_name": "top-drive rotary speed Omega0 (rpm)"}),
                "feed_velocity": ("feed_velocity", vf, {
                    "units": "m s-1", "long_name": "top-drive feed velocity V0"})},
        attrs={"analysis": "stability", "preset": "paper", "sweep_toml": "[params]\n"})


def test_map_scale_is_symmetric_the_operating_point_and_failed_points_marked():
    from cpd_sweep.study.stability_map import operating_point, stability_figure
    ds = synthetic_map()
    fig = stability_figure(ds)
    ax = fig.axes[0]
    norm = ax.collections[0].norm
    assert norm.vmin == -norm.vmax == -3.0  # a decay of 0.01 1/s is pale, not deep blue
    assert 0.4 < norm(-0.01) < 0.5 and norm(-3.0) == 0.0  # TwoSlopeNorm(0, -0.02, 3): 0.25
    assert ax.get_xlabel() == "top-drive rotary speed Ω0 [rpm]"  # the unit once
    assert ax.get_ylabel() == "top-drive feed velocity V0 [m/s]"
    assert operating_point(ds) == pytest.approx({"rotary_speed_rpm": 120.0,
                                                 "feed_velocity": 2.22e-3})
    unsaid = ds.copy()
    del unsaid.attrs["sweep_toml"]  # a map from stability_map(): its overrides are not stored
    assert operating_point(unsaid) == {}
    (star,) = [ln for ln in ax.lines if ln.get_marker() == "*"]
    assert (star.get_xdata()[0], star.get_ydata()[0]) == pytest.approx((120.0, 2.22e-3))
    (failed,) = [ln for ln in ax.lines if ln.get_marker() == "X"]
    assert list(zip(failed.get_xdata(), failed.get_ydata())) == [(100.0, 3.5e-3)]
    (stable,) = [ln for ln in ax.lines if ln.get_marker() == "o"]
    assert len(stable.get_xdata()) == 3
    legend = [t.get_text() for t in fig.legends[0].get_texts()]
    assert "operating point (paper): 120 rpm, 0.00222 m/s" in legend
    assert "failed or non-finite point" in legend
