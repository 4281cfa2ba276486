"""The machine's limits and how close the kernel comes to them.

- L1-resident triad ``a[i] = b[i] + s c[i]`` in numba, with the kernel's own JIT flags
  (no fastmath, so no FMA contraction, like the kernel), on three arrays of 512 doubles
  (12 KiB, well inside a 48 KiB L1d), repeated: bytes moved per second, counting 2 loads and
  1 store of 8 bytes per element.
- DGEMM flop rate: numpy matmul of 1000 x 1000 on one thread (a subprocess with the BLAS
  thread variables set to 1), ``2 n^3`` flops per product.
- The traffic and arithmetic of one RK4 step of ``cpd_sweep.kernels.integrate``, counted from
  the code per state variable (below), and the bounds they imply.

    python benchmarks/bench_limits.py [--json FILE]
"""
from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time

import numba
import numpy as np

from cpd_sweep.numerics.jit import JIT_FLAGS

# Loads, stores and flops per node of one chain channel (2 of the 4 n states) in one call of
# physics.rhs.rhs, as written (each array element read in the code counts once per read; the
# vectorised loops read x[i] and x[i + 1] as two separate loads):
#   du[i] = v[i]                                     1 load, 1 store
#   f[i] = k[i] (x[i+1] - x[i]) + c[i] (xd[i+1] - xd[i])  6 loads, 1 store, 5 flops
#   out[i] = (f[i] - f[i-1] + load[i]) inv_m[i]      4 loads, 1 store, 3 flops
RHS_PER_NODE_CHANNEL = {"loads": 11, "stores": 3, "flops": 8}
# numerics.rk4, per state: rk4_stage (3 per step) out = y + h k: 2 loads, 1 store, 2 flops;
# rk4_combine (1 per step) y += c (k1 + 2 (k2 + k3) + k4): 5 loads, 1 store, 6 flops.
STAGE = {"loads": 2, "stores": 1, "flops": 2}
COMBINE = {"loads": 5, "stores": 1, "flops": 6}

from report import print_and_save  # noqa: E402  (benchmarks/ is on sys.path)


def step_counts() -> dict:
    """Loads, stores, bytes and flops per state variable per RK4 step (4 rhs calls)."""
    per_state = {}
    for key in ("loads", "stores", "flops"):
        rhs = RHS_PER_NODE_CHANNEL[key] / 2.0  # a node-channel holds 2 states
        per_state[key] = 4 * rhs + 3 * STAGE[key] + COMBINE[key]
    per_state["bytes"] = 8 * (per_state["loads"] + per_state["stores"])
    per_state["note"] = ("O(n) part only; the per-step fixed work (delay lookup x4, history "
                         "record, bit law x4, 8 sin, summary accumulators) is extra")
    return per_state


@numba.njit(**JIT_FLAGS)
def triad(a, b, c, s, reps):
    """``reps`` sweeps of ``a = b + s c``, flipping ``s`` so no sweep can be dropped."""
    for _ in range(reps):
        for i in range(a.size):
            a[i] = b[i] + s * c[i]
        s = -s
    return a[0]


def triad_bandwidth(n: int = 512, reps: int = 200_000, repeats: int = 7) -> dict:
    """Median bytes per second of the L1-resident triad (24 bytes per element)."""
    a, b, c = np.zeros(n), np.random.rand(n), np.random.rand(n)
    triad(a, b, c, 1.0001, 10)
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        triad(a, b, c, 1.0001, reps)
        times.append(time.perf_counter() - start)
    med = float(np.median(times))
    return {"elements": n, "bytes_per_s": 24.0 * n * reps / med,
            "ns_per_element": med / (n * reps) * 1e9, "kib": 3 * 8 * n / 1024}


_DGEMM = """
import time, numpy as np
n = %d
a, b = np.random.rand(n, n), np.random.rand(n, n)
a @ b
best = []
for _ in range(5):
    t = time.perf_counter(); a @ b; best.append(time.perf_counter() - t)
best.sort()
print(2.0 * n ** 3 / best[len(best) // 2])
"""


def dgemm_rate(n: int = 1000) -> dict:
    """Median single-thread DGEMM flops per second (fresh process, BLAS threads = 1)."""
    env = dict(os.environ)
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS",
                "BLIS_NUM_THREADS"):
        env[var] = "1"
    out = subprocess.run([sys.executable, "-c", _DGEMM % n], env=env, capture_output=True,
                         text=True, check=True)
    return {"n": n, "flops_per_s": float(out.stdout.strip().splitlines()[-1]), "threads": 1}


def bounds(counts: dict, triad: dict, dgemm: dict) -> dict:
    """Lower bounds in ns per state per step from L1 bandwidth and from the flop rate."""
    bw = counts["bytes"] / triad["bytes_per_s"] * 1e9
    fl = counts["flops"] / dgemm["flops_per_s"] * 1e9
    return {"l1_bound_ns_per_state_step": bw, "flop_bound_ns_per_state_step": fl,
            "bound_ns_per_state_step": max(bw, fl),
            "binding": "L1 bandwidth" if bw >= fl else "flops"}


def percent_of_bound(bound_ns: float, measured_ns: float) -> float:
    """Share of the bound reached: 100 % means running at the bound."""
    return 100.0 * bound_ns / measured_ns


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    counts, triad, dgemm = step_counts(), triad_bandwidth(), dgemm_rate()
    result = {"counts": counts, "triad": triad, "dgemm": dgemm,
              "bounds": bounds(counts, triad, dgemm)}
    return print_and_save(result, args.json)


if __name__ == "__main__":
    main()
