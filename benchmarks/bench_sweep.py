"""Sweep throughput: points per second on 1 and 2 workers, parallel speed-up, orchestrator overhead.

    python benchmarks/bench_sweep.py [--quick] [--repeats 5] [--t-end 2] [--scheduler distributed]

A fig11-sized grid (Fa 5 x Ft 3 = 15 points, hard rock, 81-node string, dt 1e-4) of short runs
(``--t-end`` simulated seconds each). Measured, as medians over ``--repeats``:

* kernel time: ``run_point`` of every grid point in this process (after a warm-up, with an
  empty stability-limit memo), no dask, no files: the work a sweep cannot avoid;
* for 1 and 2 workers, the sweep's compute phase (first task submitted -> last point in the
  journal) from :func:`cpd_sweep.sweep.engine.execute` at the default chunk size, the one-off
  cluster start (processes, imports, kernel cache load) and the final NetCDF write, reported apart;
* speed-up = compute(1 worker) / compute(2 workers) (target >= 1.8; the ceiling for 15 equal
  points on 2 workers is 15/8 = 1.875);
* overhead per point = (compute(1 worker) - sum of kernel times) / 15, plus the final write
  spread over the points, relative to the mean kernel time (target < 2 %); split into dask +
  journal (compute minus the run_point time measured inside the worker) and the rest;
* the machine's own two-process speed-up (the kernel loop alone, twice at once), which bounds
  the sweep's on a shared or throttled machine.

Prints a markdown table and writes JSON to benchmarks/results/ (git-ignored).
"""
from __future__ import annotations

import argparse
import json
import math
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import sanity  # noqa: E402  (benchmarks/)

SWEEP = """
[sweep]
name = "bench"
description = "fig11-sized grid of short runs (benchmark)"
preset = "hard"
[params]
impact_frequency = 20.0
initial_bit_rotary_speed_perturbation = 0.5
[axes]
axial_impact_amplitude = [0.0, 2.5e3, 5e3, 7.5e3, 10e3]
torsional_impact_amplitude = [0.0, 500.0, 1000.0]
[solver]
dt = 1e-4
t_end = {t_end}
t_transient = {t_transient}
"""


def kernel_times(sweep, repeats: int) -> list:
    """Wall time [s] of ``run_point`` over the whole grid in this process, once per repeat.

    Each repeat starts with an empty stability-limit memo (``stability._CACHE``, private to
    the model: the limit is solved once per distinct string per process), so a repeat does the
    work one fresh worker process does for the grid; no dask, no files.
    """
    from cpd_sweep.config import merged_params
    from cpd_sweep.model import stability
    from cpd_sweep.model.point import run_point
    from cpd_sweep.sweep.tasks import single_threaded_blas, warm_up
    params = [merged_params(sweep.preset, sweep.grid.overrides(i)) for i in range(sweep.grid.size)]
    out = []
    with single_threaded_blas:  # as in the workers
        warm_up()
        for _ in range(repeats):
            getattr(stability, "_CACHE", {}).clear()
            start = time.perf_counter()
            for p in params:
                run_point(p, sweep.solver, sweep.output.kernel_output)
            out.append(time.perf_counter() - start)
    return out


def machine_ceiling(t_end: float) -> float:
    """Speed-up the machine itself gives two processes: the same in-process kernel loop run
    alone, then twice at once (fresh processes). On a shared or throttled machine this is
    below 2, and no orchestrator can beat it."""
    code = ("import sys, time; sys.path.insert(0, %r); import bench_sweep as b; "
            "from cpd_sweep.sweep.sweepfile import parse_sweep;"
            "s = parse_sweep(b.SWEEP.format(t_end=%r, t_transient=%r)); "
            "print(b.kernel_times(s, 1)[0])") % (str(Path(__file__).parent), t_end, t_end / 2)

    def launch(n):
        procs = [subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE,
                                  text=True) for _ in range(n)]
        return [float(p.communicate()[0].split()[-1]) for p in procs]

    solo = launch(1)[0]
    return 2.0 * solo / max(launch(2))


