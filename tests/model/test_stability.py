"""The RK4 stability limit against the closed form for an undamped chain, and in the time domain."""
import math

import numpy as np
import pytest
from scipy.linalg import eigh

from cpd_sweep.model.chain import build_chain
from cpd_sweep.model.params import make_params
from cpd_sweep.model.point import run_point
from cpd_sweep.model.solver import Output, Solver
from cpd_sweep.model.stability import rk4_radius, stability_limit


def test_rk4_region_on_the_axes():
    # |R(iy)| <= 1 up to y = 2 sqrt(2); on the negative real axis up to about 2.7853
    r = rk4_radius(np.array([1j, -1.0 + 0j]))
    assert r[0] == pytest.approx(2 * math.sqrt(2), rel=1e-9)
    assert r[1] == pytest.approx(2.785293563405282, rel=1e-9)


def test_undamped_chain_limit_is_2sqrt2_over_omega_max():
    p = make_params({"rayleigh_alpha": 0.0, "rayleigh_beta": 0.0, "top_axial_damping": 0.0,
                     "top_torsional_damping": 0.0, "bit_rock_law": "none"})
    chain = build_chain(p)
    omega_max = 0.0
    for mass, stiff, k_top in ((chain.mass, chain.axial_stiffness, p.top_axial_stiffness),
                               (chain.inertia, chain.torsional_stiffness,
                                p.top_torsional_stiffness)):
        n = mass.size
        k = np.zeros((n, n))
        for i, val in enumerate(stiff):
            k[i:i + 2, i:i + 2] += val * np.array([[1, -1], [-1, 1]])
        k[0, 0] += k_top
        omega_max = max(omega_max, math.sqrt(eigh(k, np.diag(mass), eigvals_only=True)[-1]))
    assert stability_limit(p, chain) == pytest.approx(2 * math.sqrt(2) / omega_max, rel=1e-6)


def test_stable_dt_is_below_the_limit_and_runs_stably():
    p = make_params({"intrinsic_specific_energy": 50e6, "contact_stress": 50e6})
    r = run_point(p, Solver(dt="stable", t_end=2.0), Output(stride=0))
    assert r.dt <= 0.5 * stability_limit(p, build_chain(p)) * (1 + 1e-12)
    assert r.status == 0 and np.all(np.isfinite(r.summary[:4]))


def test_a_diverging_run_ends_with_a_status_not_a_crash(monkeypatch):
    # force a step 3x above the stability limit (the public API refuses it) to make RK4 diverge
    from cpd_sweep.model import point as model
    p = make_params({"intrinsic_specific_energy": 50e6, "contact_stress": 50e6})
    limit = stability_limit(p, build_chain(p))
    monkeypatch.setattr(model, "resolve_dt", lambda *args: 3 * limit)
    r = run_point(p, Solver(t_end=20.0), Output(stride=1))
    assert r.status == model.Status.non_finite
    assert np.all(np.isnan(r.summary))
    finite = np.isfinite(r.traces[1])
    assert finite[0] and not finite[-1]  # recorded up to the blow-up, NaN after
    # but the time row stays the sample times k dt (a sweep's time axis may come from it)
    np.testing.assert_allclose(r.traces[0], np.arange(r.traces.shape[1]) * r.dt, rtol=1e-12)


def test_tabulated_boundary_matches_the_direct_search():
    from cpd_sweep.model.stability import boundary_radius
    directions = np.exp(1j * np.linspace(np.pi / 2, np.pi, 3001))
    assert np.max(np.abs(boundary_radius(directions) / rk4_radius(directions) - 1)) < 1e-6


class ClearedByAnotherThread(dict):
    """A limit memo that another thread clears right after each look-up: the check-then-index
    race of the threads scheduler (issue 16), made certain."""

    def __contains__(self, key):
        found = super().__contains__(key)
        self.clear()
        return found

    def get(self, key, default=None):
        value = super().get(key, default)
        self.clear()
        return value


def test_the_limit_memo_survives_a_clear_by_another_thread(monkeypatch):
    from cpd_sweep.model import stability
    chain = build_chain(make_params({}))
    args = (chain.inertia, chain.torsional_stiffness, chain.torsional_damping, 1e4, 500.0)
    expected = stability._channel_limit(*args)
    monkeypatch.setattr(stability, "_CACHE", ClearedByAnotherThread())
    assert stability._cached_channel_limit(*args) == expected   # solved, then remembered
    assert stability._cached_channel_limit(*args) == expected   # found, then cleared at once
