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
