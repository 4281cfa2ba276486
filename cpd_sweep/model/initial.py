"""Steady drilling and the start of a run: the steady loads, the static axial and torsional
deflection of the string, and the state vector the kernel starts from.
"""
from __future__ import annotations

import math

import numpy as np

from cpd_sweep.model.chain import Chain, buoyancy_factor
from cpd_sweep.physics.bit_rock import bit_rock_force


def steady_loads(p) -> tuple[float, float, float]:
    """Steady drilling ``(d0 [m], WOB [N], TOB [N m])`` with ``d0 = V0 2 pi / (N Omega0)``."""
    if p.bit_rock_law == "none":
        return 0.0, 0.0, 0.0
    d0 = p.feed_velocity * 2.0 * math.pi / (p.blade_count * p.rotary_speed)
    w, t = bit_rock_force(d0, p.feed_velocity, p.rotary_speed, p.intrinsic_specific_energy,
                          p.contact_stress, p.bit_radius, float(p.blade_count),
                          p.cutter_inclination, p.wear_flat_length, p.friction_coefficient,
                          p.bit_geometry_factor)
    return d0, w, t


def static_axial(p, chain: Chain, wob: float, speed: float = 0.0) -> np.ndarray:
    """Axial displacements [m] of the string hanging on the top spring in static equilibrium
    with the buoyed weight and a force ``wob`` pushing the bit up (hook at 0), every node
    moving down at ``speed`` [m/s] against its absolute drag."""
    weight = buoyancy_factor(p) * p.gravity * chain.mass - speed * chain.axial_drag
    # tension below node i carries the weight of every node under it, minus the WOB
    tension = np.cumsum(weight[::-1])[::-1] - wob
    u = np.empty(chain.n_nodes)
    u[0] = tension[0] / p.top_axial_stiffness
    u[1:] = u[0] + np.cumsum(tension[1:] / chain.axial_stiffness)
    return u


def static_twist(p, chain: Chain, tob: float, speed: float = 0.0) -> np.ndarray:
    """Angles [rad] of the string carrying torque ``tob`` from the table (at angle 0), every
    node turning at ``speed`` [rad/s] against its absolute drag (carried by the springs above)."""
    below = speed * np.cumsum(chain.torsional_drag[::-1])[::-1]  # drag torque of node i and down
    theta = np.empty(chain.n_nodes)
    theta[0] = -(tob + below[0]) / p.top_torsional_stiffness
    theta[1:] = theta[0] - np.cumsum((tob + below[1:]) / chain.torsional_stiffness)
    return theta


def initial_state(p, chain: Chain):
    """Initial state vector and linear history ``(y0, (theta_ref, u_ref, du_dphi, t_ref,
    dt_dphi))`` for ``p.initial_state``:

    - ``steady``: WOB and TOB from the law at the steady depth of cut, the chain in static
      equilibrium under them and the absolute drag at V0 and Omega0, all nodes moving at V0
      and Omega0, and a history of steady drilling before t = 0 (so the steady state is an
      exact fixed point);
    - ``rest``: not turning and untwisted, axial static equilibrium on bottom with the steady
      WOB (the bit indented by the steady depth of cut into a flat hole bottom); the top drive
      moves at V0 and Omega0 from t = 0. An imposed channel moves at its imposed speed.
    - ``rolling``: untwisted (every angle 0) and turning rigidly at Omega0; axially the steady
      state (static equilibrium under the steady WOB, all nodes at V0) with the steady history
      before t = 0, so the bit cuts the steady depth at once while the string carries no
      torque yet: the steady TOB decelerates the bit and the string winds up from t = 0.
    All add the ``initial_bit_*_perturbation`` to the bit velocities.
    """
    n = chain.n_nodes
    d0, wob, tob = steady_loads(p)
    y = np.zeros(4 * n)
    steady = p.initial_state == "steady"  # moving: the absolute drag joins the balance
    y[:n] = static_axial(p, chain, wob, p.feed_velocity if steady else 0.0)
    u_b = y[n - 1]
    if steady:
        y[n:2 * n] = p.feed_velocity
        y[2 * n:3 * n] = static_twist(p, chain, tob, p.rotary_speed)
        y[3 * n:] = p.rotary_speed
        th_b = y[3 * n - 1]
        hist = (th_b, u_b, p.feed_velocity / p.rotary_speed, 0.0, 1.0 / p.rotary_speed)
    elif p.initial_state == "rolling":
        y[n:2 * n] = p.feed_velocity
        y[3 * n:] = p.rotary_speed
        hist = (0.0, u_b, p.feed_velocity / p.rotary_speed, 0.0, 1.0 / p.rotary_speed)
    else:
        if p.axial_motion == "imposed":
            y[n:2 * n] = p.feed_velocity
        if p.torsional_motion == "imposed":
            y[3 * n:] = p.rotary_speed
        hist = (0.0, u_b - d0, 0.0, 0.0, 0.0)
    y[2 * n - 1] += p.initial_bit_axial_velocity_perturbation
    y[4 * n - 1] += p.initial_bit_rotary_speed_perturbation
    return y, hist
