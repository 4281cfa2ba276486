"""The one place the numba flags live.

``cache=True`` writes compiled kernels to disk, so every new (dask worker) process loads them
instead of recompiling; this only works for module-level functions that call each other by
static import (no jitted functions passed as arguments, no closure factories). The disk cache
is the folder of :func:`cpd_sweep.numerics.kernel_cache.kernel_cache_dir`, named by a hash of
every kernel source, so an edit to any of them can never load stale machine code.
``fastmath`` stays off so results are bit-reproducible across runs and schedulers.
"""
import warnings

import numba

from cpd_sweep.numerics.kernel_cache import kernel_cache_dir

JIT_FLAGS = dict(cache=True, nogil=True, fastmath=False, error_model="numpy")


def _writable_cache_dir():
    path = kernel_cache_dir(numba.config.CACHE_DIR)
    try:
        path.mkdir(parents=True, exist_ok=True)
        return str(path)
    except OSError as exc:  # numba would fall back to __pycache__, which can go stale
        warnings.warn(f"cpd_sweep: cannot create the kernel cache {path} ({exc}); kernels are "
                      "compiled in every process instead", RuntimeWarning, stacklevel=2)
        return None


CACHE_DIR = _writable_cache_dir()


def jit(**options):
    """``numba.njit`` with :data:`JIT_FLAGS` and ``options``, its disk cache in
    :data:`CACHE_DIR` (numba reads ``numba.config.CACHE_DIR`` when a function is decorated;
    it is set for that moment only, so other packages' numba caches stay where they were)."""
    flags = dict(JIT_FLAGS, **options)
    if CACHE_DIR is None:
        flags["cache"] = False
    decorate = numba.njit(**flags)

    def apply(func):
        saved = numba.config.CACHE_DIR
        numba.config.CACHE_DIR = CACHE_DIR or ""
        try:
            return decorate(func)
        finally:
            numba.config.CACHE_DIR = saved
    return apply


njit = jit()

# For small helpers that take array views: inlining them into the caller at numba-IR level lets
# numba drop the reference counting that every call with a freshly sliced array otherwise pays
# (measured: about 20 ns per view per call, more than the arithmetic of an 81-node chain).
njit_inline = jit(inline="always")


def _probe(x):
    return x + 1.0


def runtime_free_jit(options=None):
    """``jit(**options)`` (default ``_nrt=False``) if this numba accepts the options, else plain
    :data:`njit` with a warning. ``_nrt`` is an underscored numba option (not a public one): a
    numba that drops it must cost speed, not correctness."""
    options = {"_nrt": False} if options is None else options
    if numba.config.DISABLE_JIT:  # pure Python (the coverage run): there is nothing to build
        return njit
    decorate = jit(**options)
    try:  # numba checks the options on compiling; uncached, so the check cannot be skipped
        jit(**dict(options, cache=False))(_probe).compile("float64(float64)")
    except Exception as exc:  # noqa: BLE001 - KeyError today; whatever a later numba raises
        warnings.warn(f"cpd_sweep: numba {numba.__version__} rejects {options} ({exc}); the "
                      "integration loop is compiled with numba's defaults (slower, same "
                      "results)", RuntimeWarning, stacklevel=2)
        return njit
    return decorate


# For the integration loop itself: it allocates nothing (every buffer comes from the caller), so
# it can run without numba's reference-counting runtime. With the runtime, each array view
# handed between the inlined helpers costs an atomic incref/decref pair per call; at 81 nodes
# that was 1.8 of 5.9 ns per state per step. ``_nrt`` is numba's (underscored) switch for this.
njit_loop = runtime_free_jit()
