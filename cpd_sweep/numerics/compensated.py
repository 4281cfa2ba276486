"""Neumaier (compensated) summation in two slots of a float64 array, for the streaming
accumulators (njit, no allocation): the sum lives in ``acc[i]``, its running compensation in
``acc[i + 1]``; the error of the total stays at a few ulps of the largest partial sum, however
many terms are added (a plain running sum loses ~sqrt(n) ulps)."""
from cpd_sweep.numerics.jit import njit


@njit
def comp_add(acc, i, x):
    """Neumaier compensated add of ``x`` to the sum held in ``acc[i], acc[i + 1]``."""
    s = acc[i]
    t = s + x
    if abs(s) >= abs(x):
        acc[i + 1] += (s - t) + x
    else:
        acc[i + 1] += (x - t) + s
    acc[i] = t


@njit
def comp_total(acc, i):
    """The compensated sum held in ``acc[i], acc[i + 1]``."""
    return acc[i] + acc[i + 1]
