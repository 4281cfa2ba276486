"""The drill-string equations as a vectorised numpy right-hand side, written afresh from the
docstrings of ``cpd_sweep.physics.rhs``, ``bit_rock`` and ``impact`` (nothing of the kernel is
called): chain accelerations, top-drive spring-dampers, buoyed weight, impacts at the bit and
the Detournay-Defourny law with its ramp, Heaviside and sign switches.

The depth of cut is ``d = u_b(t) - u_b(t - tau)`` with ``theta_b(t) - theta_b(t - tau) =
2 pi / N``; the right-hand side asks a history object for ``u_b`` at the angle
``theta_b(t) - 2 pi / N`` (``history.lookup(theta) -> (u, t)``).
"""
from __future__ import annotations

import math

import numpy as np


def waveform(kind: int, x: float) -> float:
    """Unit impact waveform: 0 sine, 1 rectified sine, 2 half sine."""
    s = math.sin(x)
    if kind == 0:
        return s
    if kind == 1:
        return abs(s)
    return max(s, 0.0)


def bit_rock(d, v_b, omega_b, r) -> tuple[float, float]:
    """Weight and torque on bit ``(W, T)`` of the non-smooth law; ``r`` is the run record.

    W = eps a zeta R(N d) H(omega_b) + sigma a l H(N d) H(v_b)
    T = 1/2 eps a^2 R(N d) H(omega_b) + 1/2 mu gamma a^2 sigma l H(N d) H(v_b) sgn(omega_b)
    with R(x) = max(x, 0), H(0) = 1 and sgn(0) = 0.
    """
    nd = r["N"] * d
    cut = nd if (nd >= 0.0 and omega_b >= 0.0) else 0.0
    contact = 1.0 if (nd >= 0.0 and v_b >= 0.0) else 0.0
    sgn = 1.0 if omega_b > 0.0 else (-1.0 if omega_b < 0.0 else 0.0)
    a = r["a"]
    w = r["eps"] * a * r["zeta"] * cut + r["sigma"] * a * r["wear"] * contact
    t = 0.5 * r["eps"] * a * a * cut \
        + 0.5 * r["mu"] * r["gamma"] * a * a * r["sigma"] * r["wear"] * contact * sgn
    return w, t


class Equations:
    """``dy/dt`` of the ``4 n`` states ``(u, v, theta, omega)`` for one :class:`Problem`."""

    def __init__(self, prob):
        if prob.rec["axial_imposed"] or prob.rec["torsional_imposed"]:
            raise NotImplementedError("the peers implement the fully simulated string only")
        n, tab = prob.n, prob.tab
        self.n, self.r = n, prob.rec
        self.inv_m, self.inv_j = tab[0].copy(), tab[1].copy()
        self.ka, self.kt = tab[2, :n - 1].copy(), tab[3, :n - 1].copy()
        self.ca, self.ct = tab[4, :n - 1].copy(), tab[5, :n - 1].copy()
        self.weight = tab[6].copy()
        self.shift = 2.0 * math.pi / prob.rec["N"]
        self.last = {}  # diagnostics of the last call

    @staticmethod
    def _chain(x, xd, k, c, inv_m, load, top, bit, out):
        """Accelerations of a spring-damper chain with end loads ``top`` and ``bit``."""
        tension = k * (x[1:] - x[:-1]) + c * (xd[1:] - xd[:-1])
        out[:] = load
        out[:-1] += tension
        out[1:] -= tension
        out[0] += top
        out[-1] += bit
        out *= inv_m

    def __call__(self, t, y, history, out=None):
        """Right-hand side at ``(t, y)``; ``out`` (length 4 n) is filled and returned."""
        n, r = self.n, self.r
        b = n - 1
        if out is None:
            out = np.empty(4 * n)
        u, v, th, om = y[:n], y[n:2 * n], y[2 * n:3 * n], y[3 * n:]
        u_prev, t_prev = history.lookup(th[b] - self.shift)
        d = u[b] - u_prev
        wob, tob = bit_rock(d, v[b], om[b], r) if r["law"] == 1 else (0.0, 0.0)
        hook = r["k0a"] * (u[0] - r["V0"] * t) + r["c0a"] * (v[0] - r["V0"])
        torque = r["k0t"] * (r["Omega0"] * t - th[0]) + r["c0t"] * (r["Omega0"] - om[0])
        fa = r["Fa"] * waveform(r["waveform"], r["omega_impact"] * t + r["phase_a"])
        ft = r["Ft"] * waveform(r["waveform"], r["omega_impact"] * t + r["phase_t"])
        out[:n] = v
        out[2 * n:3 * n] = om
        self._chain(u, v, self.ka, self.ca, self.inv_m, self.weight, -hook, fa - wob,
                    out[n:2 * n])
        self._chain(th, om, self.kt, self.ct, self.inv_j, 0.0, torque, ft - tob, out[3 * n:])
        self.last = {"wob": wob, "tob": tob, "doc": d, "tau": t - t_prev}
        return out
