"""Detournay-Defourny bit-rock law with the paper's non-smooth switches (Eq. 8-12).

Cutting:  W_c = eps a zeta R(N d) H(omega_b),      T_c = 1/2 eps a^2 R(N d) H(omega_b)
Friction: W_f = sigma a l H(N d) H(v_b),           T_f = 1/2 mu gamma a^2 sigma l H(N d) sgn(omega_b) H(v_b)

with R(x) = max(x, 0), H(x) = 1 for x >= 0 else 0, and sgn(0) = 0 (so there is no static friction:
a stuck bit oscillates about zero speed, as the paper describes). Options of the reference
models (docs/model.md): ``moving_down = 1`` drops the H(N d) of both friction terms (the wear
flats load whenever the bit moves down, whatever the depth of cut), and :func:`karnopp_direction`
gives the torque of a Karnopp stick law on a slow bit. ``d`` is the depth of cut per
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
def bit_rock_force(d, v_b, omega_b, eps, sigma, a, n_blades, zeta, wear, mu, gamma,
                   moving_down=0):
    """Weight and torque on bit ``(W [N], T [N m])`` from the non-smooth law (Eq. 11);
    ``moving_down``: the contact switch (0 the paper's, 1 the reference code's)."""
    nd = n_blades * d
    cutting = ramp(nd) * heaviside(omega_b)
    contact = contact_factor(nd, v_b, moving_down)
    w = eps * a * zeta * cutting + sigma * a * wear * contact
    t = 0.5 * eps * a * a * cutting + 0.5 * mu * gamma * a * a * sigma * wear * contact * sign(omega_b)
    return w, t




@njit
def karnopp_direction(t_app, d, v_b, eps, sigma, a, n_blades, wear, mu, gamma, moving_down,
                      ratio):
    """Karnopp stick law for a bit slower than its band: 0.0 if the bit is held (the torque
    ``t_app`` [N m] the string applies to it stays inside ``[-T_s, T_c + T_s]``), else the
    direction it breaks away in, 1.0 forward or -1.0 backward. ``T_c = 1/2 eps a^2 R(N d)`` is
    the cutting torque (it resists forward rotation only), ``T_s = ratio T_f`` the static
    friction torque, ``T_f`` the wear flats' dynamic one under the contact switch. The law
    evaluated at this direction as the bit speed gives the loads on a bit breaking away (and
    the WOB of a held bit: at zero speed the cutting is on, H(0) = 1)."""
    nd = n_blades * d
    t_f = 0.5 * mu * gamma * a * a * sigma * wear * contact_factor(nd, v_b, moving_down)
    if t_app > 0.5 * eps * a * a * ramp(nd) + ratio * t_f:
        return 1.0
    if t_app < -ratio * t_f:
        return -1.0
    return 0.0
