"""The model linearised about steady drilling: the chain channels, the bit's receptances and the
characteristic function of the delayed loop (derivation: docs/model.md, "Linear stability of
steady drilling").

About steady drilling (bit speeds ``V0 > 0``, ``Omega0 > 0``, depth of cut ``d0 > 0``: every
switch of the bit-rock law in its smooth branch) the law's perturbation is linear in the depth
of cut alone (the wear-flat forces are constant there)::

    dW = kappa_a dd,  kappa_a = eps a zeta N  [N/m];   dT = kappa_t dd,  kappa_t = eps a^2 N / 2  [N]

and the depth of cut, with its state-dependent delay, perturbs as
``dd = x_b(t) - x_b(t - tau0) - (V0 / Omega0) (phi_b(t) - phi_b(t - tau0))``,
``tau0 = 2 pi / (N Omega0)`` (``x``, ``phi``: axial and angular perturbations). Each simulated
channel is a linear chain ``(s^2 M + s C + K) X = -e_b kappa dd``; with the bit's driving-point
receptance ``G(s) = [(s^2 M + s C + K)^-1]_bb`` of each, the characteristic function is

    D(s) = 1 + (1 - exp(-s tau0)) H(s),     H(s) = kappa_a G_a(s) - (V0 / Omega0) kappa_t G_t(s)

(an imposed channel does not move: its term is absent).
"""
from __future__ import annotations

import math
import threading
from dataclasses import dataclass

import numpy as np

from cpd_sweep.model.chain import build_chain
from cpd_sweep.model.initial import steady_loads
from cpd_sweep.model.stability import remembered

_POLE_CACHE: dict[bytes, tuple] = {}
_POLE_LOCK = threading.Lock()
_POLE_CACHE_SIZE = 64  # chains remembered before the memo is cleared
IMPACT_KEYS = ("axial_impact_amplitude", "torsional_impact_amplitude")
# every parameter check_steady reads (a sweep checks each combination of the axes setting them)
STEADY_KEYS = IMPACT_KEYS + ("static_friction", "static_friction_speed", "rotary_speed",
                             "axial_motion", "torsional_motion")


@dataclass(frozen=True)
class Channel:
    """One simulated linear chain channel (axial or torsional), SI units.

    inertia : (n,) kg or kg m2; stiffness, damping : (n - 1,) element values;
    top_stiffness, top_damping : the top-drive spring-damper on node 0;
    gain : bit load per metre of depth of cut [N/m or N m/m] (``kappa``);
    weight : the channel's bit coordinate's weight in ``dd`` (1 axially, ``-V0/Omega0``
        [m/rad] in torsion); drag : (n,) absolute (mud) drag of each node, on the diagonal
        of C [N s/m or N m s/rad] (``model.options``)
    """

    name: str
    inertia: np.ndarray
    stiffness: np.ndarray
    damping: np.ndarray
    top_stiffness: float
    top_damping: float
    gain: float
    weight: float
    drag: np.ndarray | None = None

    def node_drag(self) -> np.ndarray:
        return np.zeros(self.n_nodes) if self.drag is None else np.asarray(self.drag, float)

    @property
    def n_nodes(self) -> int:
        return self.inertia.size

    def matrices(self):
        """``(M, C, K)`` dense (n, n) matrices of the chain with its top spring-damper."""
        n = self.n_nodes
        k_mat, c_mat = np.zeros((n, n)), np.zeros((n, n))
        for mat, top, elem in ((k_mat, self.top_stiffness, self.stiffness),
                               (c_mat, self.top_damping, self.damping)):
            mat[0, 0] += top
            for i, val in enumerate(elem):
                mat[i, i] += val
                mat[i + 1, i + 1] += val
                mat[i, i + 1] -= val
                mat[i + 1, i] -= val
        return np.diag(self.inertia), c_mat + np.diag(self.node_drag()), k_mat

    def first_order(self) -> np.ndarray:
        """The (2n, 2n) first-order matrix of the free chain, state ``(x, x')``."""
        n = self.n_nodes
        m_mat, c_mat, k_mat = self.matrices()
        a = np.zeros((2 * n, 2 * n))
        a[:n, n:] = np.eye(n)
        a[n:, :n] = -k_mat / self.inertia[:, None]
        a[n:, n:] = -c_mat / self.inertia[:, None]
        return a

    def receptance(self, s):
        """Bit driving-point receptance ``G(s)`` [m/N or rad/(N m)] and ``dG/ds``, for an array
        of complex ``s`` [1/s]: Gaussian elimination of the tridiagonal dynamic stiffness from
        the top node down (exact, O(n) per point)."""
        s = np.asarray(s, dtype=complex)
        m, k, c = self.inertia, self.stiffness, self.damping
        n = m.size
        # diagonal a_i(s) = m_i s^2 + sum of the adjacent springs-dampers; off-diagonal -e_i(s)
        k_diag = np.zeros(n)
        c_diag = np.zeros(n)
        k_diag[0], c_diag[0] = self.top_stiffness, self.top_damping
        k_diag[:-1] += k
        k_diag[1:] += k
        c_diag[:-1] += c
        c_diag[1:] += c
        c_diag += self.node_drag()
        g = m[0] * s * s + c_diag[0] * s + k_diag[0]
        dg = 2.0 * m[0] * s + c_diag[0]
        for i in range(1, n):
            e = k[i - 1] + s * c[i - 1]
            ratio = e / g
            g, dg = (m[i] * s * s + c_diag[i] * s + k_diag[i] - e * ratio,
                     2.0 * m[i] * s + c_diag[i] - 2.0 * c[i - 1] * ratio + ratio * ratio * dg)
        return 1.0 / g, -dg / (g * g)

    def poles(self):
        """Eigenvalues ``lam_k`` [1/s] of the free chain and the residues ``r_k`` of its bit
        receptance, ``G(s) = sum_k r_k / (s - lam_k)`` (modal expansion); remembered per
        process by chain (the points of a map mostly share their string)."""
        arrays = (self.inertia, self.stiffness, self.damping, self.node_drag(),
                  np.array([self.top_stiffness, self.top_damping]))
        return remembered(_POLE_CACHE, _POLE_LOCK, _POLE_CACHE_SIZE, arrays, _solve_poles)


