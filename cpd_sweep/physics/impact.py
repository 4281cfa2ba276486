"""Impact loads of the CPD tool at the bit: ``F(t) = F_amp w(2 pi f t + phase)``.

Waveforms ``w`` (named option ``impact_waveform``, mapped to ints in ``layout.WAVEFORM_CODES``):

- ``sine`` (0): ``sin(x)``, zero mean: the paper's "sinusoidal amplitude profile" (Fig. 6);
- ``rectified_sine`` (1): ``|sin(x)|``, a train of half-sine blows at twice the frequency with
  mean ``2/pi``;
- ``half_sine`` (2): ``max(sin(x), 0)``, one half-sine blow per period with a rest between blows,
  mean ``1/pi``: the usual idealisation of a hammer striking an anvil.
"""
import math

from cpd_sweep.numerics.jit import njit


@njit
def waveform(kind, x):
    """Unit impact waveform ``w(x)`` of the given kind (see module docstring)."""
    s = math.sin(x)
    if kind == 0:
        return s
    if kind == 1:
        return abs(s)
    return s if s > 0.0 else 0.0
