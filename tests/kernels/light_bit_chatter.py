"""The light bit's step dependence (docs/model.md, "A light bit: investigation only").

    python tests/kernels/light_bit_chatter.py    # about 3 min on one core

Not a test module. A string close to the reference code's main case (Aarsnes and van de Wouw
2019: 2000 m of 5 in pipe, no weight, eps = sigma = 60 MPa, l = 11 mm, N = 4, 30 rpm, 30 m/h)
with a bit node of 0.02 of an element: the summaries of 10-20 s as dt halves, and the sign
changes of the bit's axial speed per second (the wear-flat switch H(v_b) chattering).
"""
import math

import numpy as np

from cpd_sweep.model.metrics import SUMMARY_NAMES
from cpd_sweep.model.params import make_params
from cpd_sweep.model.point import run_point
from cpd_sweep.model.solver import Output, Solver
from cpd_sweep.physics.layout import TRACE_NAMES

RHO, AREA = 8000.0, math.pi * (0.0635 ** 2 - 0.054 ** 2)
RPM = 60 / (2 * math.pi)


def reference_case(bit_fraction, **overrides):
    values = dict(
        sections=[{"length": 2000.0, "outer_diameter": 0.127, "inner_diameter": 0.108}],
        youngs_modulus=200e9, poisson_ratio=200 / (2 * 77) - 1, steel_density=RHO, gravity=0.0,
        intrinsic_specific_energy=60e6, contact_stress=60e6, wear_flat_length=11e-3,
        blade_count=4, bit_radius=0.108, rotary_speed=math.pi, feed_velocity=30 / 3600,
        bit_mass=bit_fraction * RHO * AREA * 25.0, bit_inertia=41.0, rayleigh_alpha=0.0,
        rayleigh_beta=0.0, top_axial_stiffness=1e10, top_axial_damping=1e6,
        top_torsional_stiffness=1e7, top_torsional_damping=1e4,
        initial_bit_rotary_speed_perturbation=0.5)
    values.update(overrides)
    return make_params(values)


def row(bit_fraction, dt, t_end=20.0, **overrides):
    """One table row: the summaries of the second half of ``t_end``, and the axial sign
    changes per second over 5-10 s of a second run traced at every step."""
    p = reference_case(bit_fraction, **overrides)
    stride = max(1, round(1e-3 / dt))
    r = run_point(p, Solver(dt=dt, t_end=t_end, t_transient=t_end / 2), Output(stride=stride))
    tr = {k: r.traces[i] for i, k in enumerate(TRACE_NAMES)}
    late = tr["time"] >= t_end / 2
    t, u, om = (tr[k][late] for k in ("time", "bit_axial_displacement", "bit_rotary_speed"))
    s = dict(zip(SUMMARY_NAMES, r.summary))
    short = run_point(p, Solver(dt=dt, t_end=10.0), Output(stride=1))
    ts, v = (short.traces[TRACE_NAMES.index(k)] for k in ("time", "bit_axial_velocity"))
    v = v[ts >= 5.0]
    flips = np.sum(np.sign(v[1:]) != np.sign(v[:-1])) / 5.0
    kick = p.contact_stress * p.bit_radius * p.wear_flat_length * dt / p.bit_mass
    rop = (u[-1] - u[0]) / (t[-1] - t[0]) * 3600
    print(f"| {p.bit_mass:.1f} | {overrides or ''} | {dt:g} | {rop:.1f} "
          f"| {om.min() * RPM:.1f} - {om.max() * RPM:.1f} | {s['stick_fraction']:.3f} "
          f"| {s['bounce_fraction']:.3f} | {flips:.0f} | {kick:.2e} |", flush=True)


if __name__ == "__main__":
    print("| bit kg | options | dt s | ROP m/h | bit rpm | stick | bounce | v_b sign changes/s "
          "| sigma a l dt / m_b m/s |")
    print("|---|---|---|---|---|---|---|---|---|")
    for dt in (1e-5, 5e-6, 2.5e-6):
        row(0.02, dt)
    row(0.02, 1e-5, delay_rule="deepest_cut")
    for dt in (1e-5, 5e-6):
        row(1.0, dt)
