"""cpd_sweep configured as closely as it can be to the main case of the distributed reference
model (Aarsnes and van de Wouw 2019, ``ulfjakob/AxialTorsionalDrillString``, ``Coupled/``;
docs/validation.md, "Side by side with a distributed reference model").

    python tests/validation/reference_atds_case.py RPM DT T_END T0 [chain [start]]
    # one run (default: lumped chain, rolling start), its metrics over T0 <= t < T_END

Not a test module (``test_reference_atds.py`` uses it). The reference: 2000 m of pipe (outer
radius 63.5 mm, inner 54.0 mm), E = 200 GPa, G = 77 GPa, rho = 8000 kg/m3, no gravity, a
massless bit, velocity imposed at the top (V0 = 30 m/h, Omega0 from the rpm), drag on the
absolute velocity ``-2 k v`` per unit mass with k = 1 1/s in both channels (its time stepper;
its ``freqPlots.m`` and initial state use ``k``), and the bit law with eps = sigma = 60 MPa,
a = 0.108 m, zeta = mu = 0.6, gamma = 1, l = 11 mm, N = 4, whose friction torque is
``gamma mu a W_f`` (ours is half that: ``bit_geometry_factor = 2`` here).

Two discretisations of the string:

- ``"lumped"`` (the default): a chain given directly, 80 elements of 25 m with half an
  element's mass and inertia on each end node (the second-order lumping of the wave equation):
  the bottom node is the bit, 351 kg and 1.22 kg m2, the nearest to a massless bit that the
  chain's own lumping gives;
- ``"paper"``: the paper's lumping (each node the whole element below it), the bit node one
  element (701 kg, 2.44 kg m2);
- ``"massless"``: the paper's lumping with a massless bit (``bit_model = "massless"``, with the
  set-valued contact it needs; docs/validation.md, "Massless bit"): the 80 nodes carry the
  string's whole mass, the bit keeps one element's drag (the damping its balance needs).
"""
from __future__ import annotations

import math

from cpd_sweep.model.params import make_params

RHO, E_MOD, G_MOD = 8000.0, 200e9, 77e9
LENGTH, OUTER, INNER = 2000.0, 0.0635, 0.054          # m (radii)
AREA = math.pi * (OUTER ** 2 - INNER ** 2)            # m2
POLAR = math.pi / 2 * (OUTER ** 4 - INNER ** 4)       # m4
DRAG_RATE = 1.0                                       # k_a = k_t [1/s]: v' = ... - 2 k v
FEED = 30 / 3600                                      # m/s
ELEMENT = 25.0                                        # m


def reference_case(rpm: float = 30.0, chain: str = "lumped", **overrides):
    """Params of the reference's main case at ``rpm`` (its file: 30 rpm)."""
    n_el = round(LENGTH / ELEMENT)
    m, j = RHO * AREA * ELEMENT, RHO * POLAR * ELEMENT          # one element's kg, kg m2
    ka, kt = E_MOD * AREA / ELEMENT, G_MOD * POLAR / ELEMENT    # N/m, N m/rad
    ca, ct = 2 * DRAG_RATE * m, 2 * DRAG_RATE * j               # one element's drag
    values = dict(
        youngs_modulus=E_MOD, poisson_ratio=E_MOD / (2 * G_MOD) - 1, steel_density=RHO,
        gravity=0.0, intrinsic_specific_energy=60e6, contact_stress=60e6, bit_radius=0.108,
        cutter_inclination=0.6, friction_coefficient=0.6, bit_geometry_factor=2.0,
        wear_flat_length=11e-3, blade_count=4, rotary_speed=rpm * math.pi / 30,
        feed_velocity=FEED, rayleigh_alpha=0.0, rayleigh_beta=0.0,
        # a stiff top drive for the reference's imposed top velocity
        top_axial_stiffness=1e10, top_axial_damping=1e6, top_torsional_stiffness=1e7,
        top_torsional_damping=1e4,
        contact_switch="moving_down", static_friction="karnopp", static_friction_speed=0.1,
        initial_bit_rotary_speed_perturbation=0.5)
    if chain == "lumped":
        half = [0.5] + [1.0] * (n_el - 1) + [0.5]
        values.update(bit_mass=0.5 * m, bit_inertia=0.5 * j, lumped=dict(
            node_mass=[f * m for f in half], node_inertia=[f * j for f in half],
            element_axial_stiffness=[ka] * n_el, element_torsional_stiffness=[kt] * n_el,
            node_axial_drag=[f * ca for f in half[:-1]] + [0.0],
            node_torsional_drag=[f * ct for f in half[:-1]] + [0.0]),
            bit_axial_drag=0.5 * ca, bit_torsional_drag=0.5 * ct)
    elif chain in ("paper", "massless"):
        bit = (dict(bit_mass=m, bit_inertia=j) if chain == "paper" else
               dict(bit_model="massless", axial_contact="set_valued"))
        values.update(bit,
            sections=[{"length": LENGTH, "outer_diameter": 2 * OUTER,
                       "inner_diameter": 2 * INNER, "axial_drag": 2 * DRAG_RATE * RHO * AREA,
                       "torsional_drag": 2 * DRAG_RATE * RHO * POLAR}],
            element_length=ELEMENT, bit_axial_drag=ca, bit_torsional_drag=ct)
    else:
        raise ValueError(f"chain = {chain!r}: allowed: lumped, paper, massless")
    values.update(overrides)
    return make_params(values)


