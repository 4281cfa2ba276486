"""The shape of a curve in words: how the paper states its parameter-study results.

The paper reports its studies as trends ("Sa rises with Fa", "S1 first falls, then rises",
"N-shaped"). :func:`shape_of` turns a sampled curve into one of those words, so that a claim
and a result can be compared without reading plots. A leg of the shape is a change larger than
``tolerance`` measured from the last extremum, not step by step: a drift made of small steps
is a trend once its total exceeds the tolerance, and a wiggle smaller than the tolerance never
is.
"""
from __future__ import annotations

import numpy as np

#: leg signs -> the word the paper uses
SHAPES = {
    (): "flat",
    (1,): "rises",
    (-1,): "falls",
    (-1, 1): "falls then rises",
    (1, -1): "rises then falls",
    (1, -1, 1): "N-shaped",
    (-1, 1, -1): "inverted N",
}


def _zigzag(y: np.ndarray, tolerance: float) -> tuple[list[int], list[int]]:
    """Leg signs and the indices of the extrema between legs (a zigzag filter): a new leg
    starts when the curve has moved more than ``tolerance`` from the running extremum."""
    signs: list[int] = []
    turns: list[int] = []
    lo = hi = 0  # running extrema (indices) since the last turn
    for k in range(1, y.size):
        if y[k] < y[lo]:
            lo = k
        if y[k] > y[hi]:
            hi = k
        if not signs:
            if y[k] - y[lo] > tolerance:
                signs.append(1)
                hi = k
            elif y[hi] - y[k] > tolerance:
                signs.append(-1)
                lo = k
        elif signs[-1] == 1 and y[hi] - y[k] > tolerance:
            signs.append(-1)
            turns.append(hi)
            lo = k
        elif signs[-1] == -1 and y[k] - y[lo] > tolerance:
            signs.append(1)
            turns.append(lo)
            hi = k
    return signs, turns


def _curve(values) -> np.ndarray:
    y = np.asarray(values, dtype=float)
    if y.ndim != 1 or y.size < 2:
        raise ValueError(f"a trend needs a 1-d curve of >= 2 points, got shape {y.shape}")
    return y


def legs(values, tolerance: float) -> tuple[int, ...]:
    """Signs of the successive monotone legs of ``values``; ``(0,)`` if a value is not
    finite (a failed or missing point)."""
    y = _curve(values)
    if not np.all(np.isfinite(y)):
        return (0,)
    return tuple(_zigzag(y, tolerance)[0])


def shape_of(values, tolerance: float) -> str:
    """``"rises"``, ``"falls"``, ``"falls then rises"``, ``"rises then falls"``,
    ``"N-shaped"``, ``"inverted N"``, ``"flat"``; ``"irregular"`` for more legs, and
    ``"undefined"`` if a value is not finite."""
    signs = legs(values, tolerance)
    if signs == (0,):
        return "undefined"
    return SHAPES.get(signs, "irregular")


def turning_indices(values, tolerance: float) -> list[int]:
    """Indices of the extrema between the legs (the minimum of "falls then rises", the
    maximum and then the minimum of "N-shaped"); empty for a monotone, flat or undefined
    curve."""
    y = _curve(values)
    if not np.all(np.isfinite(y)):
        return []
    return _zigzag(y, tolerance)[1]


def turning_index(values, tolerance: float) -> int | None:
    """Index of the first extremum between legs; None for a monotone, flat or undefined
    curve."""
    turns = turning_indices(values, tolerance)
    return turns[0] if turns else None
