"""The sweep layer: many runs over a grid, on dask.

The sweep file, the grid, the checks before a start (preflight), execution on a dask scheduler,
the crash-safe journal and the results store. May import ``model``, ``config``, ``io`` and
``lock`` (the kernels only through ``model``); nothing from ``study`` or ``cli``.
"""