# regime thresholds, the same for both models (the torsional one is model/regime.py's
# TORSIONAL_MIN_S1_SLOW; the axial one is its counterpart on the axial speed)
STICK_SPEED = 0.1          # rad/s: |omega_b| below it counts as stuck (both models' stick band)
OSCILLATION_RANGE = 0.1    # range over twice the nominal speed at and above which it oscillates


def window_metrics(t, vb, ob, omega0: float, t0: float, t1: float) -> dict:
    """The compared quantities of one bit trace (time [s], axial speed [m/s], rotary speed
    [rad/s]) over ``t0 <= t < t1``: ``regime`` (stick_slip if it sticks, else limit_cycle if
    the rotary or the axial speed ranges over ``OSCILLATION_RANGE`` of twice its nominal
    value, else steady), ``stick_fraction``, ``S1`` = rotary range / (2 Omega0), ``axial_range``
    = axial range / (2 V0), ``peak_bit_speed`` [rad/s], ``mean_bit_speed`` [rad/s], ``rop``
    [m/s], ``stick_slip_period`` [s] (mean time between the cycles' starts, where the speed
    reaches Omega0 after falling below Omega0 / 2; NaN with fewer than two), ``axial_frequency``, ``rotary_frequency`` [Hz] (the largest
    peak of the axial, the rotary speed's spectrum)."""
    import numpy as np

    m = (t >= t0) & (t < t1)
    t, vb, ob = t[m], vb[m], ob[m]
    stuck = np.abs(ob) < STICK_SPEED
    # a cycle starts where the speed reaches Omega0 after falling below Omega0 / 2
    label = np.where(ob < omega0 / 2, -1, np.where(ob >= omega0, 1, 0))
    nz = np.flatnonzero(label)
    starts = t[nz[1:]][(label[nz[1:]] == 1) & (label[nz[:-1]] == -1)]
    s1 = (ob.max() - ob.min()) / (2 * omega0)
    axial = (vb.max() - vb.min()) / (2 * FEED)
    if stuck.any():
        regime = "stick_slip"
    elif max(s1, axial) >= OSCILLATION_RANGE:
        regime = "limit_cycle"
    else:
        regime = "steady"
    step = float(np.median(np.diff(t)))

    def peak(x):   # the largest peak of the spectrum, zero-padded 8x (0 Hz left out)
        n = 8 * x.size
        spec = np.abs(np.fft.rfft((x - x.mean()) * np.hanning(x.size), n))
        return float(np.fft.rfftfreq(n, step)[1 + np.argmax(spec[1:])])

    return dict(regime=regime, stick_fraction=float(stuck.mean()), S1=float(s1),
                axial_range=float(axial), peak_bit_speed=float(ob.max()),
                mean_bit_speed=float(ob.mean()), rop=float(vb.mean()),
                stick_slip_period=(float(np.mean(np.diff(starts))) if starts.size > 1
                                   else float("nan")),
                axial_frequency=peak(vb), rotary_frequency=peak(ob))


if __name__ == "__main__":
    import sys

    from cpd_sweep.model.point import run_point
    from cpd_sweep.model.solver import Output, Solver
    from cpd_sweep.physics.layout import TRACE_NAMES

    rpm, dt, t_end, t0 = (float(a) for a in sys.argv[1:5])
    chain = sys.argv[5] if len(sys.argv) > 5 else "lumped"
    start = sys.argv[6] if len(sys.argv) > 6 else "rolling"
    p = reference_case(rpm, chain, initial_state=start)
    r = run_point(p, Solver(dt=dt, t_end=t_end), Output(stride=max(1, round(3e-3 / dt))))
    tr = {k: r.traces[i] for i, k in enumerate(TRACE_NAMES)}
    print(window_metrics(tr["time"], tr["bit_axial_velocity"], tr["bit_rotary_speed"],
                         p.rotary_speed, t0, t_end))
