"""Equations of motion of the drill string (paper Eq. 1-5, 11-14): ``dy = f(t, y)`` in place.

Axial (u positive downward), for node i with element forces ``F_i = k_i (u_{i+1} - u_i)
+ c_i (v_{i+1} - v_i)`` (tension positive):

    m_0 a_0 = F_0 - [k0a (u_0 - V0 t) + c0a (v_0 - V0)] + f_B m_0 g        (top, Eq. 1)
    m_i a_i = F_i - F_{i-1} + f_B m_i g                                   (Eq. 2)
    m_b a_b = -F_{n-2} + Fa w(2 pi f t + phase_a) - W_b + f_B m_b g        (bit, Eq. 4)

and the same for torsion with ``k0t (theta_0 - Omega0 t) + c0t (omega_0 - Omega0)`` at the top,
``Ft w(...) - T_b`` at the bit and no weight. Both impact loads carry the schedule's
envelope ``e(t)`` (``physics.impact``). Our copy of the paper has two typos that are fixed
here: its damping matrix C_a reads "c_1a + k_2a" (it is c_1a + c_2a), and its torque vector T_e
uses c_a0 (it is c_0t).

Absolute (mud) drag, an option (``p.drag``): ``- c_i v_i`` on every node i (torsion: ``- c_i
omega_i``), beside the element dampers above.

Static friction, an option (``p.stick``): a Karnopp switch at the bit, see the torsional
branch of :func:`rhs` and ``bit_rock.karnopp_direction``. Set-valued axial contact, an option
(``p.axial_set``): the wear-flat force of a bit at rest axially is the one that holds it
(``bit_rock.set_valued_contact``), computed before the torsional switch, which takes its
friction torque from it.

Massless bit, an option (``p.massless``): the bit node's balances are algebraic; its speeds
come from ``physics.massless.massless_bit`` at every call and are written into the state given
(the chain table has a zero inverse mass and inertia at the bit, so the node's own
accelerations are 0 and ``u_b``, ``theta_b`` integrate those speeds). ``diag[D_BIT_ACC]`` is
then the bit speed's change since the state was last written, per ``dt``: at a step's first
call, over the last step.

Depth of cut (Eq. 13-14): ``d = u_b(t) - u_b(t - tau)`` with ``theta_b(t) - theta_b(t - tau) =
2 pi / N``, read from the angle-indexed history (``numerics.history``) at every call, RK4 stages
included. ``tau`` itself is ``t - T(theta_b - 2 pi / N)``. With ``delay_rule = "deepest_cut"`` the
reference is the deepest of the last ``deepest_cut_passes`` blade paths at the bit's angle.

Cost (benchmarks/README.md, profile): :func:`rhs` takes the impact loads and the blade sector
``2 pi / N`` from its caller, which evaluates the loads once per distinct time of a step
(``physics.impact.impact_loads``) and the sector once per run; ``tau`` (the history's time
row) is interpolated only when asked for (``want_tau``, the recorded steps); each chain
channel is one pass (:func:`chain_stage`) that also does the RK4 work of its stage
(``numerics.rk4.rk4_node``: the next stage state, the running sum, or the accepted step), so
an RK4 step makes 8 passes over the chain instead of 8 + 3 stage loops + 1 combine.
:func:`rhs_at` is the plain call that does all of it itself, bit for bit the same.
"""
import math

from cpd_sweep.numerics.history import history_deepest_cell, history_time
from cpd_sweep.numerics.jit import njit_inline
from cpd_sweep.numerics.rk4 import RK4_DERIV, RK4_STAGE, rk4_node
from cpd_sweep.physics.bit_rock import (bit_rock_loads, contact_factor, karnopp_direction,
                                        set_valued_contact)
from cpd_sweep.physics.impact import impact_loads
from cpd_sweep.physics.layout import (D_BIT_ACC, D_DOC, D_HOOK, D_SURFACE_TORQUE, D_TAU, D_TOB,
                                      D_WOB, ROW_C_AXIAL, ROW_C_TORSION, ROW_DRAG_AXIAL,
                                      ROW_DRAG_TORSION, ROW_INV_INERTIA, ROW_INV_MASS,
                                      ROW_K_AXIAL, ROW_K_TORSION, ROW_WEIGHT, ROW_ZERO)
