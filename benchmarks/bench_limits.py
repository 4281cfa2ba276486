"""The machine's limits and how close the kernel comes to them.

- The issue-port bound of the counted work: the loads, stores and flops of one RK4 step of
  ``cpd_sweep.kernels.integrate``, counted from the code per state variable (below), in vectors
  of the width the compiled kernel uses (read from its assembly: ymm 4 doubles, zmm 8), spread
  over the load, store and floating-point ports and the issue width of the core (``PORTS``,
  per LLVM CPU name), at the clock measured by a dependent chain of additions of known latency.
  No loop can beat it; it ignores latencies, dependences and loop overhead.
- The practical bound of today's loop structure: every short loop of one step (the chain
  pass per channel and rhs call, which also does the RK4 stage work: ``physics.rhs.chain_stage``
  in the modes of ``numerics.rk4``) timed alone, L1-resident and hot, at 81 nodes; their sum
  per state is what the step would cost with nothing else (bit law, history, impacts,
  summaries) and no overlap between loops.
- L1-resident triad ``a[i] = b[i] + s c[i]`` in numba (2 loads, 1 store of 8 B per element)
  and single-thread DGEMM (numpy matmul of 1000 x 1000, a subprocess with one BLAS thread):
  the machine's streaming and flop rates, reported for scale. The triad rate is not a bound of
  the kernel (it mixes loads and stores in one fixed ratio; the kernel's loops do not).

    python benchmarks/bench_limits.py [--json FILE]
"""
from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import time

import numba
import numpy as np

from cpd_sweep.numerics.jit import JIT_FLAGS
from cpd_sweep.numerics.rk4 import RK4_COMBINE, RK4_STAGE, RK4_SUM
from cpd_sweep.physics.rhs import chain_stage

# Loads, stores and flops per node of one chain channel (2 of the 4 n states) in one chain
# pass (physics.rhs.chain_stage), as written (each array element read in the code counts once
# per read; the vectorised loops read x[i] and x[i + 1] as two separate loads). The element
# force stays in a register:
#   f_i = k[i] (x[i+1] - x[i]) + c[i] (xd[i+1] - xd[i])    6 loads, 5 flops
#   a_i = (f_i - f_prev + load[i]) inv_m[i]                2 loads, 3 flops
CHAIN_PER_NODE_CHANNEL = {"loads": 8, "stores": 0, "flops": 8}
# and the RK4 work of the same pass on the node's 2 states (numerics.rk4.rk4_node), by mode
# (the displacement rows of k1 and k2 are the velocities of y and of stage 2, not stored):
#   RK4_STAGE (calls 1, 2)  k's a_i; next = y + h (xd_i, a_i)          2 loads, 3 stores, 4 flops
#   RK4_SUM (call 3)        k1 + 2 (k2 + k); next = y + h k           5 loads, 4 stores, 10 flops
#   RK4_COMBINE (call 4)    y += h (k1 + 2 (k2 + k3) + k)              4 loads, 2 stores, 6 flops
RK4_PER_NODE_CHANNEL = {"stage": {"loads": 2, "stores": 3, "flops": 4},
                        "sum": {"loads": 5, "stores": 4, "flops": 10},
                        "combine": {"loads": 4, "stores": 2, "flops": 6}}
# Per cycle: vector loads, vector stores, vector floating-point operations (add or multiply;
# fastmath is off, so no FMA), fused-domain uops issued; latency of a dependent FP add
# (cycles). From the vendors' optimisation manuals (Intel Sunny Cove / Cypress Cove; AMD
# Zen 4 at 256 bits); "default" is a Skylake-class core.
PORTS = {
    "rocketlake": {"loads": 2, "stores": 1, "fp": 2, "issue": 5, "add_latency": 4},
    "icelake-server": {"loads": 2, "stores": 1, "fp": 2, "issue": 5, "add_latency": 4},
    "znver4": {"loads": 3, "stores": 2, "fp": 4, "issue": 6, "add_latency": 3},
    "default": {"loads": 2, "stores": 1, "fp": 2, "issue": 4, "add_latency": 4},
}

