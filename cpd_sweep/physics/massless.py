"""A massless bit (``bit_model = "massless"``, docs/model.md "A massless bit"): the bit node's
axial and torsional balances are algebraic, as at the boundary of the distributed models.

Axially, with the last element's spring ``k`` and damper ``c`` and the bit's drag ``c_d``
(``c_tot = c + c_d > 0``), the balance of the node without mass is

    c_tot v_b + W_f = A,     A = k (u_{b-1} - u_b) + c v_{b-1} + F_a(t) - W_c

with the cutting force ``W_c = eps a zeta R(N d) H(omega_b)`` (``d`` is set by the positions
and the history, not by ``v_b``) and the wear flats' force ``W_f`` set-valued in ``v_b``: 0
moving up, ``W_max = c_max sigma a l`` moving down, anything in ``[0, W_max]`` at rest
(``c_max = H(N d)``, or 1 by the ``moving_down`` contact switch). The left side is strictly
increasing in ``v_b``, so there is one solution, found by its branch:

    A > W_max:       v_b = (A - W_max) / c_tot   (moving down, W_f = W_max)
    A < 0:           v_b = A / c_tot             (lifting off, W_f = 0)
    otherwise:       v_b = 0                     (held, W_f = A)

In torsion the same with ``B = k_t (theta_{b-1} - theta_b) + c_t omega_{b-1} + F_t(t)``,
``T_c = 1/2 eps a^2 R(N d)`` (resists forward rotation only) and the friction torque ``T_f =
1/2 mu gamma a W_f`` (Karnopp's at ratio 1: the held range is ``[-T_f, T_c + T_f]``):

    B > T_c + T_f:   omega_b = (B - T_c - T_f) / c_tot,t
    B < -T_f:        omega_b = (B + T_f) / c_tot,t   (backwards: cutting off, T = -T_f)
    otherwise:       omega_b = 0                     (held, T = B)

The two are coupled through ``H(omega_b)`` (backwards, the cutting force is off, so ``W_f`` and
``T_f`` are those of the axial solution without ``W_c``). The one case with no solution of
either sign, ``-T_f(off) <= B < -T_f(on)`` (held with the cutting on it slips backwards, slipping
backwards with it off it holds), is the Filippov one: the bit is held with the fraction ``h``
of the cutting force in ``[0, 1]`` that makes ``T_f = -B``. Forces in N, torques in N m,
speeds in m/s and rad/s.
"""
from cpd_sweep.numerics.jit import njit_inline
from cpd_sweep.physics.bit_rock import contact_factor, ramp, sign


@njit_inline
def axial_branch(a_push, c_tot, w_max):
    """``(v_b [m/s], W_f [N])`` of ``c_tot v_b + W_f = a_push`` with ``W_f`` set-valued in
    ``[0, w_max]`` at ``v_b = 0`` (see the module docstring)."""
    if a_push > w_max:
        return (a_push - w_max) / c_tot, w_max
    if a_push < 0.0:
        return a_push / c_tot, 0.0
    return 0.0, a_push


@njit_inline
def torsional_branch(b_push, c_tot, t_cut, t_fric):
    """``(omega_b [rad/s], T_b [N m])`` of ``c_tot omega_b + T(omega_b) = b_push`` with ``T``
    ``t_cut + t_fric`` forward, ``-t_fric`` backward and set-valued in between at rest."""
    if b_push > t_cut + t_fric:
        return (b_push - t_cut - t_fric) / c_tot, t_cut + t_fric
    if b_push < -t_fric:
        return (b_push + t_fric) / c_tot, -t_fric
    return 0.0, b_push


@njit_inline
def massless_bit(u, v, th, om, p, k_a, c_a, k_t, c_t, drag_a, drag_t, doc, fa, ft):
    """Bit speeds and loads ``(v_b, omega_b, WOB, TOB)`` of a massless bit (module docstring)
    for the state views ``u, v, th, om`` (the bit last; at least two nodes), the chain rows
    (element stiffness and damping, node drag), the depth of cut ``doc`` [m] and the impact
    loads ``fa`` [N], ``ft`` [N m]. An imposed channel keeps its state's speed."""
    b = u.size - 1
    cd_a = drag_a[b] if p.drag == 1 else 0.0
    cd_t = drag_t[b] if p.drag == 1 else 0.0
    ca_tot, ct_tot = c_a[b - 1] + cd_a, c_t[b - 1] + cd_t
    nd = p.N * doc
    law = 1.0 if p.law == 1 else 0.0
    w_cut = law * p.eps * p.a * p.zeta * ramp(nd)          # W_c with the cutting on
    t_cut = law * 0.5 * p.eps * p.a * p.a * ramp(nd)       # T_c
    w_max = law * p.sigma * p.a * p.wear * contact_factor(nd, 0.0, p.contact)
    k_f = 0.5 * p.mu * p.gamma * p.a                       # T_f / W_f [m]
    push = k_a[b - 1] * (u[b - 1] - u[b]) + c_a[b - 1] * v[b - 1] + fa
    twist = k_t[b - 1] * (th[b - 1] - th[b]) + c_t[b - 1] * om[b - 1] + ft
    if p.torsional_imposed == 1:  # the law at the imposed speed; the axial speed as the channel
        om_b = om[b]
        cut = 1.0 if om_b >= 0.0 else 0.0
        if p.axial_imposed == 1:
            v_b = v[b]
            w_f = w_max * (1.0 if v_b >= 0.0 else 0.0)
        else:
            v_b, w_f = axial_branch(push - cut * w_cut, ca_tot, w_max)
        return v_b, om_b, cut * w_cut + w_f, cut * t_cut + k_f * w_f * sign(om_b)
    if p.axial_imposed == 1:
        v_b = v[b]
        w_f = w_max * (1.0 if v_b >= 0.0 else 0.0)
        om_b, tob = torsional_branch(twist, ct_tot, t_cut, k_f * w_f)
        return v_b, om_b, (w_cut if om_b >= 0.0 else 0.0) + w_f, tob
    # turning forward or held: the cutting force is on
    v_b, w_f = axial_branch(push - w_cut, ca_tot, w_max)
    om_b, tob = torsional_branch(twist, ct_tot, t_cut, k_f * w_f)
    if om_b >= 0.0:
        return v_b, om_b, w_cut + w_f, tob
    # backwards: the cutting is off, and the contact force with it
    v_off, w_off = axial_branch(push, ca_tot, w_max)
    if twist < -k_f * w_off:
        return v_off, (twist + k_f * w_off) / ct_tot, w_off, -k_f * w_off
    # neither: held with the fraction h of the cutting force that makes T_f = -B
    h = (push + twist / k_f) / w_cut if w_cut > 0.0 else 0.0
    h = min(max(h, 0.0), 1.0)
    v_b, w_f = axial_branch(push - h * w_cut, ca_tot, w_max)
    return v_b, 0.0, h * w_cut + w_f, twist

