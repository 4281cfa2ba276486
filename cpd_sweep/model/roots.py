"""The rightmost characteristic roots of the linearised delayed loop, and their count.

Three steps (docs/model.md, "Linear stability of steady drilling", defends them):

1. **Guesses**: the eigenvalues of a Chebyshev collocation of the delay system's generator. The
   delay acts only on the scalar depth of cut, so the history kept is that of the one
   combination ``z = x_b - (V0/Omega0) phi_b`` on ``N + 1`` Chebyshev points of ``[-tau0, 0]``:
   a matrix of size ``(4 n + N)`` (both channels simulated), not ``4 n (N + 1)``.
2. **Polish**: Newton on the exact characteristic function ``D(s)`` of
   :mod:`cpd_sweep.model.linear` (receptances by tridiagonal elimination), to round-off.
3. **Count**: the zeros of ``D`` right of a vertical line ``Re s = sigma`` by the argument
   principle. ``D = 1 + E H`` with ``|E| <= 1 + exp(-sigma tau0)`` and, from the modal
   expansion with ``sum_k h_k = 0``, ``|H(s)| <= sum_k |h_k lam_k| / (|s| |s - lam_k|)``, so outside
   a box where ``|s| dist(s, lam) >= 2 |E|max sum |h_k lam_k|`` the value stays in the disc
   ``|D - 1| <= 1/2``: no zero there, and the winding along the box's top, bottom and right
   edges is read from their ends.
   Only the left edge is sampled (its upper half: ``D(conj s) = conj D(s)``). The count is
   ``winding + poles`` (the chain eigenvalues inside), repeated on a sampling twice as fine.
   If the polished roots do not account for every counted zero, the collocation is refined.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from threadpoolctl import threadpool_limits

from cpd_sweep.model.linear import LinearModel

N_CHEB_START = 32
N_CHEB_MAX = 512
EXTRA_GUESSES = 6


@dataclass(frozen=True)
class Roots:
    """Roots ``s`` [1/s] with ``Im s >= 0`` (one per conjugate pair), rightmost first, and the
    checks behind them: ``unstable`` zeros of ``D`` in ``Re s > unstable_line`` (conjugates
    counted, so an unstable oscillatory mode counts 2), ``n_cheb`` collocation points used,
    ``checked_line``: the listed roots are all the zeros right of it (argument principle)."""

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


def count_zeros(model: LinearModel, line: float, poles, residues, known=(), refine: int = 1):
    """Zeros of ``D`` with ``Re s > line`` by the argument principle (module docstring).
    ``known`` points (roots found) cluster the samples; ``refine`` divides every spacing."""
    tau = model.tau0
    # G(s) ~ 1/(m_b s^2) (a force moves a position: sum_k h_k = 0), so
    # H(s) = sum_k h_k lam_k / (s (s - lam_k)) and |E H| <= e_max B / (|s| dist) <= 1/2 where
    # |s| dist >= 2 e_max B, B = sum |h_k lam_k|
    e_max = 1.0 + np.exp(-line * tau)
    b2 = 2.0 * e_max * float(np.sum(np.abs(residues * poles)))
    m_im = float(np.max(np.abs(poles.imag), initial=0.0))
    m_re = float(np.max(poles.real, initial=0.0))
    top = 0.5 * m_im + np.sqrt(0.25 * m_im ** 2 + b2) + 1.0 / tau
    right = max(0.5 * m_re + np.sqrt(0.25 * m_re ** 2 + b2), line) + 1.0 / tau
    singular = np.concatenate([poles, np.asarray(known, dtype=complex)])
    w = _edge_samples(line, top, tau, singular, refine)
    s = line + 1j * w
    h = np.sum(residues[None, :] / (s[:, None] - poles[None, :]), axis=1)
    val = 1.0 + (1.0 - np.exp(-s * tau)) * h
    phase = _refined_phase(model, line, w, val, residues, poles)
    corner = 1.0 + (1.0 - np.exp(-(right + 1j * top) * tau)) * np.sum(
        residues / (right + 1j * top - poles))
    if abs(corner - 1.0) > 0.5 or abs(val[-1] - 1.0) > 0.5:
        raise RuntimeError("root count: the contour's far edges are not clear of zeros")
    # counter-clockwise: 2 x (left edge from top down to the real axis + the top's corner)
    winding = 2.0 * (phase[0] - phase[-1] + np.angle(val[-1])) / (2.0 * np.pi)
    count = int(round(winding))
    if abs(winding - count) > 1e-6:
        raise RuntimeError(f"root count: winding number {winding!r} is not an integer")
    return count + int(np.sum(poles.real > line))


def _edge_samples(line, top, tau, singular, refine):
    """Ordinates in ``[0, top]`` for the left edge: a base spacing of 1/16 of the delay's
    period ``2 pi / tau0`` (or 1/100 of the height), clustered geometrically (ratio 1.25)
    about each pole or known root lying close to the line."""
    base = min(2.0 * np.pi / tau / 16.0, top / 100.0) / refine
    grid = [np.linspace(0.0, top, int(np.ceil(top / base)) + 1)]
    dist = np.abs(singular.real - line)
    near = (dist < 4.0 * base) & (np.abs(singular.imag) <= top)
    ratio = 1.25 ** (1.0 / refine)
    for p, dp in zip(singular[near], dist[near]):
        steps = dp * 0.25 / refine * ratio ** np.arange(int(np.log(8 * base / dp) / np.log(ratio)) + 2)
        offsets = np.concatenate([[0.0], np.cumsum(steps)])
        grid.append(abs(p.imag) + np.concatenate([-offsets, offsets]))
    w = np.unique(np.concatenate(grid))
    return w[(w >= 0.0) & (w <= top)]


def _refined_phase(model, line, w, val, residues, poles, max_rounds: int = 40):
    """Continuous phase of ``D`` along the samples, bisecting every interval whose phase step
    exceeds pi / 8 (an interval that keeps failing means a zero on the line: error)."""
    for _ in range(max_rounds):
        step = np.angle(val[1:] / val[:-1])
        bad = np.abs(step) > np.pi / 8
        if not bad.any():
            return np.concatenate([[np.angle(val[0])], np.angle(val[0]) + np.cumsum(step)])
        mid = 0.5 * (w[:-1][bad] + w[1:][bad])
        s = line + 1j * mid
        new = 1.0 + (1.0 - np.exp(-s * model.tau0)) * np.sum(
            residues[None, :] / (s[:, None] - poles[None, :]), axis=1)
        order = np.argsort(np.concatenate([w, mid]), kind="stable")
        w = np.concatenate([w, mid])[order]
        val = np.concatenate([val, new])[order]
    raise RuntimeError(f"root count: D(s) has a zero on or next to the line Re s = {line!r}")


def rightmost_roots(model: LinearModel, count: int = 6, n_cheb: int = N_CHEB_START) -> Roots:
    """The ``count`` rightmost characteristic roots (``Im >= 0``) and the count of roots in
    ``Re s > 0``, each checked by the argument principle (module docstring); ``n_cheb`` is the
    first collocation tried (doubled until the counts agree). BLAS runs on one thread: these
    eigenproblems are too small to gain from more, and lose much on a shared machine."""
    with threadpool_limits(1, user_api="blas"):
        return _rightmost(model, count, n_cheb)


def _rightmost(model, count, n_cheb):
    poles, residues = model.poles()
    if not model.law:  # no loop: the chain's own eigenvalues
        roots = _unique_upper(poles)
        line = clear_line(0.0, 1e-9 * max(1.0, float(np.max(np.abs(poles)))), poles)
        return Roots(roots[:count], zeros_right_of(roots, line), line, 0, -np.inf, len(roots))
    while True:
        roots = _polished(model, n_cheb, count)
        checked = _checks(model, roots, count, poles, residues)
        if checked is not None:
            unstable, u_line, c_line, c_count = checked
            return Roots(roots[:count], unstable, u_line, n_cheb, c_line, c_count)
        if n_cheb >= N_CHEB_MAX:
            raise RuntimeError(f"characteristic roots: the argument principle counts zeros the "
                               f"collocation (up to N = {n_cheb}) does not find")
        n_cheb *= 2


def _polished(model, n_cheb, count):
    lam = np.linalg.eigvals(generator_matrix(model, n_cheb))
    lam = lam[(lam.imag >= 0.0) & (np.abs(lam) * model.tau0 <= n_cheb)]
    lam = lam[np.argsort(-lam.real)]
    guesses = np.concatenate([lam[lam.real > 0.0], lam[:count + EXTRA_GUESSES]])
    return _unique_upper(newton(model, guesses))


def _checks(model, roots, count, poles, residues):
    """``(unstable count, its line, checked line, zeros right of it)`` when the argument
    principle agrees with ``roots`` on both lines, else None."""
    everything = np.concatenate([roots, np.conj(roots), poles])
    scale = 1e-9 * max(1.0, float(np.max(np.abs(everything))))
    u_line = clear_line(0.0, scale, everything) if np.any(
        np.abs(everything.real) <= scale) else 0.0
    if len(roots) > count:
        c_line = clear_line(roots[count].real, roots[count - 1].real, everything)
    else:
        c_line = roots[-1].real - max(1.0, 0.1 * abs(roots[-1])) if len(roots) else -1.0
    out = []
    for line in (u_line, c_line):
        counts = {count_zeros(model, line, poles, residues, roots, refine)
                  for refine in (1, 2)}
        if counts != {zeros_right_of(roots, line)}:
            return None
        out.append(counts.pop())
    return out[0], u_line, c_line, out[1]
