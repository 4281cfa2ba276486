"""The one place the numba flags live.

``cache=True`` writes compiled kernels to disk, so every new (dask worker) process loads them
instead of recompiling; this only works for module-level functions that call each other by
static import (no jitted functions passed as arguments, no closure factories).
``fastmath`` stays off so results are bit-reproducible across runs and schedulers.
"""
import numba

JIT_FLAGS = dict(cache=True, nogil=True, fastmath=False, error_model="numpy")

njit = numba.njit(**JIT_FLAGS)

# For small helpers that take array views: inlining them into the caller at numba-IR level lets
# numba drop the reference counting that every call with a freshly sliced array otherwise pays
# (measured: about 20 ns per view per call, more than the arithmetic of an 81-node chain).
njit_inline = numba.njit(inline="always", **JIT_FLAGS)

# For the integration loop itself: it allocates nothing (every buffer comes from the caller), so
# it can run without numba's reference-counting runtime. With the runtime, each array view
# handed between the inlined helpers costs an atomic incref/decref pair per call; at 81 nodes
# that was 1.8 of 5.9 ns per state per step. ``_nrt`` is numba's (underscored) switch for this.
njit_loop = numba.njit(_nrt=False, **JIT_FLAGS)
