"""The textbook stick-slip oscillator (a body dragged through a spring over a surface with
Coulomb static and dynamic friction), as a one-node torsional chain with the Karnopp option,
and its closed form. Shared by ``test_reference_options.py`` and ``convergence_karnopp.py``.

A rotor of inertia J on a spring k whose far end turns at Omega0; the rock's friction torque
is T_d while slipping and holds the rotor up to T_s = ratio T_d (the cutting term made
negligible: eps = 1e-6 Pa). Stick ends when the spring torque reaches T_s; then, with
``A0 = (T_s - T_d) / k`` and ``w = sqrt(k / J)``, the slip speed is

    omega(t) = Omega0 (1 - cos w t) + A0 w sin w t = Omega0 - R cos(w t + phi),
    R = sqrt(Omega0^2 + (A0 w)^2),  phi = atan2(A0 w, Omega0),

which is zero again at ``t_slip = (2 pi - 2 phi) / w``, where the spring torque is
``2 T_d - T_s``; the stick that follows lasts ``t_stick = 2 (T_s - T_d) / (k Omega0)``; the
peak speed is ``Omega0 + R``. Started at rest on an unwound spring, the first stick lasts
``T_s / (k Omega0)``.
"""
import math

import numpy as np

from cpd_sweep.model.params import make_params
from cpd_sweep.model.point import run_point
from cpd_sweep.model.solver import Output, Solver
from cpd_sweep.physics.layout import TRACE_NAMES

J, K, OMEGA0, TD, RATIO, BAND = 1.0, 100.0, 0.2, 10.0, 1.5, 1e-3  # SI; BAND rad/s
A, MU, L = 0.1, 0.6, 1e-3
SIGMA = TD / (0.5 * MU * A * A * L)  # so that the wear flats' friction torque is TD


def params(**overrides):
    values = dict(
        lumped={"node_mass": [100.0], "node_inertia": [J], "element_axial_stiffness": [],
                "element_torsional_stiffness": []},
        axial_motion="imposed", feed_velocity=1e-4, rotary_speed=OMEGA0, bit_radius=A,
        friction_coefficient=MU, wear_flat_length=L, contact_stress=SIGMA,
        intrinsic_specific_energy=1e-6, top_torsional_stiffness=K, top_torsional_damping=0.0,
        initial_state="rest", static_friction="karnopp", static_friction_ratio=RATIO,
        static_friction_speed=BAND)
    values.update(overrides)
    return make_params(values)


def closed_form():
    """(t_stick [s], t_slip [s], peak speed [rad/s]) of the limit cycle."""
    ts, w = RATIO * TD, math.sqrt(K / J)
    a0w = (ts - TD) / K * w
    phi = math.atan2(a0w, OMEGA0)
    return 2 * (ts - TD) / (K * OMEGA0), (2 * math.pi - 2 * phi) / w, OMEGA0 + math.hypot(
        OMEGA0, a0w)


def cycles(dt, t_end=6.0):
    """Integrate; return (time, speed, [(stick start, stick end)], peaks per slip)."""
    r = run_point(params(), Solver(dt=dt, t_end=t_end), Output(stride=1))
    t, om = r.traces[TRACE_NAMES.index("time")], r.traces[TRACE_NAMES.index("bit_rotary_speed")]
    slow = np.abs(om) < BAND
    change = np.flatnonzero(np.diff(slow.astype(int))) + 1
    if slow[0]:  # started at rest: the first stick starts at t = 0
        change = np.concatenate([[0], change])
    starts, ends = change[slow[change]], change[~slow[change]]
    sticks = [(t[s], t[e]) for s, e in zip(starts, ends[ends > starts[0]]) if e > s]
    peaks = [om[e:s].max() for e, s in zip(ends, starts[starts > ends[0]])]
    return t, om, sticks, peaks


def measured(dt):
    """(stick time, slip time, peak speed) of the first whole cycle after the start: the time
    inside the band ``|omega| < BAND`` and between, less the band's own width in time (the ideal motion
    spends ``BAND J / (T_s - T_d)`` in the band on each side of a stick)."""
    _, _, sticks, peaks = cycles(dt)
    in_band = 2 * BAND * J / ((RATIO - 1) * TD)
    (s1, e1), (s2, _) = sticks[1], sticks[2]
    return e1 - s1 - in_band, s2 - e1 + in_band, peaks[1]
