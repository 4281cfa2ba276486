"""RK4 stability limit of the linearised drill string, for ``dt = "auto"`` and for checking a
given ``dt``.

The linear part of each simulated channel is ``M x'' + C x' + K x = ...`` with the chain's
element springs and dampers, the nodes' absolute drag (an option), the top-drive
spring-damper at node 0 and, axially, the cutting stiffness ``eps a zeta N`` of the bit-rock
law at the bit (``dW/du_b`` while cutting). Classical
RK4 is stable for ``h lambda`` inside the region ``|1 + z + z^2/2 + z^3/6 + z^4/24| <= 1``; the
limit is the smallest, over the eigenvalues of the first-order system, of the distance from
the origin to that boundary along the eigenvalue's ray, divided by ``|lambda|``. Eigenvalues
with a positive real part (physical instabilities such as the regenerative axial mode) and
the zero eigenvalues of rigid-body motion cannot be made stable by any step and are skipped.
"""
from __future__ import annotations

import functools
import hashlib
import threading

import numpy as np

from cpd_sweep.model.massless import reduced_eigenvalues


def _tridiagonal(values_top, element_values, n):
    mat = np.zeros((n, n))
    for i, val in enumerate(element_values):
        mat[i, i] += val
        mat[i + 1, i + 1] += val
        mat[i, i + 1] -= val
        mat[i + 1, i] -= val
    mat[0, 0] += values_top
    return mat


def channel_eigenvalues(inertia, stiffness, damping, top_k, top_c, bit_k=0.0, drag=None):
    """Eigenvalues [1/s] of one linear channel in first-order form; ``drag`` (n,) is the
    nodes' absolute damping (on the diagonal of C). A last node without inertia (a massless
    bit) has a first-order balance instead (``model.massless.reduced_eigenvalues``)."""
    n = inertia.size
    k_mat = _tridiagonal(top_k, stiffness, n)
    c_mat = _tridiagonal(top_c, damping, n)
    if drag is not None:
        c_mat += np.diag(drag)
    k_mat[-1, -1] += bit_k
    if n > 1 and inertia[-1] == 0.0:
        return reduced_eigenvalues(inertia, k_mat, c_mat)
    a = np.zeros((2 * n, 2 * n))
    a[:n, n:] = np.eye(n)
    a[n:, :n] = -k_mat / inertia[:, None]
    a[n:, n:] = -c_mat / inertia[:, None]
    return np.linalg.eigvals(a)


def _rk4_amplification(z):
    return np.abs(1 + z + z ** 2 / 2 + z ** 3 / 6 + z ** 4 / 24)


def rk4_radius(direction: np.ndarray) -> np.ndarray:
    """Distance from 0 to the RK4 stability boundary along unit complex ``direction``s."""
    r = np.linspace(0.0, 3.0, 301)[1:]  # a scan for the first exit, refined by bisection
    inside = _rk4_amplification(r[:, None] * direction[None, :]) <= 1.0 + 1e-12
    first_out = np.where(inside.all(axis=0), r.size, np.argmin(inside, axis=0))
    lo = np.where(first_out > 0, r[np.maximum(first_out - 1, 0)], 0.0)
    hi = r[np.minimum(first_out, r.size - 1)]
    for _ in range(40):  # bisect the last bracket
        mid = 0.5 * (lo + hi)
        ok = _rk4_amplification(mid * direction) <= 1.0 + 1e-12
        lo = np.where(ok, mid, lo)
        hi = np.where(ok, hi, mid)
    return lo


@functools.lru_cache(maxsize=1)
def _boundary_table(count: int = 2049):
    """RK4 boundary radius tabulated over the left half plane's angles [pi/2, pi], once per
    process (the boundary is symmetric about the real axis)."""
    angles = np.linspace(0.5 * np.pi, np.pi, count)
    radii = np.concatenate([rk4_radius(np.exp(1j * angles[i:i + 64]))
                            for i in range(0, count, 64)])
    return angles, radii


def boundary_radius(direction: np.ndarray) -> np.ndarray:
    """Distance to the RK4 stability boundary along unit ``direction``s with Re <= 0,
    interpolated in the tabulated boundary (relative error below 1e-6, tested)."""
    angles, radii = _boundary_table()
    return np.interp(np.clip(np.abs(np.angle(direction)), angles[0], angles[-1]), angles, radii)


