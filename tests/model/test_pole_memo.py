"""The chain poles of the linear model (``Channel.poles``) are remembered per process by chain
(``stability.remembered``): the same chain answers from the memo, another chain is solved; the
residues agree with the receptance they expand (checked against ``Channel.receptance``, an
independent O(n) elimination)."""
import numpy as np

from cpd_sweep.model import linear
from cpd_sweep.model.linear import linear_model
from cpd_sweep.model.params import make_params


def _axial(**kw):
    return linear_model(make_params(kw)).channels[0]


def test_poles_are_remembered_per_chain_and_expand_the_receptance(monkeypatch):
    monkeypatch.setattr(linear, "_POLE_CACHE", {})
    solved = []
    real = linear._solve_poles

    def counting(inertia, *arrays):
        solved.append(inertia.size)
        return real(inertia, *arrays)

    monkeypatch.setattr(linear, "_solve_poles", counting)
    a = _axial()
    first = a.poles()
    assert _axial().poles() is first  # an equal chain (a new object): from the memo
    assert len(solved) == 1 and len(linear._POLE_CACHE) == 1
    other = _axial(pipe_length=2000.0)
    other.poles()
    assert len(solved) == 2 and len(linear._POLE_CACHE) == 2
    lam, res = first
    s = np.array([0.3 + 7.0j, -0.1 + 40.0j])
    g, _ = a.receptance(s)
    expanded = (res[None, :] / (s[:, None] - lam[None, :])).sum(axis=1)
    np.testing.assert_allclose(expanded, g, rtol=1e-8)


def test_the_pole_memo_is_cleared_when_full(monkeypatch):
    monkeypatch.setattr(linear, "_POLE_CACHE", {bytes([k]): None for k in range(64)})
    _axial().poles()
    assert len(linear._POLE_CACHE) == 1  # full at 64 chains: cleared, then this one kept


def test_the_poles_are_those_of_the_memo_key():
    # the solver sees only the key's arrays: the key of another chain gives that chain's poles
    a, b = _axial(), _axial(pipe_length=2000.0, pipe_outer_diameter=0.15)
    key = (b.inertia, b.stiffness, b.damping, b.node_drag(),
           np.array([b.top_stiffness, b.top_damping]))
    lam, res = linear._solve_poles(*key)
    s = np.array([0.2 + 5.0j])
    np.testing.assert_allclose((res / (s[0] - lam)).sum(), b.receptance(s)[0][0], rtol=1e-8)
    assert lam.size != a.poles()[0].size
