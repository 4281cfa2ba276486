"""The count of the characteristic roots right of a vertical line ``Re s = line``, by the
argument principle, with a step bound that makes it a proof (docs/model.md, "Linear stability
of steady drilling").

``D = 1 + E H`` with ``|E| <= 1 + exp(-line tau0)`` and, from the modal expansion with
``sum_k h_k = 0``, ``|H(s)| <= sum_k |h_k lam_k| / (|s| |s - lam_k|)``, so outside a box where
``|s| dist(s, lam) >= 2 |E|max sum |h_k lam_k|`` the value stays in the disc ``|D - 1| <= 1/2``:
no zero there, and the winding along the box's top, bottom and right edges is read from their
ends. Only the left edge is sampled (its upper half: ``D(conj s) = conj D(s)``), each interval
until a bound of ``|D'|`` on it proves that ``D`` does not wind about 0 between its ends. The
count is ``winding + poles`` (the chain eigenvalues ``lam_k`` right of the line).
"""
from __future__ import annotations

import numpy as np

from cpd_sweep.model.linear import LinearModel

NEAR_POLES = 8  # poles summed exactly on each sub-interval of a panel (the rest: by the panel)
MAX_ROUNDS = 80  # rounds of interval splitting before giving up
MARGIN = 0.8  # the step bound's share of |D| (1 would be the bare proof)


def count_zeros(model: LinearModel, line: float, poles, residues, known=(), refine: int = 1):
    """Zeros of ``D`` with ``Re s > line`` [1/s] by the argument principle (module docstring);
    ``poles``, ``residues``: ``model.poles()`` (the chain eigenvalues [1/s] and the residues of
    ``H`` there); ``known`` roots [1/s] add their ordinates to the samples, ``refine`` (int >= 1)
    divides the base spacing and the step bound's margin."""
    return line_count(model, line, poles, residues, known, refine)[0]


def modal_d(s, tau, poles, residues, derivative=False):
    """``D(s)`` (and ``dD/ds`` [s]) from the modal expansion of ``H``, for an array of ``s``
    [1/s]; ``tau`` the delay [s]."""
    q = 1.0 / (s[:, None] - poles[None, :])
    h, ex = q @ residues, np.exp(-s * tau)
    if not derivative:
        return 1.0 + (1.0 - ex) * h
    return 1.0 + (1.0 - ex) * h, tau * ex * h - (1.0 - ex) * ((q * q) @ residues)


def _line_d(line, w, tau, poles, residues):
    """``D(line + i w)`` for real ordinates ``w`` [1/s], in real arithmetic (the count's
    samples)."""
    y = w[:, None] - poles.imag[None, :]
    x = line - poles.real
    inv = 1.0 / (x * x + y * y)
    re, im = x * inv, -y * inv  # 1 / (s - lam) = (x - i y) / (x^2 + y^2)
    h = (re @ residues.real - im @ residues.imag) + 1j * (re @ residues.imag + im @ residues.real)
    return 1.0 + (1.0 - np.exp(-(line + 1j * w) * tau)) * h


def _box(tau, line, poles, residues):
    """Height and abscissa [1/s] of the box outside which ``|D - 1| <= 1/2`` (module
    docstring)."""
    b2 = 2.0 * (1.0 + np.exp(-line * tau)) * float(np.sum(np.abs(residues * poles)))
    m_im = float(np.max(np.abs(poles.imag), initial=0.0))
    m_re = float(np.max(poles.real, initial=0.0))
    top = 0.5 * m_im + np.sqrt(0.25 * m_im ** 2 + b2) + 1.0 / tau
    return top, max(0.5 * m_re + np.sqrt(0.25 * m_re ** 2 + b2), line) + 1.0 / tau