from report import print_and_save  # noqa: E402  (benchmarks/ is on sys.path)


def step_counts() -> dict:
    """Loads, stores, bytes and flops per state variable per RK4 step (4 rhs calls)."""
    per_state = {}
    rk4 = RK4_PER_NODE_CHANNEL
    for key in ("loads", "stores", "flops"):  # a node-channel holds 2 states
        per_state[key] = (4 * CHAIN_PER_NODE_CHANNEL[key] + 2 * rk4["stage"][key]
                          + rk4["sum"][key] + rk4["combine"][key]) / 2.0
    per_state["bytes"] = 8 * (per_state["loads"] + per_state["stores"])
    per_state["note"] = ("O(n) part only; the per-step fixed work (delay lookup x4, history "
                         "record, bit law x4, 3 to 6 sin, summary accumulators) is extra")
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


@numba.njit(**JIT_FLAGS)
def _add_chain(x, y, reps):
    """``reps`` dependent additions (no fastmath: they cannot be reassociated)."""
    for _ in range(reps):
        x = x + y
        x = x + y
        x = x + y
        x = x + y
    return x


def clock_ghz(cpu: str, reps: int = 100_000, repeats: int = 101) -> dict:
    """The core clock from a dependent chain of FP additions of known latency (``PORTS``):
    cycles per ns. The fastest of many short repeats (each well under a scheduler time
    slice; a slowed repeat only lowers the estimate)."""
    _add_chain(0.0, 1e-300, 10)
    best = min(_timed(_add_chain, 0.0, 1e-300, reps) for _ in range(repeats))
    lat = PORTS.get(cpu, PORTS["default"])["add_latency"]
    return {"ghz": 4 * reps * lat / (best * 1e9), "add_latency_cycles": lat}


def _timed(fn, *args):
    start = time.perf_counter()
    fn(*args)
    return time.perf_counter() - start


def vector_width() -> dict:
    """Doubles per vector in the compiled chain pass (the kernel's own inner loop, with the
    kernel's flags, compiled here uncached so that its assembly is at hand): 8 if it uses zmm
    registers at all, 4 if ymm, 2 (xmm) otherwise (the Python wrapper moves its arguments in
    ymm registers whatever the loop uses, so the counts are not compared)."""
    fresh = numba.njit(**dict(JIT_FLAGS, cache=False))(_stage_loop.py_func)
    a = np.zeros(8)
    fresh(*([a] * 13), 1)
    asm = "\n".join(fresh.inspect_asm().values())
    zmm, ymm = len(re.findall(r"%zmm", asm)), len(re.findall(r"%ymm", asm))
    width = 8 if zmm else 4 if ymm else 2
    return {"doubles": width, "zmm_uses": zmm, "ymm_uses": ymm}


def port_bound(counts: dict, cpu: str, width: int, ghz: float) -> dict:
    """ns per state per step if every vector load, store and flop of ``counts`` issued at the
    port limits of ``PORTS[cpu]`` with ``width`` doubles per vector, and which port binds."""
    ports = PORTS.get(cpu, PORTS["default"])
    cycles = {key: counts[key] / (width * ports[key if key != "flops" else "fp"])
              for key in ("loads", "stores", "flops")}
    cycles["issue"] = (counts["loads"] + counts["stores"] + counts["flops"]) / (width
                                                                                * ports["issue"])
    binding = max(cycles, key=cycles.get)
    return {"cpu": cpu if cpu in PORTS else f"{cpu} (as default)", "ports": ports,
            "cycles_per_state": cycles, "binding": binding,
            "ns_per_state_step": cycles[binding] / ghz}


