"""Do two threads of ``run_point`` scale like two processes? One check, interleaved per round.

    python benchmarks/threads_vs_processes.py [--t-end 10] [--rounds 4]

The bench sweep's 15 points (``sweep_timing.SWEEP``) run in each round three ways, back to
back: all in this process's main thread; split over two threads of one pool (the ``threads``
scheduler's situation: the kernels release the GIL); split over two processes. The speed-up of
each against the first, in the same round, says whether the second core is there at all (both
low) or the threads lose something the processes do not (threads low, processes high). Wall
times [s].
"""
from __future__ import annotations

import argparse
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from sweep_timing import bench_sweep  # noqa: E402  (benchmarks/)

T_END = [10.0]  # set by main() before the pool's processes start (fork)


def run_points(indices) -> float:
    """Wall time [s] of ``run_point`` over the grid points ``indices`` in this thread."""
    from cpd_sweep.config import merged_params
    from cpd_sweep.model.point import run_point
    sweep = bench_sweep(T_END[0])
    params = [merged_params(sweep.preset, sweep.grid.overrides(i)) for i in indices]
    start = time.perf_counter()
    for p in params:
        run_point(p, sweep.solver, sweep.output.kernel_output)
    return time.perf_counter() - start


def main(argv=None) -> list:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--t-end", type=float, default=10.0, help="simulated s per point")
    ap.add_argument("--rounds", type=int, default=4)
    args = ap.parse_args(argv)
    T_END[0] = args.t_end
    n = bench_sweep(args.t_end).grid.size
    halves = [list(range(0, n, 2)), list(range(1, n, 2))]
    threads, processes = ThreadPoolExecutor(2), ProcessPoolExecutor(2)
    run_points([0])  # compile or load the kernels; and in each process
    list(processes.map(run_points, [[0], [1]]))
    rows = []
    print(f"{n} points x {args.t_end:g} s; load average {os.getloadavg()[0]:.1f}")
    print("| round | one thread s | two threads s (x) | two processes s (x) |")
    print("|---|---|---|---|")
    for k in range(args.rounds):
        t0 = time.perf_counter()
        run_points(range(n))
        one = time.perf_counter() - t0
        t0 = time.perf_counter()
        [f.result() for f in [threads.submit(run_points, h) for h in halves]]
        two_threads = time.perf_counter() - t0
        t0 = time.perf_counter()
        list(processes.map(run_points, halves))
        two_processes = time.perf_counter() - t0
        rows.append((one, two_threads, two_processes))
        print(f"| {k + 1} | {one:.3f} | {two_threads:.3f} ({one / two_threads:.2f}x) | "
              f"{two_processes:.3f} ({one / two_processes:.2f}x) |", flush=True)
    print(f"load average after {os.getloadavg()[0]:.1f}")
    return rows


if __name__ == "__main__":
    main()
