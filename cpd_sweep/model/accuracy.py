"""How accurate a run's summaries are: the summaries a step is judged by, the scale each one's
error is measured against, and the Richardson estimate of the error from runs at dt, dt/2 and
dt/4. Used by ``dt = "auto"`` (:mod:`cpd_sweep.model.autodt`), the sweep's convergence audit and
the table of docs/model.md, "Summary error against dt".

The relative error of a summary ``S`` against a reference ``R`` is ``|S - R| / max(|R|, floor)``:
a fraction or a percentage near zero is judged against its floor (a stick fraction of 0.001
off by 1e-4 is a 1 % error, not 10 %), a speed extreme against the surface speed scale.
"""
from __future__ import annotations

import math

import numpy as np

from cpd_sweep.model.metrics import SUMMARY_NAMES

#: summary -> floor of its error scale, in the summary's own units (docs/metrics.md)
ACCURACY_FLOORS = {
    "Sa": 0.01,                      # g0
    "S1": 0.01,                      # 1
    "S2": 1.0,                       # percent
    "stick_fraction": 0.01,          # 1
    "bounce_fraction": 0.01,         # 1
    "rop": 1e-4,                     # m/s (0.36 m/h)
    "bit_speed_max": 1.0,            # rad/s
    "bit_speed_min": 1.0,            # rad/s
    "bit_axial_velocity_max": 1e-3,  # m/s
    "bit_axial_velocity_min": 1e-3,  # m/s
    "stick_slip_frequency": 0.01,    # Hz (NaN without oscillation: not judged)
}
ACCURACY_SUMMARIES = tuple(ACCURACY_FLOORS)
_FLOOR = np.array(list(ACCURACY_FLOORS.values()))

#: the orders a pilot may observe: RK4's 4 on smooth solutions, 1 where it steps across the
#: switches of the bit-rock law (docs/model.md, "Convergence in stick-slip")
MIN_ORDER, MAX_ORDER = 1.0, 4.0


def judged(summary: np.ndarray, names=ACCURACY_SUMMARIES) -> np.ndarray:
    """The summaries ``names`` (default :data:`ACCURACY_SUMMARIES`) of a full summary vector
    (``SUMMARY_NAMES`` order)."""
    return np.asarray(summary, dtype=float)[[SUMMARY_NAMES.index(n) for n in names]]


def floors(names=ACCURACY_SUMMARIES) -> np.ndarray:
    """The error-scale floors of the judged summaries ``names`` (:data:`ACCURACY_FLOORS`)."""
    return np.array([ACCURACY_FLOORS[n] for n in names])


def _scale(reference: np.ndarray, floor) -> np.ndarray:
    return np.maximum(np.abs(np.nan_to_num(np.asarray(reference, float))), floor)


def _relative(a: np.ndarray, b: np.ndarray, scale: np.ndarray) -> np.ndarray:
    a, b = np.asarray(a, float), np.asarray(b, float)
    with np.errstate(invalid="ignore"):
        err = np.abs(a - b) / scale
    both = np.isnan(a) & np.isnan(b)
    return np.where(both, 0.0, np.where(np.isnan(err), math.inf, err))


def relative_error(values: np.ndarray, reference: np.ndarray, floor=_FLOOR) -> np.ndarray:
    """``|values - reference| / max(|reference|, floor)`` per judged summary (both already
    :func:`judged`; other quantities with their own ``floor``); 0 where both are NaN (no
    oscillation either way), inf where one is."""
    return _relative(values, reference, _scale(reference, floor))


def richardson(coarse: np.ndarray, middle: np.ndarray, fine: np.ndarray, floor=_FLOOR):
    """Observed order and estimated relative error of the ``fine`` run, per judged summary,
    from runs at dt, dt/2 and dt/4 (all :func:`judged`).

    The order is ``log2(|coarse - middle| / |middle - fine|)``, clipped to [1, 4]. Where the
    differences do not shrink (a non-smooth or chaotic summary) the order is 1, the lowest RK4
    shows across a switch, and the estimate is the larger of the two differences: no
    extrapolation is trusted where no convergence is seen. Returns ``(order, error)``; the
    error is relative (:func:`relative_error` scale of ``fine``) and is that of ``fine``,
    ``|middle - fine| / (2**order - 1)``. ``floor``: as in :func:`relative_error`."""
    scale = _scale(fine, floor)
    d1, d2 = _relative(coarse, middle, scale), _relative(middle, fine, scale)
    with np.errstate(divide="ignore", invalid="ignore"):
        order = np.log2(d1 / d2)
    converging = np.isfinite(order) & (d2 < d1)
    order = np.where(converging, np.clip(order, MIN_ORDER, MAX_ORDER), MIN_ORDER)
    error = np.where(converging, d2 / (2.0 ** order - 1.0), np.maximum(d1, d2))
    error = np.where((d1 == 0) & (d2 == 0), 0.0, error)
    return order, error


def step_for(dt_fine: float, order: np.ndarray, error: np.ndarray, tolerance: float) -> float:
    """Largest step [s] whose error ``error * (dt / dt_fine) ** order`` is within
    ``tolerance`` for every judged summary (inf if no summary has any error)."""
    with np.errstate(divide="ignore"):
        steps = dt_fine * (tolerance / error) ** (1.0 / order)
    return float(np.min(steps))

