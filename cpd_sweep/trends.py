"""The shape of a curve in words: how the paper states its parameter-study results.

The paper reports its studies as trends ("Sa rises with Fa", "S1 first falls, then rises",
"N-shaped"). :func:`shape_of` turns a sampled curve into one of those words, so that a claim
and a result can be compared without reading plots: steps smaller than ``tolerance`` count as
flat, and a run of equal-signed steps is one leg of the shape.
"""
from __future__ import annotations

import numpy as np

#: leg signs (after merging) -> the word the paper uses
SHAPES = {
    (): "flat",
    (1,): "rises",
    (-1,): "falls",
    (-1, 1): "falls then rises",
    (1, -1): "rises then falls",
    (1, -1, 1): "N-shaped",
    (-1, 1, -1): "inverted N",
}


def legs(values, tolerance: float) -> tuple[int, ...]:
    """Signs of the successive monotone legs of ``values`` (steps within ``tolerance`` are
    flat and dropped; adjacent equal signs merge)."""
    y = np.asarray(values, dtype=float)
    if y.ndim != 1 or y.size < 2:
        raise ValueError(f"a trend needs a 1-d curve of >= 2 points, got shape {y.shape}")
    if not np.all(np.isfinite(y)):
        return (0,)  # marks "undefined": a failed or missing point
    out: list[int] = []
    for step in np.diff(y):
        sign = 0 if abs(step) <= tolerance else int(np.sign(step))
        if sign and (not out or out[-1] != sign):
            out.append(sign)
    return tuple(out)


def shape_of(values, tolerance: float) -> str:
    """``"rises"``, ``"falls"``, ``"falls then rises"``, ``"rises then falls"``,
    ``"N-shaped"``, ``"inverted N"``, ``"flat"``; ``"irregular"`` for more legs, and
    ``"undefined"`` if a value is not finite."""
    signs = legs(values, tolerance)
    if signs == (0,):
        return "undefined"
    return SHAPES.get(signs, "irregular")


def turning_index(values, tolerance: float) -> int | None:
    """Index of the first extremum: where the first leg ends (the minimum of "falls then
    rises", the first maximum of "N-shaped"); None for a monotone, flat or undefined curve."""
    y = np.asarray(values, dtype=float)
    if legs(y, tolerance) in ((), (0,)) or len(legs(y, tolerance)) < 2:
        return None
    steps = np.diff(y)
    significant = [(k, int(np.sign(d))) for k, d in enumerate(steps) if abs(d) > tolerance]
    first = significant[0][1]
    end = next(k for k, sign in significant if sign == -first)  # first step of the 2nd leg
    head = y[:end + 1]
    return int(np.argmax(head) if first > 0 else np.argmin(head))
