"""The rightmost characteristic roots of the linearised delayed loop, and their count.

Three steps (docs/model.md, "Linear stability of steady drilling", defends them):

1. **Guesses**, fast path first: the chain's poles moved by the loop to first order and the
   minima of ``|D|`` along the counted lines, refined by Newton on the modal expansion of ``D``
   (deflated by the roots already found on later passes). If the count (step 3) finds zeros
   these roots do not account for, the collocation: the eigenvalues of a Chebyshev
   collocation of the delay system's generator. The delay acts only on the scalar depth of
   cut, so the history kept is that of the one combination ``z = x_b - (V0/Omega0) phi_b`` on
   ``N + 1`` Chebyshev points of ``[-tau0, 0]``: a matrix of size ``(4 n + N)`` (both channels
   simulated), not ``4 n (N + 1)``; refined (``N`` doubled) while the count disagrees.
2. **Polish**: Newton on the exact characteristic function ``D(s)`` of
   :mod:`cpd_sweep.model.linear` (receptances by tridiagonal elimination), to round-off.
3. **Count**: the zeros of ``D`` right of ``Re s = 0`` and of a line just left of the listed
   roots, by the argument principle with a proven step (:mod:`cpd_sweep.model.root_count`);
   the collocation path counts twice, the second time on a sampling twice as fine.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
from threadpoolctl import ThreadpoolController

from cpd_sweep.model.linear import LinearModel
from cpd_sweep.model.root_count import count_zeros, line_count, modal_d

N_CHEB_START = 32
N_CHEB_MAX = 512
EXTRA_GUESSES = 6
FAST_GUESSES = 40  # moved chain poles tried by the fast path, rightmost first
FAST_PASSES = 3
POLISH = 8  # Newton steps on the exact D after the modal Newton


@dataclass(frozen=True)
class Roots:
    """Roots ``s`` [1/s] with ``Im s >= 0`` (one per conjugate pair), rightmost first, and the
    checks behind them: ``unstable`` zeros of ``D`` in ``Re s > unstable_line`` (conjugates
    counted, so an unstable oscillatory mode counts 2), ``n_cheb`` collocation points used
    (0: the fast guesses sufficed), ``checked_line``: the listed roots are all the zeros right of it (argument principle)."""

    roots: np.ndarray
    unstable: int
    unstable_line: float
    n_cheb: int
    checked_line: float
    checked_count: int


def cheb(n: int):
    """Chebyshev points ``x_j = cos(j pi / n)`` and the differentiation matrix (Trefethen,
    *Spectral Methods in MATLAB*, 2000, program cheb)."""
    x = np.cos(np.pi * np.arange(n + 1) / n)
    c = np.ones(n + 1)
    c[0] = c[-1] = 2.0
    c *= (-1.0) ** np.arange(n + 1)
    dx = x[:, None] - x[None, :]
    d = np.outer(c, 1.0 / c) / (dx + np.eye(n + 1))
    return x, d - np.diag(d.sum(axis=1))


def generator_matrix(model: LinearModel, n_cheb: int) -> np.ndarray:
    """Real matrix whose eigenvalues approximate the characteristic roots: the chain state
    ``y`` (``(x, x')`` of each channel) and the history ``w_j = z(t + theta_j)``, ``j = 1..N``,
    ``theta_j = tau0 (x_j - 1) / 2`` (``w_0 = z(t) = c^T y``); ``y' = A0 y + b (c^T y - w_N)``."""
    blocks = [ch.first_order() for ch in model.channels]
    ny = sum(b.shape[0] for b in blocks)
    b_vec, c_vec = np.zeros(ny), np.zeros(ny)
    a0 = np.zeros((ny, ny))
    off = 0
    for ch, blk in zip(model.channels, blocks):
        n = ch.n_nodes
        a0[off:off + 2 * n, off:off + 2 * n] = blk
        b_vec[off + 2 * n - 1] = -ch.gain / ch.inertia[-1]
        c_vec[off + n - 1] = ch.weight
        off += 2 * n
    if not model.law:
        return a0
    _, d = cheb(n_cheb)
    d = d * (2.0 / model.tau0)
    g = np.zeros((ny + n_cheb, ny + n_cheb))
    g[:ny, :ny] = a0 + np.outer(b_vec, c_vec)
    g[:ny, -1] = -b_vec
    g[ny:, :ny] = np.outer(d[1:, 0], c_vec)
    g[ny:, ny:] = d[1:, 1:]
    return g


def newton(model: LinearModel, s0, iterations: int = 60):
    """Newton on ``D(s) = 0`` from each of ``s0`` at once; NaN where it did not converge."""
    s = np.array(s0, dtype=complex)
    done = np.zeros(s.shape, dtype=bool)
    for _ in range(iterations):
        val, der = model.characteristic(s)
        with np.errstate(all="ignore"):
            step = np.where(done, 0.0, val / der)
        s = s - step
        done |= np.abs(step) <= 1e-12 * np.maximum(np.abs(s), 1.0)
        done &= np.isfinite(s)
        if done.all():
            break
    return np.where(done, s, np.nan + 0j)


def _unique_upper(s, tol: float = 1e-8) -> np.ndarray:
    """The distinct values of ``s`` with ``Im >= 0`` (real roots made real), rightmost first."""
    s = s[np.isfinite(s)]
    s = np.where(np.abs(s.imag) <= tol * np.maximum(np.abs(s), 1.0), s.real + 0j, s)
    s = s[s.imag >= 0.0]
    out = []
    for v in s[np.argsort(-s.real, kind="stable")]:
        if all(abs(v - u) > tol * max(abs(v), 1.0) for u in out):
            out.append(v)
    return np.array(out, dtype=complex)


def zeros_right_of(roots: np.ndarray, line: float) -> int:
    """Zeros of ``D`` with ``Re s > line`` that ``roots`` (Im >= 0) stand for, conjugates
    counted."""
    right = roots[roots.real > line]
    return int(np.sum(np.where(right.imag > 0.0, 2, 1)))


def clear_line(lo: float, hi: float, points: np.ndarray) -> float:
    """A vertical line in ``(lo, hi)`` as far as possible from the real parts of ``points``."""
    inner = np.sort(points.real[(points.real > lo) & (points.real < hi)])
    edges = np.concatenate([[lo], inner, [hi]])
    k = int(np.argmax(np.diff(edges)))
    return 0.5 * (edges[k] + edges[k + 1])


def rightmost_roots(model: LinearModel, count: int = 6, n_cheb: int | None = None) -> Roots:
    """The ``count`` rightmost characteristic roots (``Im >= 0``) and the count of roots in
    ``Re s > 0``, each checked by the argument principle (module docstring). Without
    ``n_cheb``, the fast guesses first and the collocation (from ``N_CHEB_START``) only if
    they fail the count; with it, the collocation alone, from ``n_cheb`` (doubled until the
    counts agree). BLAS runs on one thread: these problems are too small to gain from more,
    and lose much on a shared machine."""
    with _blas().limit(limits=1, user_api="blas"):
        poles, residues = model.poles()
        if not model.law:  # no loop: the chain's own eigenvalues
            roots = _unique_upper(poles)
            line = clear_line(0.0, 1e-9 * max(1.0, float(np.max(np.abs(poles)))), poles)
            return Roots(roots[:count], zeros_right_of(roots, line), line, 0, -np.inf,
                         len(roots))
        try:
            found = _fast(model, count, poles, residues) if n_cheb is None else None
        except RuntimeError:  # a zero on a line counted before the roots were known
            found = None
        return found or _collocation(model, count, n_cheb or N_CHEB_START, poles, residues)


@functools.lru_cache(maxsize=1)
def _blas() -> ThreadpoolController:
    """The process's thread pools, found once (``threadpool_limits`` looks for them on every
    call: 2 ms, a tenth of a point's roots)."""
    return ThreadpoolController()


def _collocation(model, count, n_cheb, poles, residues):
    """Roots from the collocation's guesses, ``n_cheb`` doubled until both lines' counts
    (each on two samplings) agree with them."""
    while True:
        lam = np.linalg.eigvals(generator_matrix(model, n_cheb))
        lam = lam[(lam.imag >= 0.0) & (np.abs(lam) * model.tau0 <= n_cheb)]
        lam = lam[np.argsort(-lam.real)]
        roots = _unique_upper(newton(model, np.concatenate(
            [lam[lam.real > 0.0], lam[:count + EXTRA_GUESSES]])))
        lines = _lines(roots, count, poles)
        counts = [{count_zeros(model, line, poles, residues, roots, refine) for refine in (1, 2)}
                  for line in lines]
        if all(c == {zeros_right_of(roots, line)} for c, line in zip(counts, lines)):
            return Roots(roots[:count], counts[0].pop(), lines[0], n_cheb, lines[1],
                         counts[1].pop())
        if n_cheb >= N_CHEB_MAX:
            raise RuntimeError(f"characteristic roots: the argument principle counts zeros the "
                               f"collocation (up to N = {n_cheb}) does not find")
        n_cheb *= 2


def _fast(model, count, poles, residues):
    """Roots from guesses without an eigenproblem: the chain poles moved by the loop to first
    order, and the minima of ``|D|`` along the counted lines; modal Newton, deflated by the
    roots already found on later passes, then Newton on the exact ``D``. ``Roots``, or None
    when after ``FAST_PASSES`` the roots still do not account for every zero counted."""
    tau = model.tau0
    guesses = _moved_poles(tau, poles, residues)
    found, edges, probe = np.zeros(0, dtype=complex), {}, [0.0]
    for _ in range(FAST_PASSES):
        for line in probe:
            if line not in edges:
                edges[line] = line_count(model, line, poles, residues)
        start = np.concatenate([guesses] + [_minima(*edges[line][1:]) for line in probe])
        new = _modal_newton(tau, poles, residues, start, found)
        found = _unique_upper(np.concatenate([found, newton(model, new, POLISH)]))
        lines = _lines(found, count, poles)
        for line in lines:
            if line not in edges:
                edges[line] = line_count(model, line, poles, residues)
        probe = [line for line in lines if edges[line][0] != zeros_right_of(found, line)]
        if not probe:
            return Roots(found[:count], edges[lines[0]][0], lines[0], 0, lines[1],
                         edges[lines[1]][0])
    return None


def _moved_poles(tau, poles, residues):
    """Each upper chain pole moved to first order in its own residue:
    ``lam_k - E h_k / (1 + E H_k)`` at ``lam_k`` (``H_k``: the other poles' sum), the
    ``FAST_GUESSES`` rightmost."""
    upper = np.flatnonzero(poles.imag >= 0.0)
    lam = poles[upper]
    diff = lam[:, None] - poles[None, :]
    diff[np.arange(lam.size), upper] = np.inf
    e = 1.0 - np.exp(-lam * tau)
    moved = lam - e * residues[upper] / (1.0 + e * ((1.0 / diff) @ residues))
    return moved[np.argsort(-moved.real)][:FAST_GUESSES]


def _minima(s, val):
    """The samples where ``|D|`` has a local minimum along a line, and its real-axis end."""
    mag = np.abs(val)
    k = np.flatnonzero((mag[1:-1] < mag[:-2]) & (mag[1:-1] < mag[2:])) + 1
    return np.concatenate([s[:1], s[k]])


def _modal_newton(tau, poles, residues, s0, known, iterations: int = 30):
    """Newton on the modal ``D`` from each of ``s0``, deflated by ``known`` roots (and their
    conjugates); the converged values only."""
    s = np.asarray(s0, dtype=complex)
    known = np.concatenate([known, np.conj(known)])
    done = np.zeros(s.shape, dtype=bool)
    for _ in range(iterations):
        act = np.flatnonzero(~done)
        with np.errstate(all="ignore"):
            val, der = modal_d(s[act], tau, poles, residues, derivative=True)
            step = val / der
            if known.size:
                step = 1.0 / (1.0 / step - np.sum(1.0 / (s[act, None] - known[None, :]), axis=1))
        s[act] -= step
        done[act] = np.abs(step) <= 1e-9 * np.maximum(np.abs(s[act]), 1.0)
        lost = ~np.isfinite(s) | (s.real < -1e3 / tau)  # diverging: dropped
        s, done = s[~lost], done[~lost]
        if done.all():
            break
    return s[done]


def _lines(roots, count, poles):
    """The two lines counted: ``Re s = 0`` (moved just right of a root or pole on it) and one
    between the ``count``-th and the next root found."""
    everything = np.concatenate([roots, np.conj(roots), poles])
    scale = 1e-9 * max(1.0, float(np.max(np.abs(everything))))
    u_line = clear_line(0.0, scale, everything) if np.any(
        np.abs(everything.real) <= scale) else 0.0
    if len(roots) > count:
        c_line = clear_line(roots[count].real, roots[count - 1].real, everything)
    else:
        c_line = roots[-1].real - max(1.0, 0.1 * abs(roots[-1])) if len(roots) else -1.0
    return u_line, c_line
