"""Physical models as njit kernels: chain equations, bit-rock law, impact loads, the state and
trace layout. May import ``cpd_sweep.numerics`` and itself; nothing above the kernels.
"""
