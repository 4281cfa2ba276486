"""Flat-array layouts shared by the kernels: the run record, the chain table, the state vector.

State vector ``y`` (length ``4 n`` for ``n`` nodes, bit last), four contiguous blocks::

    y[0:n]    u      axial displacement, m, positive downward (from the unstretched string
                     with the hook at 0 at t = 0)
    y[n:2n]   v      axial velocity, m/s
    y[2n:3n]  theta  angle, rad, positive in the drive direction
    y[3n:4n]  omega  rotary speed, rad/s

Chain table ``chain`` (float64, shape ``(N_CHAIN_ROWS, n)``), one row per property; element rows
hold element ``i`` (joining nodes ``i`` and ``i + 1``) in column ``i`` and 0 in the last column.

Run record ``p``: one element of a structured array of dtype :data:`RUN_DTYPE` (scalars only;
named options are ints, see the ``*_CODES`` maps).
"""
import numpy as np

ROW_INV_MASS, ROW_INV_INERTIA, ROW_K_AXIAL, ROW_K_TORSION, ROW_C_AXIAL, ROW_C_TORSION, \
    ROW_WEIGHT, ROW_ZERO = range(8)  # ROW_WEIGHT: buoyed weight f_B m g [N]; ROW_ZERO: zeros
# node rows: absolute (mud) drag per node, N s/m and N m s/rad (read only if p.drag == 1)
ROW_DRAG_AXIAL, ROW_DRAG_TORSION = 8, 9
N_CHAIN_ROWS = 10

WAVEFORM_CODES = {"sine": 0, "rectified_sine": 1, "half_sine": 2}
LAW_CODES = {"none": 0, "detournay": 1}
MOTION_CODES = {"simulated": 0, "imposed": 1}
CONTACT_CODES = {"paper": 0, "moving_down": 1}
STATIC_FRICTION_CODES = {"none": 0, "karnopp": 1}
AXIAL_CONTACT_CODES = {"paper": 0, "set_valued": 1}
BIT_MODEL_CODES = {"massive": 0, "massless": 1}

RUN_DTYPE = np.dtype([
    ("V0", "f8"), ("Omega0", "f8"),                     # top-drive feed m/s, speed rad/s
    ("k0a", "f8"), ("c0a", "f8"), ("k0t", "f8"), ("c0t", "f8"),
    ("eps", "f8"), ("sigma", "f8"), ("a", "f8"), ("N", "f8"),
    ("zeta", "f8"), ("wear", "f8"), ("mu", "f8"), ("gamma", "f8"),
    ("Fa", "f8"), ("Ft", "f8"), ("omega_impact", "f8"),  # N, N m, rad/s (2 pi f)
    ("phase_a", "f8"), ("phase_t", "f8"),
    ("impact_start", "f8"), ("impact_ramp", "f8"), ("impact_stop", "f8"),  # s (schedule)
    ("waveform", "i8"), ("law", "i8"), ("axial_imposed", "i8"), ("torsional_imposed", "i8"),
    ("t0", "f8"), ("step0", "i8"),  # time of the kernel's step k: t0 + (step0 + k) dt  [s]
    ("dt", "f8"), ("n_steps", "i8"), ("stride", "i8"), ("n_transient", "i8"),
    ("stick_threshold", "f8"),
    ("passes", "i8"),  # blade paths searched for the surface: 1 (paper) or deepest_cut_passes
    # options of the reference models (docs/model.md), all 0 = the paper's model
    ("drag", "i8"),  # 1: the chain's absolute-drag rows are applied
    ("contact", "i8"),  # CONTACT_CODES
    ("stick", "i8"),  # STATIC_FRICTION_CODES
    ("stick_speed", "f8"),  # Karnopp band [rad/s]
    ("static_ratio", "f8"),  # static / dynamic wear-flat friction torque [-]
    ("axial_set", "i8"),  # AXIAL_CONTACT_CODES
    ("massless", "i8"),  # BIT_MODEL_CODES (physics.massless)
])

# diagnostics written by every right-hand-side call (index into ``diag``); D_BIT_ACC: the bit's
# axial acceleration [m/s2] (its node's, or a massless bit's speed change over the last step)
D_WOB, D_TOB, D_DOC, D_TAU, D_HOOK, D_SURFACE_TORQUE, D_BIT_ACC = range(7)
N_DIAG = 7

# traces recorded every ``stride`` steps (index into the trace array's first axis)
TRACE_NAMES = ("time", "bit_axial_displacement", "bit_axial_velocity", "bit_axial_acceleration",
               "bit_angle", "bit_rotary_speed", "weight_on_bit", "torque_on_bit", "depth_of_cut",
               "delay", "hook_load", "surface_torque", "top_axial_velocity", "top_rotary_speed")
N_TRACES = len(TRACE_NAMES)
