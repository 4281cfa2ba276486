"""The massless bit's conditions (``bit_model = "massless"``, docs/model.md "A massless bit").

With no mass or inertia, the bit's balances are algebraic (``physics.massless``): the speed
of the bit is the one at which the damping across the last element (and the bit's own drag)
balances what the springs, the impact and the rock put on it. That has exactly one solution
only if

- the damping is positive in each simulated channel: ``c_tot = c_{b-1} + c_d > 0`` (with
  ``c_tot = 0`` the balance does not contain the speed at all);
- the wear-flat contact is set-valued at rest (``axial_contact = "set_valued"``): by the
  paper's single-valued ``H(v_b)`` with ``H(0) = 1`` a massless bit pushed with less than
  ``sigma a l`` has no speed that balances;
- the same in torsion (``static_friction = "karnopp"``, whose held range is the set-valued
  ``sgn(0)``), at ``static_friction_ratio = 1``: a static friction above the dynamic one
  makes a held and a sliding bit both solutions, and a massless bit has no state to choose;
- the string is given by its geometry (a ``lumped`` chain's last node is the bit with the
  mass given for it) and has a node above the bit.

:func:`check_bit_model` raises ValueError naming the key for each of these, and
:func:`check_given` for ``bit_mass`` or ``bit_inertia`` given together with the massless
bit (which of the two was meant cannot be told).
"""
from __future__ import annotations

import numpy as np

from cpd_sweep.model.chain import Chain

MASSLESS = "massless"


def check_given(values: dict, prefix: str = "params.") -> None:
    """Raise ValueError if ``values`` (the parameters as given) set ``bit_mass`` or
    ``bit_inertia`` together with ``bit_model = "massless"``."""
    if values.get("bit_model") != MASSLESS:
        return
    for key in ("bit_mass", "bit_inertia"):
        if key in values:
            raise ValueError(f"{prefix}{key} = {values[key]!r}: not with bit_model = "
                             "\"massless\" (the bit has no mass or inertia then); give one "
                             "or the other")


def check_bit_model(p, chain: Chain, prefix: str = "params.") -> None:
    """Raise ValueError naming the key if the massless bit is not defined for ``p`` (module
    docstring); nothing for ``bit_model = "massive"``."""
    if p.bit_model != MASSLESS:
        return
    why = "with bit_model = \"massless\""
    if p.lumped is not None:
        raise ValueError(f"{prefix}lumped: not {why}: the last lumped node is the bit, with "
                         "the mass given for it; give the string as sections (or the pipe "
                         "and collar keys), to which the massless bit is attached")
    if chain.n_nodes < 2:
        raise ValueError(f"{prefix}bit_model = \"massless\": needs a node above the bit")
    if p.bit_rock_law == "detournay":
        if p.axial_contact != "set_valued":
            raise ValueError(f"{prefix}axial_contact = {p.axial_contact!r}: must be "
                             f"\"set_valued\" {why} (by the paper's H(v_b), H(0) = 1, a "
                             "massless bit pushed with less than sigma a l has no speed)")
        if p.static_friction != "karnopp":
            raise ValueError(f"{prefix}static_friction = {p.static_friction!r}: must be "
                             f"\"karnopp\" {why} (by the paper's sgn(0) = 0 a massless bit "
                             "held by the rock has no speed)")
        if p.static_friction_ratio != 1.0:
            raise ValueError(f"{prefix}static_friction_ratio = {p.static_friction_ratio!r}: "
                             f"must be 1 {why} (above 1 a held and a sliding bit are both "
                             "solutions, and a massless bit has no state to choose between "
                             "them)")
    channels = (("axial", p.axial_motion, chain.axial_damping, chain.axial_drag),
                ("torsional", p.torsional_motion, chain.torsional_damping,
                 chain.torsional_drag))
    for name, motion, damping, drag in channels:
        if motion == "simulated" and not damping[-1] + drag[-1] > 0.0:
            raise ValueError(f"{prefix}bit_{name}_drag = {getattr(p, f'bit_{name}_drag')!r}: "
                             f"must be > 0 {why} when the last element has no {name} damping "
                             "(rayleigh_alpha, rayleigh_beta = 0): the bit's balance must "
                             "contain its speed")


def reduced_eigenvalues(inertia: np.ndarray, k_mat: np.ndarray, c_mat: np.ndarray):
    """Eigenvalues [1/s] of ``M x'' + C x' + K x = 0`` whose last node has no inertia: the
    nodes above in first-order form and the last node's first-order balance
    ``C_bb x_b' = -(C_bs x_s' + K_bs x_s + K_bb x_b)`` (``C_bb > 0``), 2 (n - 1) + 1 of them."""
    n = inertia.size
    s = n - 1
    cbb = c_mat[s, s]
    # x_b' = g_x x_s + g_v x_s' + g_b x_b
    g_x, g_v, g_b = -k_mat[s, :s] / cbb, -c_mat[s, :s] / cbb, -k_mat[s, s] / cbb
    a = np.zeros((2 * s + 1, 2 * s + 1))
    a[:s, s:2 * s] = np.eye(s)
    inv_m = 1.0 / inertia[:s, None]
    c_sb, k_sb = c_mat[:s, s], k_mat[:s, s]
    a[s:2 * s, :s] = -inv_m * (k_mat[:s, :s] + np.outer(c_sb, g_x))
    a[s:2 * s, s:2 * s] = -inv_m * (c_mat[:s, :s] + np.outer(c_sb, g_v))
    a[s:2 * s, 2 * s] = -(k_sb + c_sb * g_b) / inertia[:s]
    a[2 * s, :s], a[2 * s, s:2 * s], a[2 * s, 2 * s] = g_x, g_v, g_b
    return np.linalg.eigvals(a)
