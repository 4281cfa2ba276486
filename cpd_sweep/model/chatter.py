"""Numerical chatter of the bit's axial motion: the run diagnostic (docs/model.md, "Numerical
chatter of the bit's axial speed").

The bit's axial speed of a run whose motion is that of the chain reverses at most about twice
per period of the chain's highest axial natural frequency ``f_max``: by Rice's formula a
stationary motion whose spectrum lies below ``f_max`` crosses zero on average ``2 sqrt(m2 /
m0) <= 2 f_max`` times per second (``m0``, ``m2`` its spectral moments). A bit speed that
changes sign faster than that is not a motion of the chain: it is the step, a switch being
crossed every few steps, the wear flats' ``H(v_b)`` integrated as a discontinuous force
(issue 13: the 14 kg bit node at dt = 1e-5 s, 20,000 reversals per second against ``2 f_max``
= 1,204). The kernel counts the reversals in the window (the summary
``bit_axial_reversal_rate``, a 1e-9 m/s hysteresis); :func:`chatter_warning` compares them
with ``2 f_max`` and names the size of the kick that drives them, ``sigma a l dt / m_b``
against the feed ``V0``.
"""
from __future__ import annotations

import math
import threading

import numpy as np

from cpd_sweep.model.metrics import SUMMARY_NAMES
from cpd_sweep.model.stability import _tridiagonal, remembered

CHATTER_PREFIX = "numerical chatter"
CHATTER_ATTRS = {
    "long_name": "numerical chatter of the bit axial speed",
    "flag_values": np.array([-1, 0, 1], dtype=np.int8),
    "flag_meanings": "unknown no yes",
    "rule": "1 if bit_axial_reversal_rate > 2 f_max (the chain's highest axial natural "
            "frequency, Rice's bound on the zero crossings of its motion); -1 if the rate is "
            "NaN (run not ok, window of one sample)",
}

_CACHE: dict[bytes, float] = {}
_CACHE_LOCK = threading.Lock()
_CACHE_SIZE = 256


def _highest(mass: np.ndarray, stiffness: np.ndarray, top_k: float, bit_k: float) -> float:
    if mass.size > 1 and mass[-1] == 0.0:
        # a massless bit: the nodes above, with the bit held rigidly to the last of them (its
        # stiffness bit_k at that node: the stiffest the bit's first-order link makes it)
        mass, stiffness = mass[:-1], stiffness[:-1]
    k = _tridiagonal(top_k, stiffness, mass.size)
    k[-1, -1] += bit_k
    s = 1.0 / np.sqrt(mass)
    lam = np.linalg.eigvalsh(s[:, None] * k * s[None, :]).max()
    return math.sqrt(max(lam, 0.0)) / (2.0 * math.pi)


def highest_axial_frequency(p, chain) -> float:
    """The chain's highest undamped axial natural frequency [Hz]: node masses, element
    springs, the top drive's spring on node 0 and, with the bit-rock law on, the cutting
    stiffness ``eps a zeta N`` [N/m] at the bit (as in ``model.stability``); remembered per
    distinct chain."""
    k_cut = (p.intrinsic_specific_energy * p.bit_radius * p.cutter_inclination
             * p.blade_count) if p.bit_rock_law == "detournay" else 0.0
    args = (chain.mass, chain.axial_stiffness, p.top_axial_stiffness, k_cut)
    return remembered(_CACHE, _CACHE_LOCK, _CACHE_SIZE, args, _highest)


def reversal_limit(p, chain) -> float:
    """The most reversals per second [1/s] of the bit's axial speed that a motion of the
    chain has: ``2 f_max`` (Rice), inf with the axial channel imposed (no axial motion)."""
    if p.axial_motion == "imposed":
        return math.inf
    return 2.0 * highest_axial_frequency(p, chain)


def chatter_warning(p, chain, dt: float, reversal_rate: float) -> str:
    """"" if the window's ``reversal_rate`` [1/s] of the bit axial speed is within
    :func:`reversal_limit` (or NaN), else a warning naming the rate, the limit and the
    wear-flat kick per step ``sigma a l dt / m_b`` [m/s] against ``V0``."""
    limit = reversal_limit(p, chain)
    if not reversal_rate > limit:
        return ""
    if chain.mass[-1] == 0.0:  # a massless bit: no wear-flat kick, its speed is solved for
        return (f"{CHATTER_PREFIX}: the massless bit's axial speed reversed {reversal_rate:.4g} "
                f"times per second, more than 2 f_max = {limit:.4g} (the fastest motion of the "
                "chain's modes): not a motion of the chain; a smaller dt tells whether it "
                "is the step")
    kick = p.contact_stress * p.bit_radius * p.wear_flat_length * dt / chain.mass[-1]
    ratio = f" ({kick / p.feed_velocity:.3g} V0)" if p.feed_velocity > 0 else ""
    return (f"{CHATTER_PREFIX}: the bit's axial speed reversed {reversal_rate:.4g} times per "
            f"second, more than 2 f_max = {limit:.4g} (the fastest motion of the chain's "
            f"modes); the wear-flat contact kicks the bit by sigma a l dt / m_b = {kick:.3g} "
            f"m/s per step{ratio}, and results depend on dt when that is not small against "
            "V0; axial_contact = \"set_valued\" or a smaller dt removes it")


def chatter_flag(result) -> int:
    """The ``numerical_chatter`` flag of a ``point.RunResult``: 1 if one of its warnings is
    the chatter warning, -1 if the reversal rate is unknown (NaN), else 0."""
    if any(w.startswith(CHATTER_PREFIX) for w in result.warnings):
        return 1
    return -1 if math.isnan(result.summary[SUMMARY_NAMES.index("bit_axial_reversal_rate")]) \
        else 0
