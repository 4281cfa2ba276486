"""The model layer: the Python face of the kernels for one run.

Parameters and their checks, the lumped chain, the RK4 stability limit, the initial state,
``run_point``, the declared outputs and metrics, the severity grading and the run Dataset.
May import the kernel layer (``cpd_sweep.kernels``, ``physics``, ``numerics``) and itself;
nothing from ``sweep``, ``study``, ``config``, ``io`` or ``cli``.
"""
