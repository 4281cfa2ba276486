"""Kernel speed: steps per second and nanoseconds per state variable per step for the full
model (bit-rock law, delay, impacts) at 81, 161 and 321 nodes; compile time cold and cached.

    python benchmarks/bench_kernel.py [--repeats 7] [--steps 100000] [--json FILE]

Times only the njit integration call (the chain and history are prepared before the clock
starts). The sizes are timed round-robin, one call each per round, and the median of the
rounds is reported, so that the noise of a shared machine falls on every size alike. Compile
times are measured in fresh processes: "cold" with an empty numba cache directory, "cached"
with the cache the cold run left; both include the imports.
"""
from __future__ import annotations

import argparse
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))

CASE = {"axial_impact_amplitude": 5e3, "torsional_impact_amplitude": 1000.0,
        "impact_frequency": 20.0, "intrinsic_specific_energy": 120e6, "contact_stress": 120e6,
        "bit_mass": 3416.0, "bit_inertia": 13.8}
# heavy bit, bounded chatter: the contact switch H(v_b) fires (v_b < 0 up to 2 % of the time);
# the bit never sticks (omega_b >= 11 rad/s) and the depth of cut stays positive.
ELEMENT_LENGTHS = {41: 50.0, 81: 25.0, 161: 12.5, 321: 6.25, 641: 3.125}
# n_nodes = 1: the CASE's bit alone on the top-drive springs (a lumped one-node string), so
# that the time per step is the fixed part (bit law, delay history, impacts, summaries, loop)
ONE_NODE = {"lumped": {"node_mass": [CASE["bit_mass"]], "node_inertia": [CASE["bit_inertia"]],
                       "element_axial_stiffness": [], "element_torsional_stiffness": []}}
SIZES = (81, 161, 321)

from report import save_json  # noqa: E402  (benchmarks/ is on sys.path)


def prepared_run(n_nodes: int, n_steps: int, dt: float = 1e-4, case: dict | None = None,
                 stride: int = 0):
    """Everything the kernel needs, allocated; returns a zero-argument callable that runs the
    kernel from the initial state and returns the seconds of the kernel call alone. With
    ``stride > 0`` the traces of the last call are left in ``run.traces``; its inputs, as the
    run left them, in ``run.inputs``."""
    from cpd_sweep import kernels
    from cpd_sweep.model.chain import build_chain
    from cpd_sweep.model.initial import initial_state
    from cpd_sweep.model.metrics import SUMMARY_NAMES
    from cpd_sweep.model.params import make_params
    from cpd_sweep.model.point import chain_table, run_record
    from cpd_sweep.model.solver import Output, Solver
    from cpd_sweep.numerics.accumulate import acc_length
    from cpd_sweep.numerics.slow import slow_samples
    from cpd_sweep.numerics.history import history_init, ring_size
    from cpd_sweep.physics.layout import N_DIAG, N_TRACES

    base = CASE if case is None else case
    p = make_params(dict(base, **ONE_NODE) if n_nodes == 1 else
                    dict(base, element_length=ELEMENT_LENGTHS[n_nodes]))
    chain = build_chain(p)
    assert chain.n_nodes == n_nodes
    solver = Solver(dt=dt, t_end=n_steps * dt)
    rec = run_record(p, dt, solver, Output(stride=stride))
    rec.n_steps[0] = n_steps
    tab = chain_table(p, chain)
    n = chain.n_nodes
    n_out = n_steps // stride + 1 if stride > 0 else 0

    def run():
        y, (th_ref, u_ref, du, t_ref, dtd) = initial_state(p, chain)
        dphi = p.rotary_speed * dt
        hist = np.zeros((4, ring_size(2 * 2 * math.pi / p.blade_count, dphi)))
        meta = np.zeros(4)
        history_init(hist, meta, dphi, y[3 * n - 1], th_ref, u_ref, du, t_ref, dtd)
        # a checkout before kernels.work_shape: its shape then (ab_kernel.py runs old ones)
        shape = getattr(kernels, "work_shape", lambda n: (6, max(4 * n, n + N_DIAG)))
        work = np.zeros(shape(n))
        trace = np.zeros((N_TRACES, n_out))
        summary = np.zeros(len(SUMMARY_NAMES))
        acc = np.zeros(acc_length(slow_samples(rec.omega_impact[0], rec.Fa[0], rec.Ft[0], dt)))
        start = time.perf_counter()
        status = kernels.integrate(rec[0], tab, y, hist, meta, work, trace, acc, summary, 0,
                                   int(rec.n_steps[0]) + 1)
        elapsed = time.perf_counter() - start
        assert status == 0
        run.traces = trace
        run.inputs = {"rec": rec[0], "tab": tab, "y": y, "hist": hist, "meta": meta,
                      "acc": acc}  # the state the run left (benchmarks/profile_parts.py)
        return elapsed

    return run