def line_count(model, line, poles, residues, known=(), refine=1):
    """``(count, s, D(s))``: the count right of ``line`` [1/s] and the left edge's samples ``s``
    [1/s] (upper half, bottom first; arguments as :func:`count_zeros`). Each interval ``[s_a, s_b]`` is split until
    ``L |s_b - s_a| <= margin max(|D(s_a)|, |D(s_b)|)``, ``L`` a bound of ``|D'|`` on it from
    the modal expansion (``|E| <= 1 + exp(-line tau)``, ``|dE/ds| = tau exp(-line tau)``,
    ``|H| <= min(sum |h_k| / d_k, sum |h_k lam_k| / (|s| d_k))`` and likewise ``|H'|``, ``d_k``
    the pole's distance to the interval): ``D`` then stays in a disc that excludes 0, so
    the interval holds no zero and its phase step is the principal one (below pi / 2)."""
    tau = model.tau0
    top, right = _box(tau, line, poles, residues)
    base = min(2.0 * np.pi / tau / 16.0, top / 100.0) / refine
    extra = np.abs(np.imag(np.asarray(known, dtype=complex)))
    w = np.unique(np.concatenate([np.linspace(0.0, top, int(np.ceil(top / base)) + 1),
                                  extra[extra < top]]))
    val = _line_d(line, w, tau, poles, residues)
    weights = np.stack([np.abs(residues), np.abs(residues * poles)], axis=1)
    lost = abs(complex(np.sum(residues)))  # sum h_k = 0 but for round-off
    e_max, de_max, margin = 1.0 + np.exp(-line * tau), tau * np.exp(-line * tau), MARGIN / refine
    # panels: the first intervals; the near poles of each are summed exactly on every
    # sub-interval, the others with their distance to the panel (a lower bound)
    dist = _distance(w[:-1], w[1:], poles, line)
    near = np.argpartition(dist, min(NEAR_POLES, poles.size) - 1, axis=1)[
        :, :min(NEAR_POLES, poles.size)]
    far = np.ones_like(dist, dtype=bool)
    np.put_along_axis(far, near, False, axis=1)
    with np.errstate(divide="ignore"):
        far_s = np.where(far, 1.0 / dist, 0.0) @ weights
        far_t = np.where(far, dist ** -2.0, 0.0) @ weights
    panel = np.arange(w.size - 1)
    todo = np.arange(w.size - 1)
    for _ in range(MAX_ROUNDS):
        p = panel[todo]
        a, b = w[todo], w[todo + 1]
        d = _distance(a, b, poles[near[p]], line)
        r = np.maximum(np.hypot(line, a), 1e-150)
        with np.errstate(divide="ignore", invalid="ignore"):
            s_sum = far_s[p] + np.einsum("ij,ijk->ik", 1.0 / d, weights[near[p]])
            t_sum = far_t[p] + np.einsum("ij,ijk->ik", d ** -2.0, weights[near[p]])
            h_max = np.minimum(s_sum[:, 0], (s_sum[:, 1] + lost) / r)
            dh_max = np.minimum(t_sum[:, 0], t_sum[:, 1] / r + (s_sum[:, 1] + lost) / r ** 2)
        slope = de_max * h_max + e_max * dh_max
        ratio = slope * (b - a) / (margin * np.maximum(np.abs(val[todo]), np.abs(val[todo + 1])))
        bad, need = todo[~(ratio <= 1.0)], ratio[~(ratio <= 1.0)]  # todo is sorted
        if bad.size == 0:
            break
        if np.any(w[bad + 1] - w[bad] <= 1e-13 * top):
            raise RuntimeError(f"root count: D(s) has a zero on or next to the line "
                               f"Re s = {line!r}")
        # split each failing interval into as many pieces as its bound asks (2 to 8)
        pieces = np.clip(np.ceil(need), 2, 8).astype(int)
        at = np.repeat(bad, pieces - 1)
        frac = (_ranges(pieces - 1) + 1.0) / np.repeat(pieces, pieces - 1)
        new = w[at] + frac * (w[at + 1] - w[at])
        w, val = np.insert(w, at + 1, new), np.insert(val, at + 1, _line_d(
            line, new, tau, poles, residues))
        panel = np.insert(panel, at + 1, panel[at])
        start = bad + np.concatenate([[0], np.cumsum(pieces - 1)[:-1]])  # after insertion
        todo = np.repeat(start, pieces) + _ranges(pieces)
    else:
        raise RuntimeError(f"root count: no sampling of Re s = {line!r} met the step bound")
    phase = np.concatenate([[0.0], np.cumsum(np.angle(val[1:] / val[:-1]))]) + np.angle(val[0])
    corner = _line_d(right, np.array([top]), tau, poles, residues)[0]
    if abs(corner - 1.0) > 0.5 or abs(val[-1] - 1.0) > 0.5:
        raise RuntimeError("root count: the contour's far edges are not clear of zeros")
    # counter-clockwise: 2 x (left edge from top down to the real axis + the top's corner)
    winding = 2.0 * (phase[0] - phase[-1] + np.angle(val[-1])) / (2.0 * np.pi)
    count = int(round(winding))
    if abs(winding - count) > 1e-6:
        raise RuntimeError(f"root count: winding number {winding!r} is not an integer")
    return count + int(np.sum(poles.real > line)), line + 1j * w, val


def _ranges(counts):
    """``concatenate([arange(k) for k in counts])``, vectorised."""
    ends = np.cumsum(counts)
    return np.arange(ends[-1]) - np.repeat(ends - counts, counts)


def _distance(a, b, poles, line):
    """Distance of each pole to the segment ``line + i [a, b]`` (``poles`` (K,) or, per
    segment, (m, K))."""
    im = poles.imag if poles.ndim == 2 else poles.imag[None, :]
    re = poles.real if poles.ndim == 2 else poles.real[None, :]
    dy = np.maximum(0.0, np.maximum(a[:, None] - im, im - b[:, None]))
    return np.hypot(re - line, dy)