@numba.njit(inline="always", **JIT_FLAGS)
def _passes(mode, x, xd, inv_m, k, c, load, yx, yxd, ax, axd, bx, bxd, nx, reps):
    """``reps`` chain passes of one channel in RK4 ``mode``, flipping the loads' sign; the
    next stage's velocity row is ``bx`` (as in the kernel's sum pass, where k2's
    displacement row is the velocity row it overwrites)."""
    s = 1e-4
    for _ in range(reps):
        chain_stage(x, xd, inv_m, k, c, load, s, -s, load, 0, 0, mode, s, yx, yxd, ax, axd, bx,
                    bxd, nx, bx)
        s = -s
    return ax[0] + yx[0]


# one loop per mode, the mode a constant in each (as at the kernel's call sites)
@numba.njit(**JIT_FLAGS)
def _stage_loop(x, xd, inv_m, k, c, load, yx, yxd, ax, axd, bx, bxd, nx, reps):
    return _passes(RK4_STAGE, x, xd, inv_m, k, c, load, yx, yxd, ax, axd, bx, bxd, nx, reps)


@numba.njit(**JIT_FLAGS)
def _sum_loop(x, xd, inv_m, k, c, load, yx, yxd, ax, axd, bx, bxd, nx, reps):
    return _passes(RK4_SUM, x, xd, inv_m, k, c, load, yx, yxd, ax, axd, bx, bxd, nx, reps)


@numba.njit(**JIT_FLAGS)
def _combine_loop(x, xd, inv_m, k, c, load, yx, yxd, ax, axd, bx, bxd, nx, reps):
    return _passes(RK4_COMBINE, x, xd, inv_m, k, c, load, yx, yxd, ax, axd, bx, bxd, nx, reps)


def isolated_loops(n: int = 81, reps: int = 2_000, repeats: int = 51) -> dict:
    """Each short loop of one RK4 step alone, hot and L1-resident, at ``n`` nodes: ns per call
    (p10 of ``repeats`` short repeats: load slows a repeat, never speeds it) and their sum per
    state per step, 8 chain passes (2 channels x 4 rhs calls: stage, stage, sum, combine): the
    practical bound of the loop structure."""
    rng = np.random.default_rng(0)
    v = [rng.uniform(0.5, 1.5, n) for _ in range(14)]
    cases = {"chain pass, stage (one channel)": _stage_loop,
             "chain pass, sum": _sum_loop, "chain pass, combine": _combine_loop}
    ns = {}
    for name, fn in cases.items():
        args = [a.copy() for a in v[:13]]
        fn(*args, 10)
        runs = [_timed(fn, *args, reps) for _ in range(repeats)]
        ns[name] = float(np.percentile(runs, 10)) / reps * 1e9
    per_step = 2 * (2 * ns["chain pass, stage (one channel)"] + ns["chain pass, sum"]
                    + ns["chain pass, combine"])
    return {"nodes": n, "ns_per_call": ns, "ns_per_step": per_step,
            "ns_per_state_step": per_step / (4 * n)}


def bounds(counts: dict, ports: dict, loops: dict, dgemm: dict) -> dict:
    """The two bounds in ns per state per step: the port count (no loop beats it) and the
    sum of the isolated loops (the practical bound of today's loops); the DGEMM flop rate's
    bound for scale."""
    return {"port_bound_ns_per_state_step": ports["ns_per_state_step"],
            "port_binding": ports["binding"],
            "loops_bound_ns_per_state_step": loops["ns_per_state_step"],
            "flop_rate_bound_ns_per_state_step": counts["flops"] / dgemm["flops_per_s"] * 1e9}


def limits() -> dict:
    """Every measurement of this module (the run suite's "limits" section)."""
    import llvmlite.binding as llvm
    cpu = llvm.get_host_cpu_name()
    counts, triad, dgemm = step_counts(), triad_bandwidth(), dgemm_rate()
    width, clock = vector_width(), clock_ghz(cpu)
    ports = port_bound(counts, cpu, width["doubles"], clock["ghz"])
    loops = isolated_loops()
    return {"counts": counts, "triad": triad, "dgemm": dgemm, "vector": width,
            "clock": clock, "ports": ports, "loops": loops,
            "bounds": bounds(counts, ports, loops, dgemm)}


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    return print_and_save(limits(), args.json)


if __name__ == "__main__":
    main()
