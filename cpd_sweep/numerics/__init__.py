"""Physics-free numerical building blocks (njit): RK4 stages, delay history, accumulators,
the numba flags and the source-keyed kernel cache. Imports nothing of cpd_sweep outside
``numerics``.
"""
