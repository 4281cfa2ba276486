"""Impact loads of the CPD tool at the bit: ``F(t) = F_amp w(2 pi f t + phase)``.

Waveforms ``w`` (named option ``impact_waveform``, mapped to ints in ``layout.WAVEFORM_CODES``):

- ``sine`` (0): ``sin(x)``, zero mean: the paper's "sinusoidal amplitude profile" (Fig. 6);
- ``rectified_sine`` (1): ``|sin(x)|``, a train of half-sine blows at twice the frequency with
  mean ``2/pi``;
- ``half_sine`` (2): ``max(sin(x), 0)``, one half-sine blow per period with a rest between blows,
  mean ``1/pi``: the usual idealisation of a hammer striking an anvil.

Schedule: the amplitudes are multiplied by an envelope ``e(t)`` (:func:`impact_envelope`) that
rises from 0 to 1 over ``[start, start + ramp]`` and falls back to 0 over ``[stop, stop + ramp]``
along the quintic smoothstep ``g(x) = 10 x^3 - 15 x^4 + 6 x^5`` (C2: the load and its first
two time derivatives have no jump beyond those of the waveform itself). With ``ramp = 0`` the
envelope is a step; with ``start = 0, ramp = 0, stop = inf`` it is exactly 1.0 for every
``t >= 0``, so the load is bit for bit the unscheduled one. Why a ramp: a sine switched on
abruptly gives the bit a net impulse ``F cos(2 pi f start + phase) / (2 pi f)``; the ramp
scales it by ``|G(2 pi f ramp)|``, ``G`` the Fourier transform of ``g'`` (docs/model.md).

Cost: :func:`impact_loads` gives both loads at one time; the integration loop calls it once
per distinct time of an RK4 step (t, t + dt/2, t + dt) and hands the values to every
right-hand-side call at that time. With equal phases the torsional waveform is the axial one
(the same ``sin`` of the same argument), so a step costs 3 ``sin`` instead of 8.
"""
import math

from cpd_sweep.numerics.jit import njit, njit_inline


@njit
def waveform(kind, x):
    """Unit impact waveform ``w(x)`` of the given kind (see module docstring)."""
    s = math.sin(x)
    if kind == 0:
        return s
    if kind == 1:
        return abs(s)
    return s if s > 0.0 else 0.0


@njit
def smoothstep(x):
    """Quintic smoothstep ``g(x) = 10 x^3 - 15 x^4 + 6 x^5`` clamped to [0, 1] outside."""
    if x <= 0.0:
        return 0.0
    if x >= 1.0:
        return 1.0
    return x * x * x * (x * (6.0 * x - 15.0) + 10.0)


@njit
def impact_envelope(t, start, ramp, stop):
    """Envelope ``e(t)`` in [0, 1] of the impact amplitudes (see module docstring): 0 before
    ``start`` [s], up over ``ramp`` [s], 1 until ``stop`` [s], down over ``ramp``, then 0."""
    if t < start:
        return 0.0
    on = smoothstep((t - start) / ramp) if ramp > 0.0 else 1.0
    if t < stop:
        return on
    off = 1.0 - smoothstep((t - stop) / ramp) if ramp > 0.0 else 0.0
    return on * off


@njit
def impact_load(amplitude, kind, omega, phase, envelope, t):
    """The load ``amplitude e w(omega t + phase)`` [N or N m] the right-hand side applies."""
    return amplitude * envelope * waveform(kind, omega * t + phase)


@njit_inline
def impact_loads(p, t):
    """``(F_a, F_t)`` [N, N m] at time ``t`` [s] for the run record ``p``: each is
    :func:`impact_load` of its amplitude and phase, bit for bit, and 0.0 for an imposed
    channel (whose load no equation reads)."""
    env = impact_envelope(t, p.impact_start, p.impact_ramp, p.impact_stop)
    fa, ft = 0.0, 0.0
    w_a = 0.0
    if p.axial_imposed == 0:
        w_a = waveform(p.waveform, p.omega_impact * t + p.phase_a)
        fa = p.Fa * env * w_a
    if p.torsional_imposed == 0:
        if p.axial_imposed == 0 and p.phase_t == p.phase_a:
            w_t = w_a
        else:
            w_t = waveform(p.waveform, p.omega_impact * t + p.phase_t)
        ft = p.Ft * env * w_t
    return fa, ft