def _solve_poles(inertia, stiffness, damping, drag, top):
    """:meth:`Channel.poles` of the chain given by the memo's key, and by nothing else
    (``top``: top stiffness and damping): the eigenproblem of its :meth:`Channel.first_order`,
    ``(eigenvalues [1/s], residues of the bit receptance)``."""
    chain = Channel("poles", inertia, stiffness, damping, float(top[0]), float(top[1]),
                    gain=0.0, weight=0.0, drag=drag)
    n = chain.n_nodes
    lam, vec = np.linalg.eig(chain.first_order())
    left = np.linalg.solve(vec, np.eye(2 * n)[:, 2 * n - 1]) / inertia[-1]
    return lam, vec[n - 1, :] * left


@dataclass(frozen=True)
class LinearModel:
    """The linearised steady-drilling model: the simulated channels and the constant delay.

    channels : the simulated channels (axial and/or torsional); tau0 [s]; d0 [m], wob [N],
    tob [N m]: the steady depth of cut and loads; law : False for ``bit_rock_law = "none"``
    (no loop: the roots are the chain's eigenvalues).
    """

    channels: tuple[Channel, ...]
    tau0: float
    d0: float
    wob: float
    tob: float
    law: bool

    def loop_gain(self, s):
        """``H(s)`` and ``dH/ds`` (module docstring) for an array of ``s``."""
        s = np.asarray(s, dtype=complex)
        h, dh = np.zeros_like(s), np.zeros_like(s)
        if not self.law:
            return h, dh
        for ch in self.channels:
            g, dg = ch.receptance(s)
            h += ch.gain * ch.weight * g
            dh += ch.gain * ch.weight * dg
        return h, dh

    def characteristic(self, s):
        """``D(s) = 1 + (1 - exp(-s tau0)) H(s)`` and ``dD/ds``."""
        s = np.asarray(s, dtype=complex)
        h, dh = self.loop_gain(s)
        ex = np.exp(-s * self.tau0)
        return 1.0 + (1.0 - ex) * h, self.tau0 * ex * h + (1.0 - ex) * dh

    def poles(self):
        """Poles ``lam_k`` of ``H`` (the simulated channels' eigenvalues) and the residues
        ``h_k`` of ``H`` there."""
        lam, res = [], []
        for ch in self.channels:
            lk, rk = ch.poles()
            lam.append(lk)
            res.append(rk * ch.gain * ch.weight * (1.0 if self.law else 0.0))
        return np.concatenate(lam), np.concatenate(res)


def check_steady(p) -> None:
    """Raise ValueError naming the key where ``p`` has no steady drilling state."""
    for key in IMPACT_KEYS:
        if getattr(p, key) != 0.0:
            raise ValueError(f"params.{key} = {getattr(p, key)!r}: an impact load has no steady "
                             "drilling state to linearise about; the stability analysis needs "
                             "both impact amplitudes = 0")
    if p.static_friction == "karnopp" and p.rotary_speed <= p.static_friction_speed:
        raise ValueError(f"params.static_friction_speed = {p.static_friction_speed!r}: the "
                         f"Karnopp band reaches the rotary speed {p.rotary_speed!r} rad/s, so "
                         "steady drilling is inside the stick law; the stability analysis "
                         "needs rotary_speed > static_friction_speed")
    if p.bit_model == "massless":
        raise ValueError("params.bit_model = 'massless': the stability analysis linearises a "
                         "bit node with mass and inertia; it is not built for the massless "
                         "bit (use 'massive', or simulate)")
    if p.axial_motion == "imposed" and p.torsional_motion == "imposed":
        raise ValueError("params.axial_motion and params.torsional_motion are both 'imposed': "
                         "nothing moves, there is no root; simulate at least one channel")


def linear_model(p) -> LinearModel:
    """The linearised model of :class:`Params` ``p`` about its steady drilling state."""
    check_steady(p)
    chain = build_chain(p)
    n_blades = float(p.blade_count)
    tau0 = 2.0 * math.pi / (n_blades * p.rotary_speed)
    d0, wob, tob = steady_loads(p)
    eps, a = p.intrinsic_specific_energy, p.bit_radius
    channels = []
    if p.axial_motion == "simulated":
        channels.append(Channel("axial", chain.mass, chain.axial_stiffness, chain.axial_damping,
                                p.top_axial_stiffness, p.top_axial_damping,
                                gain=eps * a * p.cutter_inclination * n_blades, weight=1.0,
                                drag=chain.axial_drag))
    if p.torsional_motion == "simulated":
        channels.append(Channel("torsional", chain.inertia, chain.torsional_stiffness,
                                chain.torsional_damping, p.top_torsional_stiffness,
                                p.top_torsional_damping, gain=0.5 * eps * a * a * n_blades,
                                weight=-p.feed_velocity / p.rotary_speed,
                                drag=chain.torsional_drag))
    return LinearModel(tuple(channels), tau0, d0, wob, tob, law=p.bit_rock_law == "detournay")
