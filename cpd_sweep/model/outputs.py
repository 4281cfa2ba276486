"""Declarations of the time-series outputs (name, UDUNITS units, long_name), in kernel order.

The summary metrics are declared in :mod:`cpd_sweep.model.metrics`.
"""
from cpd_sweep.model.metrics import MetricVar
from cpd_sweep.physics.layout import N_TRACES, TRACE_NAMES  # noqa: F401 (the sweep layer takes them from here)

_TRACE_ATTRS = {
    "time": ("s", "time"),
    "bit_axial_displacement": ("m", "bit axial displacement (positive downward)"),
    "bit_axial_velocity": ("m s-1", "bit axial velocity (positive downward)"),
    "bit_axial_acceleration": ("m s-2", "bit axial acceleration (from the right-hand side)"),
    "bit_angle": ("rad", "bit angle"),
    "bit_rotary_speed": ("rad s-1", "bit rotary speed"),
    "weight_on_bit": ("N", "weight on bit (bit-rock axial force)"),
    "torque_on_bit": ("N m", "torque on bit (bit-rock torque)"),
    "depth_of_cut": ("m", "depth of cut per blade, u_b(t) - u_b(t - tau)"),
    "delay": ("s", "blade-passing delay tau"),
    "hook_load": ("N", "hook load (top-drive axial spring-damper force)"),
    "surface_torque": ("N m", "surface torque (top-drive torsional spring-damper torque)"),
    "top_axial_velocity": ("m s-1", "axial velocity of the top node"),
    "top_rotary_speed": ("rad s-1", "rotary speed of the top node"),
}
TRACE_VARS = tuple(MetricVar(name, *_TRACE_ATTRS[name]) for name in TRACE_NAMES)