def rk4_step_limit(eigenvalues: np.ndarray) -> float:
    """Largest stable RK4 step [s] for the given eigenvalues (inf if none restricts it)."""
    lam = np.asarray(eigenvalues, dtype=complex)
    scale = np.abs(lam)
    # an undamped mode's eigenvalue comes out of eig with a real part of round-off size and
    # either sign: put it on the imaginary axis instead of skipping it as "unstable"
    on_axis = np.abs(lam.real) <= 1e-9 * scale
    lam = np.where(on_axis, 1j * lam.imag, lam)
    keep = (lam.real <= 0.0) & (scale > 1e-9 * max(scale.max(initial=0.0), 1e-300))
    if not keep.any():
        return float("inf")
    lam = lam[keep]
    return float(np.min(boundary_radius(lam / np.abs(lam)) / np.abs(lam)))


def _channel_limit(inertia, stiffness, damping, top_k, top_c, bit_k=0.0, drag=None) -> float:
    return rk4_step_limit(channel_eigenvalues(inertia, stiffness, damping, top_k, top_c, bit_k,
                                              drag))


_CACHE: dict[bytes, float] = {}
_CACHE_SIZE = 256
_CACHE_LOCK = threading.Lock()  # the threads scheduler runs points of one process at once


# keys being solved right now, per memo: {(id(cache), key): Event set when the solve ends}
_SOLVING: dict[tuple, threading.Event] = {}


def _key(args: tuple) -> bytes:
    return hashlib.sha1(b"".join(np.asarray(a, dtype=float).tobytes() for a in args)).digest()


def remembered_all(cache: dict, lock, size: int, calls: list, compute) -> list:
    """``[compute(*args) for args in calls]``, each remembered in ``cache`` under the bytes of
    its array arguments (cleared when it holds ``size`` entries). Thread-safe without
    duplicate solves: a key another thread is solving is not solved again but waited for,
    after this thread has solved the other keys it needs (so two threads that need the same
    two keys at once solve one each, in parallel: the threads scheduler's first points). A
    solve that raises, or a value cleared before it was read, is solved by the waiter itself."""
    keys = [_key(args) for args in calls]
    values: list = [None] * len(calls)
    waits = []
    for i, (key, args) in enumerate(zip(keys, calls)):
        with lock:
            values[i] = cache.get(key)
            busy = _SOLVING.get((id(cache), key)) if values[i] is None else None
            mine = values[i] is None and busy is None
            if mine:
                event = _SOLVING[(id(cache), key)] = threading.Event()
        if mine:
            try:
                values[i] = compute(*args)
                with lock:
                    if len(cache) >= size:
                        cache.clear()
                    cache[key] = values[i]
            finally:
                with lock:
                    _SOLVING.pop((id(cache), key), None)
                event.set()
        elif busy is not None:
            waits.append((i, busy))
    for i, busy in waits:
        busy.wait()
        with lock:
            values[i] = cache.get(keys[i])
        if values[i] is None:  # the other solve failed, or the memo was cleared since
            values[i] = remembered_all(cache, lock, size, [calls[i]], compute)[0]
    return values


def remembered(cache: dict, lock, size: int, args: tuple, compute):
    """``compute(*args)`` remembered in ``cache`` (see :func:`remembered_all`)."""
    return remembered_all(cache, lock, size, [args], compute)[0]


def _cached_channel_limit(*args) -> float:
    """:func:`_channel_limit`, remembered per process: the points of a sweep mostly share their
    string, so the eigenvalue problem is solved once per distinct chain, not once per point."""
    return remembered(_CACHE, _CACHE_LOCK, _CACHE_SIZE, args, _channel_limit)


def known_limits() -> dict[bytes, float]:
    """The limits this process has solved, by channel key (to hand to other processes)."""
    with _CACHE_LOCK:
        return dict(_CACHE)


def remember_limits(entries: dict[bytes, float]) -> None:
    """Adopt limits solved elsewhere (see :func:`known_limits`)."""
    with _CACHE_LOCK:
        _CACHE.update(entries)


def stability_limit(p, chain) -> float:
    """RK4 step limit [s] of the run's linearised simulated channels (chain, bit, top); each
    channel's limit remembered per process (:func:`remembered_all`: threads that need them at
    once solve different channels in parallel, none twice)."""
    calls = []
    if p.axial_motion == "simulated":
        k_cut = (p.intrinsic_specific_energy * p.bit_radius * p.cutter_inclination
                 * p.blade_count) if p.bit_rock_law == "detournay" else 0.0
        calls.append((chain.mass, chain.axial_stiffness, chain.axial_damping,
                      p.top_axial_stiffness, p.top_axial_damping, k_cut, chain.axial_drag))
    if p.torsional_motion == "simulated":
        calls.append((chain.inertia, chain.torsional_stiffness, chain.torsional_damping,
                      p.top_torsional_stiffness, p.top_torsional_damping, 0.0,
                      chain.torsional_drag))
    return min([float("inf")] + remembered_all(_CACHE, _CACHE_LOCK, _CACHE_SIZE, calls,
                                               _channel_limit))