def compile_time(cache_dir: str) -> float:
    """Seconds for a fresh process to import the package and run 10 steps at 81 nodes."""
    code = ("import time; t = time.perf_counter(); import sys; sys.path.insert(0, %r);"
            "from bench_kernel import prepared_run; prepared_run(81, 10)();"
            "print(time.perf_counter() - t)" % HERE)
    env = dict(os.environ, NUMBA_CACHE_DIR=cache_dir)
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                         check=True)
    return float(out.stdout.strip().splitlines()[-1])


def compile_times() -> dict:
    """Cold (empty cache) and cached compile + import times, in fresh processes."""
    with tempfile.TemporaryDirectory() as cache:
        cold = compile_time(cache)
        cached = compile_time(cache)
    return {"compile_cold_s": cold, "compile_cached_s": cached}


def measure(sizes=SIZES, steps: int = 100_000, repeats: int = 7) -> list[dict]:
    """Round-robin timing of the kernel at each size; one row per size (medians)."""
    runs = {n: prepared_run(n, steps) for n in sizes}
    for run in runs.values():
        run()  # compile / load and warm up
    times = {n: [] for n in sizes}
    for _ in range(repeats):
        for n, run in runs.items():
            times[n].append(run())
    rows = []
    for n in sizes:
        med = statistics.median(times[n])
        rows.append({"nodes": n, "states": 4 * n, "steps": steps, "repeats": repeats,
                     "median_s": med, "steps_per_s": steps / med,
                     "ns_per_step": med / steps * 1e9,
                     "ns_per_state_step": med / (steps * 4 * n) * 1e9,
                     "min_s": min(times[n]), "max_s": max(times[n])})
    return rows


def linear_fit(rows: list[dict], max_nodes: int = 161) -> dict:
    """Least-squares ``ns per step = a + b nodes`` over the sizes whose working set fits in
    L1 (``<= max_nodes``; about 40 KiB at 161 nodes): ``a`` is the per-step fixed cost (bit
    law, delay history, impacts, summaries), ``b`` the cost per node (4 states)."""
    rows = [r for r in rows if r["nodes"] <= max_nodes]
    x = np.array([r["nodes"] for r in rows], float)
    y = np.array([r["ns_per_step"] for r in rows])
    b, a = np.polyfit(x, y, 1)
    return {"sizes": [r["nodes"] for r in rows], "fixed_ns_per_step": float(a),
            "ns_per_node_step": float(b), "ns_per_state_step_marginal": float(b / 4)}


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--steps", type=int, default=100_000)
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    result = compile_times()
    result["runs"] = measure(SIZES, args.steps, args.repeats)
    result["fit"] = linear_fit(result["runs"])
    print(f"import + compile, cold cache: {result['compile_cold_s']:.2f} s; cached: "
          f"{result['compile_cached_s']:.2f} s (fresh processes, includes imports)")
    print("| nodes | states | steps/s | ns/state/step (median of %d) | min..max s |"
          % args.repeats)
    print("|---|---|---|---|---|")
    for r in result["runs"]:
        print(f"| {r['nodes']} | {r['states']} | {r['steps_per_s']:.3g} | "
              f"{r['ns_per_state_step']:.2f} | {r['min_s']:.3f}..{r['max_s']:.3f} |")
    save_json(result, args.json)
    return result


if __name__ == "__main__":
    main()