def sweep_timings(sweep, workers: int, scheduler: str) -> dict:
    from cpd_sweep.sweep.engine import execute
    time.sleep(1.0)  # let the previous cluster's processes finish exiting: they would compete
    with tempfile.TemporaryDirectory() as tmp:
        return execute(sweep, Path(tmp) / "bench.nc", scheduler=scheduler, workers=workers,
                       quiet=True).timings


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="1 repeat (< 60 s in all)")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--t-end", type=float, default=2.0, help="simulated seconds per point")
    ap.add_argument("--scheduler", default="distributed")
    ap.add_argument("--json", default=None, help="default benchmarks/results/bench_sweep.json")
    args = ap.parse_args(argv)
    if args.quick:
        args.repeats = 1
    from cpd_sweep.sweep.engine import execute
    from cpd_sweep.sweep.sweepfile import parse_sweep
    sweep = parse_sweep(SWEEP.format(t_end=args.t_end, t_transient=args.t_end / 2))
    n = sweep.grid.size
    with tempfile.TemporaryDirectory() as tmp:  # first use of netCDF4, dask: not timed
        execute(sweep, Path(tmp) / "warm.nc", scheduler="synchronous", quiet=True)
    # Interleaved repeats: on a shared machine the load drifts, and each quantity is compared
    # with the others measured at about the same time; medians over the repeats.
    reps = []
    for _ in range(args.repeats):
        k = kernel_times(sweep, 1)[0]
        one, two = (sweep_timings(sweep, w, args.scheduler) for w in (1, 2))
        reps.append({"kernel_sum": k, "one": one, "two": two,
                     "ceiling": machine_ceiling(args.t_end),
                     "speedup": one["compute"] / two["compute"],
                     "overhead": (one["compute"] - k) / k,
                     "overhead_write": (one["compute"] + one["write"] - k) / k,
                     "dask_journal": (one["compute"] - one["kernel_in_workers"]) / k})
    med = {key: statistics.median(r[key] for r in reps)
           for key in ("kernel_sum", "ceiling", "speedup", "overhead", "overhead_write",
                       "dask_journal")}
    rows = {w: {key: statistics.median(r[name][key] for r in reps) for key in reps[0][name]}
            for w, name in ((1, "one"), (2, "two"))}
    result = {
        "machine": f"{platform.node()} {platform.processor() or platform.machine()}, "
                   f"{os.cpu_count()} CPUs", "python": sys.version.split()[0],
        "scheduler": args.scheduler, "points": n, "t_end_s": args.t_end,
        "repeats": args.repeats, "medians": med, "sweeps": {str(w): r for w, r in rows.items()},
        "per_repeat": reps,
    }
    ceiling = n / math.ceil(n / 2)  # 15 equal points on 2 workers: 15/8
    flags = {"repeats": sanity.too_few_repeats(args.repeats),
             "speedup": sanity.first(sanity.above_ceiling(med["speedup"], ceiling),
                                     sanity.above_ceiling(med["speedup"], med["ceiling"] or None,
                                                          "speed-up over the machine's")),
             "overhead": sanity.negative(med["overhead"]),
             "overhead_write": sanity.negative(med["overhead_write"], "overhead with the write"),
             "dask_journal": sanity.negative(med["dask_journal"], "dask + journal overhead")}
    result["flags"] = {k: v for k, v in flags.items() if v}
    k_mean = med["kernel_sum"] / n
    reps_text = (f"medians of {args.repeats} interleaved repeats" if not flags["repeats"]
                 else f"FLAGGED: {flags['repeats']}")
    print(f"fig11-sized grid: {n} points x {args.t_end:g} s simulated, 81 nodes, dt 1e-4; "
          f"scheduler {args.scheduler}; {reps_text}")
    print(f"kernel (run_point in-process): {k_mean * 1e3:.1f} ms per point")
    print("| workers | chunk | compute s | points/s | cluster start s | final write s |")
    print("|---|---|---|---|---|---|")
    for w, r in rows.items():
        print(f"| {w} | {r['chunk_size']} | {r['compute']:.3f} | {n / r['compute']:.2f} | "
              f"{r['cluster_start']:.2f} | {r['write']:.3f} |")

    def shown(key, text):
        return f"FLAGGED ({flags[key]})" if flags[key] else text

    speedup = shown("speedup", f"{med['speedup']:.3f}x")
    print(f"\nspeed-up on 2 workers: {speedup} "
          f"(target >= 1.8; ceiling {n}/{math.ceil(n / 2)} = {ceiling:.3f} for {n} equal points; "
          f"two plain processes on this machine: {med['ceiling']:.2f}x)")
    print("orchestrator overhead (1 worker, compute vs in-process run_point): "
          + shown("overhead", f"{100 * med['overhead']:.2f} %") + ", with the final write "
          + shown("overhead_write", f"{100 * med['overhead_write']:.2f} %")
          + " (target < 2 %); of it dask + journal (compute vs run_point inside the worker): "
          + shown("dask_journal", f"{100 * med['dask_journal']:.2f} %"))
    path = Path(args.json or Path(__file__).parent / "results" / "bench_sweep.json")
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(result, indent=2))
    print(f"-> {path}")
    return result


if __name__ == "__main__":
    main()