from cpd_sweep.physics.massless import massless_bit


@njit_inline
def chain_acceleration(x, xd, inv_m, k, c, load, top_load, bit_load, f, out):
    """Accelerations of a spring-damper chain into ``out`` (two passes: element forces, then
    node balances). ``load`` is the distributed load per node [N or N m]; ``top_load`` acts on
    node 0 and ``bit_load`` on the last node; ``f`` is scratch of length >= n - 1."""
    n = x.size
    if n == 1:
        out[0] = (top_load + bit_load + load[0]) * inv_m[0]
        return
    for i in range(n - 1):
        f[i] = k[i] * (x[i + 1] - x[i]) + c[i] * (xd[i + 1] - xd[i])
    out[0] = (f[0] + top_load + load[0]) * inv_m[0]
    for i in range(1, n - 1):
        out[i] = (f[i] - f[i - 1] + load[i]) * inv_m[i]
    out[n - 1] = (bit_load - f[n - 2] + load[n - 1]) * inv_m[n - 1]


@njit_inline
def _chain_stage(x, xd, inv_m, k, c, load, top_load, bit_load, drag, drag_on, mode, h, yx, yxd,
                 ax, axd, bx, bxd, nx, nxd):
    """:func:`chain_acceleration` plus the absolute drag ``-drag_i xd_i`` (if ``drag_on``) in
    one pass, each element force carried to the next node in a register and each node's
    acceleration handed to ``numerics.rk4.rk4_node`` as soon as it is known (the RK4 work of
    ``mode`` and ``h`` on the rows ``yx .. nxd``); bit for bit the two passes, the drag loop
    and the stage loop. Node 0 is in the loop: with ``-top_load`` as the force of the
    element above it, its balance ``(f_0 - (-top_load)) + load_0`` is ``(f_0 + top_load) +
    load_0`` exactly (IEEE ``x - (-y)`` is ``x + y``), so only the bit node is peeled and the
    vector loop's scalar tail is ``(n - 1) mod width`` nodes (none at 81 nodes, 8 wide)."""
    n = x.size
    f_prev = -top_load
    for i in range(n - 1):
        f_i = k[i] * (x[i + 1] - x[i]) + c[i] * (xd[i + 1] - xd[i])
        a = (f_i - f_prev + load[i]) * inv_m[i]
        if drag_on:
            a -= drag[i] * xd[i] * inv_m[i]
        rk4_node(mode, h, i, xd[i], a, yx, yxd, ax, axd, bx, bxd, nx, nxd)
        f_prev = f_i
    # the bit node (alone, n = 1: (bit_load + top_load) + load_0, as top_load + bit_load)
    a = (bit_load - f_prev + load[n - 1]) * inv_m[n - 1]
    if drag_on:
        a -= drag[n - 1] * xd[n - 1] * inv_m[n - 1]
    rk4_node(mode, h, n - 1, xd[n - 1], a, yx, yxd, ax, axd, bx, bxd, nx, nxd)


@njit_inline
def chain_stage(x, xd, inv_m, k, c, load, top_load, bit_load, drag, drag_on, imposed, mode, h,
                yx, yxd, ax, axd, bx, bxd, nx, nxd):
    """One channel's derivative ``(xd, a)`` and its RK4 work in one pass (``rk4_node``, mode
    ``mode``): an imposed channel has ``a = 0``; else :func:`_chain_stage`, with and without
    drag as two loops (the flag a constant in each, so neither loop tests it)."""
    if imposed == 1:
        for i in range(x.size):
            rk4_node(mode, h, i, xd[i], 0.0, yx, yxd, ax, axd, bx, bxd, nx, nxd)
    elif drag_on == 1:
        _chain_stage(x, xd, inv_m, k, c, load, top_load, bit_load, drag, True, mode, h, yx, yxd,
                     ax, axd, bx, bxd, nx, nxd)
    else:
        _chain_stage(x, xd, inv_m, k, c, load, top_load, bit_load, drag, False, mode, h, yx,
                     yxd, ax, axd, bx, bxd, nx, nxd)


