"""Detournay-Defourny bit-rock law with the paper's non-smooth switches (Eq. 8-12).

Cutting:  W_c = eps a zeta R(N d) H(omega_b),      T_c = 1/2 eps a^2 R(N d) H(omega_b)
Friction: W_f = sigma a l H(N d) H(v_b),           T_f = 1/2 mu gamma a^2 sigma l H(N d) sgn(omega_b) H(v_b)

with R(x) = max(x, 0), H(x) = 1 for x >= 0 else 0, and sgn(0) = 0 (so there is no static friction:
a stuck bit oscillates about zero speed, as the paper describes). Options of the reference
models (docs/model.md): ``moving_down = 1`` drops the H(N d) of both friction terms (the wear
flats load whenever the bit moves down, whatever the depth of cut), :func:`karnopp_direction`
gives the torque of a Karnopp stick law on a slow bit, and :func:`set_valued_contact` the
wear-flat force of a bit held axially. ``d`` is the depth of cut per
blade [m], ``v_b`` the bit axial velocity [m/s] (positive downward), ``omega_b`` the bit rotary
speed [rad/s]. Forces in N (W, positive = rock pushes the bit up), torques in N m (T, positive =
resists forward rotation).

References: Detournay & Defourny (1992), Int. J. Rock Mech. Min. Sci. 29(1), 13-23,
doi:10.1016/0148-9062(92)91041-3; the paper's Eq. 11-12.
"""
from cpd_sweep.numerics.jit import njit


@njit
def ramp(x):
    """R(x) = x for x >= 0, else 0."""
    return x if x >= 0.0 else 0.0


@njit
def heaviside(x):
    """H(x) = 1 for x >= 0, else 0 (H(0) = 1, as in the paper's Eq. 12)."""
    return 1.0 if x >= 0.0 else 0.0


@njit
def sign(x):
    """sgn(x) with sgn(0) = 0."""
    if x > 0.0:
        return 1.0
    if x < 0.0:
        return -1.0
    return 0.0


@njit
def contact_factor(nd, v_b, moving_down):
    """The wear flats' switch: H(N d) H(v_b) (the paper), or H(v_b) if ``moving_down`` is 1."""
    if moving_down == 1:
        return heaviside(v_b)
    return heaviside(nd) * heaviside(v_b)


@njit
def bit_rock_loads(nd, contact, omega_b, eps, sigma, a, zeta, wear, mu, gamma):
    """Weight and torque on bit ``(W [N], T [N m])`` for ``nd = N d`` [m] and a wear-flat
    ``contact`` in [0, 1] (the fraction of the full contact force ``sigma a l`` that acts:
    the switch of :func:`contact_factor`, or the set-valued one of :func:`set_valued_contact`)."""
    cutting = ramp(nd) * heaviside(omega_b)
    w = eps * a * zeta * cutting + sigma * a * wear * contact
    t = 0.5 * eps * a * a * cutting + 0.5 * mu * gamma * a * a * sigma * wear * contact * sign(omega_b)
    return w, t


@njit
def bit_rock_force(d, v_b, omega_b, eps, sigma, a, n_blades, zeta, wear, mu, gamma,
                   moving_down=0):
    """Weight and torque on bit ``(W [N], T [N m])`` from the non-smooth law (Eq. 11);
    ``moving_down``: the contact switch (0 the paper's, 1 the reference code's)."""
    nd = n_blades * d
    return bit_rock_loads(nd, contact_factor(nd, v_b, moving_down), omega_b, eps, sigma, a,
                          zeta, wear, mu, gamma)


@njit
def set_valued_contact(f_app, nd, v_b, omega_b, m_over_dt, eps, sigma, a, zeta, wear,
                       moving_down):
    """The wear-flat contact as a set-valued force, caught over one step: the fraction in
    ``[0, c_max]`` of ``sigma a l`` that brings the bit's axial speed to zero within the step
    ``dt`` (``m_over_dt = m_b / dt`` [kg/s]), clamped to the contact's range. ``f_app`` [N] is
    the axial force of everything but the rock on the bit (positive down), ``c_max`` the
    switch's value on a bit at rest (``H(N d)``, or 1 for ``moving_down``). Held (inside the
    range) the wear flats carry ``f_app - W_c + m_b v_b / dt``; above it the full force (a bit
    breaking downward, the paper's ``H(v_b) = 1``); below 0 none (lifting off, ``H(v_b) = 0``).
    A bit faster than the one-step speed change of the contact force gets the paper's switch."""
    c_max = contact_factor(nd, 0.0, moving_down)
    full = sigma * a * wear
    w_f = f_app - eps * a * zeta * ramp(nd) * heaviside(omega_b) + m_over_dt * v_b
    if w_f >= c_max * full:
        return c_max
    if w_f <= 0.0:
        return 0.0
    return w_f / full


@njit
def karnopp_direction(t_app, d, contact, eps, sigma, a, n_blades, wear, mu, gamma, ratio):
    """Karnopp stick law for a bit slower than its band: 0.0 if the bit is held (the torque
    ``t_app`` [N m] the string applies to it stays inside ``[-T_s, T_c + T_s]``), else the
    direction it breaks away in, 1.0 forward or -1.0 backward. ``T_c = 1/2 eps a^2 R(N d)`` is
    the cutting torque (it resists forward rotation only), ``T_s = ratio T_f`` the static
    friction torque, ``T_f`` the wear flats' dynamic one at the wear-flat ``contact`` in [0, 1]
    (:func:`contact_factor` or :func:`set_valued_contact`). The law evaluated at this
    direction as the bit speed gives the loads on a bit breaking away (and the WOB of a held
    bit: at zero speed the cutting is on, H(0) = 1)."""
    nd = n_blades * d
    t_f = 0.5 * mu * gamma * a * a * sigma * wear * contact
    if t_app > 0.5 * eps * a * a * ramp(nd) + ratio * t_f:
        return 1.0
    if t_app < -ratio * t_f:
        return -1.0
    return 0.0
