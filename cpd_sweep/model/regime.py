"""The regime a run ends in, from its summaries: steady drilling, torsional oscillation or
stick-slip, and two separate flags, backward rotation and bit bounce (``docs/metrics.md``,
"Regime").

Rules, in this order (thresholds are module constants, written into the variables' attributes):

* ``stick_slip`` (2): the bit sticks, ``stick_fraction > STICK_SLIP_MIN_STICK_FRACTION`` (0:
  any window sample with ``|omega| < stick_threshold``);
* ``torsional_oscillation`` (1): no stick, but ``S1_slow >= TORSIONAL_MIN_S1_SLOW`` (0.1, the
  upper bound of S1 grade 0 in the shipped severity table: the slow bit speed swings by 10 %
  of Omega0 or more);
* ``steady`` (0): neither;
* ``unknown`` (-1): the summaries needed are NaN (failed or pending point, empty window).

``backward_rotation`` is 1 when ``S2 > 0`` and ``bit_bounce`` is 1 when ``bounce_fraction > 0``
(-1 for NaN); they are independent of the regime (a stick-slip cycle may or may not turn
backwards or lift off).
"""
from __future__ import annotations

import numpy as np

from cpd_sweep.model.metrics import MetricVar

REGIMES = ("steady", "torsional_oscillation", "stick_slip")
UNKNOWN = -1
STICK_SLIP_MIN_STICK_FRACTION = 0.0
TORSIONAL_MIN_S1_SLOW = 0.1

REGIME_VARS = (
    MetricVar("regime", "", "regime of the bit motion over the analysis window"),
    MetricVar("backward_rotation", "", "the bit turned backwards in the window (S2 > 0)"),
    MetricVar("bit_bounce", "", "the bit left the bottom in the window (bounce_fraction > 0)"),
)
_RULES = {
    "regime": f"stick_slip if stick_fraction > {STICK_SLIP_MIN_STICK_FRACTION:g}; else "
              f"torsional_oscillation if S1_slow >= {TORSIONAL_MIN_S1_SLOW:g}; else steady; "
              "unknown if the summaries are NaN",
    "backward_rotation": "1 if S2 > 0, 0 if S2 == 0, -1 if S2 is NaN",
    "bit_bounce": "1 if bounce_fraction > 0, 0 if it is 0, -1 if it is NaN",
}
_MEANINGS = {"regime": "unknown " + " ".join(REGIMES),
             "backward_rotation": "unknown no yes", "bit_bounce": "unknown no yes"}


def regime_code(name: str) -> int:
    """The int8 code of a regime name (``"unknown"`` is -1)."""
    if name == "unknown":
        return UNKNOWN
    if name not in REGIMES:
        raise ValueError(f"regime {name!r}: unknown; allowed: unknown, {', '.join(REGIMES)}")
    return REGIMES.index(name)


def _flag(value) -> np.ndarray:
    v = np.asarray(value, dtype=np.float64)
    return np.where(np.isnan(v), UNKNOWN, v > 0.0).astype(np.int8)


def classify(summary) -> dict:
    """``regime``, ``backward_rotation`` and ``bit_bounce`` (int8, scalars or arrays of the
    summaries' shape) from a mapping holding ``stick_fraction``, ``S1_slow``, ``S2`` and
    ``bounce_fraction``."""
    stick = np.asarray(summary["stick_fraction"], dtype=np.float64)
    s1_slow = np.asarray(summary["S1_slow"], dtype=np.float64)
    regime = np.select(
        [stick > STICK_SLIP_MIN_STICK_FRACTION, np.isnan(stick) | np.isnan(s1_slow),
         s1_slow >= TORSIONAL_MIN_S1_SLOW],
        [regime_code("stick_slip"), UNKNOWN, regime_code("torsional_oscillation")],
        regime_code("steady")).astype(np.int8)
    return {"regime": regime, "backward_rotation": _flag(summary["S2"]),
            "bit_bounce": _flag(summary["bounce_fraction"])}


def regime_attrs(name: str) -> dict:
    """CF attributes of one of :data:`REGIME_VARS`: ``flag_values``, ``flag_meanings``, the
    rule and its thresholds."""
    var = next(v for v in REGIME_VARS if v.name == name)
    return {"long_name": var.long_name,
            "flag_values": np.arange(UNKNOWN, len(_MEANINGS[name].split()) - 1, dtype=np.int8),
            "flag_meanings": _MEANINGS[name], "comment": _RULES[name]}


def regime_variables(summary) -> dict:
    """``{name: (int8 values, attributes)}`` of the :data:`REGIME_VARS` for a Dataset."""
    flags = classify(summary)
    return {v.name: (flags[v.name], regime_attrs(v.name)) for v in REGIME_VARS}