@njit_inline
def bit_applied_load(th, om, k, c, drag, drag_on, top_load, ft):
    """Torque [N m] (or, given the axial channel, force [N]) on the bit node from everything
    but the rock: the element above it (or, for a one-node chain, the top drive ``top_load``),
    the external load ``ft`` (impact, and axially the weight) and its drag."""
    b = th.size - 1
    if b == 0:
        t_app = top_load + ft
    else:
        t_app = ft - (k[b - 1] * (th[b] - th[b - 1]) + c[b - 1] * (om[b] - om[b - 1]))
    if drag_on == 1:
        t_app -= drag[b] * om[b]
    return t_app


@njit_inline
def state_views(y, n):
    """The four blocks ``(u, v, theta, omega)`` of a state (or derivative) vector as views.

    Made once per run, outside the step loop: slicing inside the loop costs reference counting
    on every call."""
    return y[0:n], y[n:2 * n], y[2 * n:3 * n], y[3 * n:4 * n]


@njit_inline
def chain_rows(chain):
    """The rows of the chain table as a tuple of views (see ``layout.ROW_*``)."""
    return (chain[ROW_INV_MASS], chain[ROW_INV_INERTIA], chain[ROW_K_AXIAL], chain[ROW_K_TORSION],
            chain[ROW_C_AXIAL], chain[ROW_C_TORSION], chain[ROW_WEIGHT], chain[ROW_ZERO],
            chain[ROW_DRAG_AXIAL], chain[ROW_DRAG_TORSION])


@njit_inline
def blade_sector(p):
    """The angle between blades ``2 pi / N`` [rad]: the delay's angular lag (a run constant)."""
    return 2.0 * math.pi / p.N


@njit_inline
def rhs_at(t, x, dx, p, rows, hist, meta, diag):
    """:func:`rhs` at time ``t`` with everything it takes from its caller computed here: the
    impact loads, the blade sector and ``tau``."""
    fa, ft = impact_loads(p, t)
    rhs(t, x, dx, p, rows, hist, meta, diag, fa, ft, blade_sector(p), True)


@njit_inline
def rhs(t, x, dx, p, rows, hist, meta, diag, fa, ft, sector, want_tau):
    """Right-hand side ``dx = f(t, x)``: ``x`` and ``dx`` are :func:`state_views` tuples and
    ``rows`` is :func:`chain_rows`; ``fa`` [N] and ``ft`` [N m] are the impact loads at ``t``
    (``physics.impact.impact_loads``), ``sector`` is :func:`blade_sector`. Writes the weight
    and torque on bit, depth of cut, hook load and surface torque into ``diag``, and the
    delay ``tau`` [s] if ``want_tau`` (else ``diag[D_TAU]`` keeps its value)."""
    rhs_rk4(t, x, p, rows, hist, meta, diag, fa, ft, sector, True, want_tau, RK4_DERIV, 0.0, dx,
            dx, dx, dx)


