"""Detournay-Defourny bit-rock law with the paper's non-smooth switches (Eq. 8-12).

Cutting:  W_c = eps a zeta R(N d) H(omega_b),      T_c = 1/2 eps a^2 R(N d) H(omega_b)
Friction: W_f = sigma a l H(N d) H(v_b),           T_f = 1/2 mu gamma a^2 sigma l H(N d) sgn(omega_b) H(v_b)

with R(x) = max(x, 0), H(x) = 1 for x >= 0 else 0, and sgn(0) = 0 (so there is no static friction:
a stuck bit oscillates about zero speed, as the paper describes). ``d`` is the depth of cut per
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
def bit_rock_force(d, v_b, omega_b, eps, sigma, a, n_blades, zeta, wear, mu, gamma):
    """Weight and torque on bit ``(W [N], T [N m])`` from the non-smooth law (Eq. 11)."""
    nd = n_blades * d
    cutting = ramp(nd) * heaviside(omega_b)
    contact = heaviside(nd) * heaviside(v_b)
    w = eps * a * zeta * cutting + sigma * a * wear * contact
    t = 0.5 * eps * a * a * cutting + 0.5 * mu * gamma * a * a * sigma * wear * contact * sign(omega_b)
    return w, t
