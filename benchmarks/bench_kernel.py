"""Kernel speed: steps per second and nanoseconds per state variable per step for the full
model (bit-rock law, delay, impacts) at 81, 161 and 321 nodes; compile time cold and cached.

    python benchmarks/bench_kernel.py [--repeats 5] [--steps 100000] [--json FILE]

Times only the njit integration call (the chain and history are prepared before the clock
starts) and reports the median of the repeats. Compile times are measured in fresh processes:
"cold" with an empty numba cache directory, "cached" with the cache the cold run left.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

CASE = {"axial_impact_amplitude": 5e3, "torsional_impact_amplitude": 1000.0,
        "impact_frequency": 20.0, "intrinsic_specific_energy": 120e6, "contact_stress": 120e6,
        "bit_mass": 3416.0, "bit_inertia": 13.8}  # heavy bit: bounded chatter, every switch used
ELEMENT_LENGTHS = {81: 25.0, 161: 12.5, 321: 6.25}


def prepared_run(n_nodes: int, n_steps: int, dt: float = 1e-4):
    """Everything the kernel needs, allocated; returns a zero-argument callable."""
    from cpd_sweep import kernels
    from cpd_sweep.chain import build_chain
    from cpd_sweep.model import Output, Solver, chain_table, initial_state, run_record
    from cpd_sweep.metrics import SUMMARY_NAMES
    from cpd_sweep.numerics.accumulate import N_ACC
    from cpd_sweep.numerics.history import history_init, ring_size
    from cpd_sweep.params import make_params
    from cpd_sweep.physics.layout import N_DIAG, N_TRACES
    import math

    p = make_params(dict(CASE, element_length=ELEMENT_LENGTHS[n_nodes]))
    chain = build_chain(p)
    assert chain.n_nodes == n_nodes
    solver = Solver(dt=dt, t_end=n_steps * dt)
    rec = run_record(p, dt, solver, Output(stride=0))
    tab = chain_table(p, chain)
    n = chain.n_nodes

    def run():
        y, (th_ref, u_ref, du, t_ref, dtd) = initial_state(p, chain)
        dphi = p.rotary_speed * dt
        hist = np.zeros((4, ring_size(2 * 2 * math.pi / p.blade_count, dphi)))
        meta = np.zeros(4)
        history_init(hist, meta, dphi, y[3 * n - 1], th_ref, u_ref, du, t_ref, dtd)
        work = np.zeros((6, max(4 * n, n + N_DIAG)))
        trace = np.zeros((N_TRACES, 0))
        summary = np.zeros(len(SUMMARY_NAMES))
        start = time.perf_counter()
        status = kernels.integrate(rec[0], tab, y, hist, meta, work, trace, np.zeros(N_ACC),
                                   summary)
        elapsed = time.perf_counter() - start
        assert status == 0
        return elapsed

    return run


def compile_time(cache_dir: str) -> float:
    code = ("import time; t = time.perf_counter(); import sys; sys.path.insert(0, 'benchmarks');"
            "from bench_kernel import prepared_run; prepared_run(81, 10)();"
            "print(time.perf_counter() - t)")
    env = dict(os.environ, NUMBA_CACHE_DIR=cache_dir)
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                         check=True)
    return float(out.stdout.strip().splitlines()[-1])


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--steps", type=int, default=100_000)
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as cache:
        cold = compile_time(cache)
        cached = compile_time(cache)
    rows = []
    for n_nodes in ELEMENT_LENGTHS:
        run = prepared_run(n_nodes, args.steps)
        run()  # compile / load and warm up
        times = [run() for _ in range(args.repeats)]
        med = statistics.median(times)
        rows.append({"nodes": n_nodes, "states": 4 * n_nodes, "steps": args.steps,
                     "median_s": med, "steps_per_s": args.steps / med,
                     "ns_per_state_step": med / (args.steps * 4 * n_nodes) * 1e9,
                     "min_s": min(times), "max_s": max(times)})
    result = {"compile_cold_s": cold, "compile_cached_s": cached, "runs": rows}
    print(f"import + compile, cold cache: {cold:.2f} s; cached: {cached:.2f} s "
          "(fresh processes, includes imports)")
    print("| nodes | states | steps/s | ns/state/step (median of %d) | min..max s |" % args.repeats)
    print("|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['nodes']} | {r['states']} | {r['steps_per_s']:.3g} | "
              f"{r['ns_per_state_step']:.2f} | {r['min_s']:.3f}..{r['max_s']:.3f} |")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(result, fh, indent=2)
    return result


if __name__ == "__main__":
    main()