@njit_inline
def rhs_rk4(t, x, p, rows, hist, meta, diag, fa, ft, sector, want_diag, want_tau, mode, h, y, ka,
            kb, nxt):
    """:func:`rhs` at ``x`` with the RK4 work of one stage done in the same chain passes
    (``numerics.rk4.rk4_node``, ``mode`` and ``h`` [s]; ``y``, ``ka``, ``kb``, ``nxt``:
    :func:`state_views` tuples of the accepted state, the two derivative rows and the next
    stage state). With ``RK4_DERIV`` it is :func:`rhs` with ``dx = ka``. ``diag`` is written
    only if ``want_diag`` (a constant at each call site: the step's first call, whose values
    the traces and summaries read; the other three calls' would be overwritten unread)."""
    u, v, th, om = x
    n = u.size
    b = n - 1
    # the surface under the bit: the previous blade's path (the paper's rule, passes = 1) or
    # the deepest of the last `passes` blade paths (the hole bottom after a bounce)
    u_prev, k0, k1, s = history_deepest_cell(hist, meta, th[b], sector, p.passes)
    doc = u[b] - u_prev
    hook = p.k0a * (u[0] - p.V0 * t) + p.c0a * (v[0] - p.V0)
    surface_torque = p.k0t * (p.Omega0 * t - th[0]) + p.c0t * (p.Omega0 - om[0])
    wob, tob, acc_b = 0.0, 0.0, 0.0
    if p.massless == 1:
        # the bit's balances are algebraic: its speeds from the branch solve, written into the
        # state (the chain's last element reads them; the node's own derivative stays 0)
        v_b, om_b, wob, tob = massless_bit(u, v, th, om, p, rows[ROW_K_AXIAL], rows[ROW_C_AXIAL],
                                           rows[ROW_K_TORSION], rows[ROW_C_TORSION],
                                           rows[ROW_DRAG_AXIAL], rows[ROW_DRAG_TORSION], doc, fa,
                                           ft)
        if want_diag:  # at a step's first call: the change over the last step
            acc_b = (v_b - v[b]) / p.dt
        v[b] = v_b
        om[b] = om_b
    elif p.law == 1:
        nd = p.N * doc
        contact = contact_factor(nd, v[b], p.contact)
        if p.axial_set == 1 and p.axial_imposed == 0:
            # set-valued: the wear flats carry the force that holds a bit at rest axially
            # (its cutting force as the law will have it: on inside a Karnopp band)
            f_app = bit_applied_load(u, v, rows[ROW_K_AXIAL], rows[ROW_C_AXIAL],
                                     rows[ROW_DRAG_AXIAL], p.drag, -hook,
                                     fa + rows[ROW_WEIGHT][b])
            om_cut = 0.0 if p.stick == 1 and abs(om[b]) < p.stick_speed else om[b]
            contact = set_valued_contact(f_app, nd, v[b], om_cut,
                                         1.0 / (rows[ROW_INV_MASS][b] * p.dt), p.eps, p.sigma,
                                         p.a, p.zeta, p.wear, p.contact)
        omega_law, t_app, held = om[b], 0.0, False
        if p.stick == 1 and p.torsional_imposed == 0 and abs(om[b]) < p.stick_speed:
            # Karnopp: a slow bit is held while the torque on it stays inside the breakaway
            # range, else the law acts in the direction it breaks away in
            t_app = bit_applied_load(th, om, rows[ROW_K_TORSION], rows[ROW_C_TORSION],
                                     rows[ROW_DRAG_TORSION], p.drag, surface_torque, ft)
            omega_law = karnopp_direction(t_app, doc, contact, p.eps, p.sigma, p.a, p.N, p.wear,
                                          p.mu, p.gamma, p.static_ratio)
            held = omega_law == 0.0
        wob, tob = bit_rock_loads(nd, contact, omega_law, p.eps, p.sigma, p.a, p.zeta, p.wear,
                                  p.mu, p.gamma)
        if held:
            # held: the rock returns the applied torque plus j omega_b / dt, which brings the
            # speed to zero within a few steps instead of letting it chatter about zero
            tob = t_app + om[b] / (rows[ROW_INV_INERTIA][b] * p.dt)
    if want_diag:
        diag[D_WOB] = wob
        diag[D_TOB] = tob
        diag[D_DOC] = doc
        if want_tau:
            diag[D_TAU] = t - history_time(hist, meta, k0, k1, s)
        diag[D_HOOK] = hook
        diag[D_SURFACE_TORQUE] = surface_torque

    chain_stage(u, v, rows[ROW_INV_MASS], rows[ROW_K_AXIAL], rows[ROW_C_AXIAL], rows[ROW_WEIGHT],
                -hook, fa - wob, rows[ROW_DRAG_AXIAL], p.drag, p.axial_imposed, mode, h, y[0],
                y[1], ka[0], ka[1], kb[0], kb[1], nxt[0], nxt[1])
    chain_stage(th, om, rows[ROW_INV_INERTIA], rows[ROW_K_TORSION], rows[ROW_C_TORSION],
                rows[ROW_ZERO], surface_torque, ft - tob, rows[ROW_DRAG_TORSION], p.drag,
                p.torsional_imposed, mode, h, y[2], y[3], ka[2], ka[3], kb[2], kb[3], nxt[2],
                nxt[3])
    if not want_diag:
        return
    if p.massless == 1:
        diag[D_BIT_ACC] = acc_b
    elif mode == RK4_DERIV or mode == RK4_STAGE:  # ka's velocity row: this call's accelerations
        diag[D_BIT_ACC] = ka[1][b]
