"""Classical fourth-order Runge-Kutta stage combiners over flat arrays (njit, in place)."""
from cpd_sweep.numerics.jit import njit_inline


@njit_inline
def rk4_stage(out, y, h, k):
    """``out = y + h k`` (an intermediate stage state)."""
    for i in range(y.size):
        out[i] = y[i] + h * k[i]


@njit_inline
def rk4_combine(y, h, k1, k2, k3, k4):
    """``y += h / 6 (k1 + 2 k2 + 2 k3 + k4)`` (the accepted step)."""
    c = h / 6.0
    for i in range(y.size):
        y[i] += c * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i])
