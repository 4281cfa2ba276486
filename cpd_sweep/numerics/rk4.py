"""Classical fourth-order Runge-Kutta over flat arrays (njit, in place).

Two forms, bit for bit the same arithmetic:

- the stage combiners :func:`rk4_stage` (``out = y + h k``) and :func:`rk4_combine` (``y +=
  h / 6 (k1 + 2 (k2 + k3) + k4)``), each a pass over the whole state;
- :func:`rk4_node`, the same work for one state pair ``(x_i, xd_i)`` at the moment its
  derivative ``(xd_i, a_i)`` is known, so that the pass that computes a stage's derivative
  also writes the next stage state and the running sum (``physics.rhs``, the chain pass): a
  step then makes 4 passes over the state instead of 4 + 3 stages + 1 combine.

The modes of :func:`rk4_node`, one per right-hand-side call of a step (``h`` [s] differs). A
derivative ``k = (xd, a)`` has as its displacement row the velocity of the state it was taken
at, which the stage states hold already: of k1 and k2 only the acceleration rows are stored.

=============== ===== ============================================================
mode            call  writes
=============== ===== ============================================================
``RK4_DERIV``   any   ``k = (xd, a)`` (the plain derivative, no step)
``RK4_STAGE``   1, 2  ``k_a``'s acceleration row ``a``; next stage ``y + h k``
                      (``h = dt / 2``)
``RK4_SUM``     3     ``k_a = k1 + 2 (k2 + k)`` into k1's rows (``k_a``), reading k2 from
                      ``k_b``, whose displacement row is the velocity row of the state
                      of call 2 (k1's is the velocity of ``y``); next stage ``y + h k``
                      (``h = dt``)
``RK4_COMBINE`` 4     ``y = y + h (k_a + k)`` (``h = dt / 6``: the accepted step)
=============== ===== ============================================================
"""
from cpd_sweep.numerics.jit import njit, njit_inline

RK4_DERIV, RK4_STAGE, RK4_SUM, RK4_COMBINE = 0, 1, 2, 3


@njit_inline
def rk4_stage(out, y, h, k):
    """``out = y + h k`` (an intermediate stage state)."""
    for i in range(y.size):
        out[i] = y[i] + h * k[i]


@njit_inline
def rk4_combine(y, h, k1, k2, k3, k4):
    """``y += h / 6 (k1 + 2 (k2 + k3) + k4)`` (the accepted step)."""
    c = h / 6.0
    for i in range(y.size):
        y[i] += c * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i])


# plain njit, not numba-inlined: numba's inlining at its 72 call sites doubled the kernel's
# compile time; LLVM inlines it (the mode a constant at every site), and the runtime-free loop
# pays no reference counts for the views it takes
@njit
def rk4_node(mode, h, i, xd_i, a_i, yx, yxd, ax, axd, bx, bxd, nx, nxd):
    """The RK4 work of ``mode`` (module docstring) for node ``i`` of one channel, given its
    derivative ``(xd_i, a_i)`` at the current stage: ``yx, yxd`` are the accepted state's
    blocks, ``ax, axd`` the rows of ``k_a`` (the derivative output for ``RK4_DERIV``),
    ``bx, bxd`` those of ``k_b`` (``bx`` may be ``nxd``: it is read first), ``nx, nxd`` the
    next stage state's. Reads and writes index ``i`` only."""
    if mode == RK4_COMBINE:
        yx[i] = yx[i] + h * (ax[i] + xd_i)
        yxd[i] = yxd[i] + h * (axd[i] + a_i)
        return
    if mode == RK4_SUM:  # k1's displacement row is y's velocity: read it there
        ax[i] = yxd[i] + 2.0 * (bx[i] + xd_i)
        axd[i] = axd[i] + 2.0 * (bxd[i] + a_i)
    else:
        if mode == RK4_DERIV:
            ax[i] = xd_i
        axd[i] = a_i
    if mode != RK4_DERIV:
        nx[i] = yx[i] + h * xd_i
        nxd[i] = yxd[i] + h * a_i
