"""``stability_roots``: the characteristic roots of steady drilling as a labelled Dataset
(derivation and method: docs/model.md, "Linear stability of steady drilling")."""
from __future__ import annotations

import datetime
import functools

import numpy as np
import xarray as xr

from cpd_sweep.model.chain import build_chain
from cpd_sweep.model.dataset import provenance_attrs
from cpd_sweep.model.linear import LinearModel, linear_model
from cpd_sweep.model.params import Params, make_params
from cpd_sweep.model.roots import rightmost_roots


def mode_shape(model: LinearModel, s: complex) -> dict[str, np.ndarray]:
    """Complex amplitudes per node of the mode at root ``s``, for a unit depth-of-cut
    amplitude (``dd = 1`` m): ``{"axial": X [m/m], "torsional": Phi [rad/m]}`` (a channel not
    simulated is absent). ``X = -kappa_a (s^2 M + s C + K)^-1 e_b``, likewise in torsion."""
    out = {}
    for ch in model.channels:
        m_mat, c_mat, k_mat = ch.matrices()
        rhs = np.zeros(ch.n_nodes, dtype=complex)
        rhs[-1] = -ch.gain
        out[ch.name] = np.linalg.solve(s * s * m_mat + s * c_mat + k_mat, rhs)
    return out


def _mode_vars(model: LinearModel, s: complex, n_nodes: int) -> dict:
    shape = mode_shape(model, s) if model.law else {}
    out = {}
    for name, unit in (("axial", "1"), ("torsional", "rad m-1")):
        amp = shape.get(name, np.zeros(n_nodes, dtype=complex))
        out[f"mode_{name}_amplitude"] = ("node", np.abs(amp), {
            "units": unit, "long_name": f"leading mode, {name} amplitude per unit depth-of-cut "
                                        "amplitude (0 where the channel is imposed)"})
        out[f"mode_{name}_phase"] = ("node", np.angle(amp), {
            "units": "rad", "long_name": f"leading mode, {name} phase relative to the depth "
                                         "of cut"})
    return out


def stability_roots(params: Params | dict | None = None, count: int = 6) -> xr.Dataset:
    """The ``count`` rightmost characteristic roots of the model linearised about steady
    drilling, and the number of roots in ``Re s > 0``.

    Parameters
    ----------
    params : Params, or a dict of overrides of the defaults, as :func:`cpd_sweep.simulate`
        takes them (a preset: ``cpd_sweep.config.merged_params("paper", {...})``). Impact
        loads must be off (no steady state); the initial-state and solver settings do not
        matter.
    count : number of roots to list (int >= 1); one per conjugate pair (``frequency >= 0``)

    Returns
    -------
    xarray.Dataset over ``root`` (rightmost first): ``growth_rate`` [1/s] (Re s),
    ``frequency`` [Hz] (Im s / 2 pi); ``unstable_roots``, the number of roots with Re s > 0
    (conjugates counted: an unstable oscillatory mode counts 2); over ``node`` (top first, the
    bit last) the leading root's mode shape per unit depth-of-cut amplitude. Attributes: the
    steady state (``steady_depth_of_cut`` [m], ``delay`` [s], WOB [N], TOB [N m]) and the
    checks (``collocation_points``, 0 where the fast guesses sufficed; ``checked_line``
    [1/s]: every root right of it is listed or counted in ``checked_count``).
    """
    if isinstance(count, bool) or not isinstance(count, (int, np.integer)) or count < 1:
        raise ValueError(f"count = {count!r}: must be an integer >= 1 (roots to list)")
    if not isinstance(params, Params):
        params = make_params(params)
    model = linear_model(params)
    found = rightmost_roots(model, int(count))
    chain = build_chain(params)
    roots = found.roots
    data = {
        "growth_rate": ("root", roots.real, {"units": "s-1", "long_name": "growth rate Re s"}),
        "frequency": ("root", roots.imag / (2.0 * np.pi),
                      {"units": "Hz", "long_name": "frequency Im s / 2 pi"}),
        "unstable_roots": ((), np.int64(found.unstable), {
            "units": "1", "long_name": "characteristic roots with Re s > 0 (conjugates "
                                       "counted), by the argument principle"}),
    }
    if len(roots):
        data.update(_mode_vars(model, roots[0], chain.n_nodes))
    coords = {"root": ("root", np.arange(len(roots)), {"long_name": "root, rightmost first"}),
              "node": ("node", np.arange(chain.n_nodes), {"long_name": "node, top first, bit "
                                                                       "last"}),
              "node_depth": ("node", chain.depth, {"units": "m", "long_name": "node depth "
                                                                            "below the top"})}
    attrs = dict(_provenance(), created=datetime.datetime.now(datetime.timezone.utc).isoformat(
        timespec="seconds"))
    attrs.update(title="cpd_sweep stability roots of steady drilling",
                 steady_depth_of_cut=model.d0, delay=model.tau0, weight_on_bit=model.wob,
                 torque_on_bit=model.tob, collocation_points=found.n_cheb,
                 checked_line=found.checked_line, checked_count=found.checked_count,
                 simulated_channels=" ".join(ch.name for ch in model.channels),
                 method=("fast guesses (chain poles moved by the loop, minima of |D|)"
                         if found.n_cheb == 0 else "Chebyshev collocation guesses")
                 + ", Newton on D(s), argument-principle count with a proven step")
    return xr.Dataset(data, coords=coords, attrs=attrs)


@functools.lru_cache(maxsize=1)
def _provenance() -> dict:
    """``provenance_attrs()`` once per process: it asks git in a subprocess (about 5 ms of CPU
    and 30 ms of wall time on a loaded machine), several times the roots' own cost."""
    return provenance_attrs()


ROOT_NAMES = ("growth_rate", "frequency", "unstable_roots")


def leading_root(params: Params | dict | None = None) -> dict:
    """The rightmost characteristic root of steady drilling, as a sweep point keeps it:
    ``{"growth_rate": Re s [1/s], "frequency": Im s / 2 pi [Hz], "unstable_roots": roots in
    Re s > 0 (conjugates counted)}``; the same numbers as ``stability_roots(params, count=1)``
    (without the mode shape). Raises ValueError naming the key where there is no steady state."""
    if not isinstance(params, Params):
        params = make_params(params)
    found = rightmost_roots(linear_model(params), 1)
    s = found.roots[0]
    return {"growth_rate": float(s.real), "frequency": float(s.imag / (2.0 * np.pi)),
            "unstable_roots": int(found.unstable)}
