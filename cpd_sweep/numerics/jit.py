"""The one place the numba flags live.

``cache=True`` writes compiled kernels to disk, so every new (dask worker) process loads them
instead of recompiling; this only works for module-level functions that call each other by
static import (no jitted functions passed as arguments, no closure factories).
``fastmath`` stays off so results are bit-reproducible across runs and schedulers.
"""
import numba

JIT_FLAGS = dict(cache=True, nogil=True, fastmath=False, error_model="numpy")

njit = numba.njit(**JIT_FLAGS)
