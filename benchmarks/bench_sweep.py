"""Short sweeps: orchestrator overhead against the in-process run, and the 2-worker speed-up.

    python benchmarks/bench_sweep.py [--quick] [--repeats 5] [--t-end 2 --t-end 60]
                                     [--schedulers threads,distributed,processes]

A fig11-sized grid (Fa 5 x Ft 3 = 15 points, hard rock, 81-node string, dt 1e-4) of short runs
(``--t-end`` simulated seconds each). In every repeat, interleaved (the shared machine's load
drifts; each quantity is compared with the others measured at about the same time), medians
over the repeats:

* kernel: ``run_point`` of every grid point in this process (after a warm-up, with an empty
  stability-limit memo, as a fresh sweep), no dask, no files: the work a sweep cannot avoid;
  wall time and CPU time;
* for each scheduler on 1 and 2 workers, the whole :func:`cpd_sweep.sweep.engine.execute`
  (argument checks, lock, journal, warm-up, the stability limits, the fan-out, the final
  NetCDF write, the journal removed), wall and CPU time (this process and its children);
* overhead = sweep on 1 worker / kernel - 1, **including the final write** (targets: < 5 %
  at 2 s, < 1 % at 60 s), by wall time and by CPU time (less sensitive to the load), and
  without a LocalCluster's start (reported apart); its breakdown by phase;
* speed-up = compute phase (first task submitted -> last point in the journal) on 1 worker /
  on 2 workers (target >= 1.85; the ceiling for 15 equal points on 2 workers is 15/8 = 1.875,
  and the machine's own two-process speed-up, measured, bounds it on a shared machine);
* the parts: the journal's cost per point and per fsync, the NetCDF write per variable
  (xarray's ``to_netcdf`` and ``io.to_netcdf4``).

Every figure goes through ``sanity.py`` (a speed-up above a ceiling, a negative overhead, a
"median" of fewer than 3 repeats are flagged, not printed). ``--quick`` (CI): the default
scheduler only, at 2 s, 3 repeats, no parts. Prints markdown and writes JSON
(benchmarks/results/).
"""
from __future__ import annotations

import argparse
import json
import math
import os
import platform
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import sanity  # noqa: E402  (benchmarks/)
import sweep_parts  # noqa: E402  (benchmarks/)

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
TARGETS = {2.0: 0.05, 60.0: 0.01}  # overhead with the final write, by simulated seconds
TARGET_SPEEDUP = 1.85


def cpu_seconds() -> float:
    """User + system CPU time of this process and of its finished children [s]."""
    own, kids = (resource.getrusage(w) for w in (resource.RUSAGE_SELF,
                                                  resource.RUSAGE_CHILDREN))
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


def bench_sweep(t_end: float):
    from cpd_sweep.sweep.sweepfile import parse_sweep
    return parse_sweep(SWEEP.format(t_end=t_end, t_transient=t_end / 2))


def kernel_run(sweep) -> dict:
    """Wall and CPU time [s] of ``run_point`` over the whole grid in this process.

    Starts with an empty stability-limit memo (``stability._CACHE``, private to the model: the
    limit is solved once per distinct string per process), so it does the work a fresh sweep
    does for the grid; no dask, no files.
    """
    from cpd_sweep.config import merged_params
    from cpd_sweep.model import stability
    from cpd_sweep.model.point import run_point
    from cpd_sweep.sweep.tasks import single_threaded_blas, warm_up
    params = [merged_params(sweep.preset, sweep.grid.overrides(i))
              for i in range(sweep.grid.size)]
    with single_threaded_blas:  # as in the workers
        warm_up()
        getattr(stability, "_CACHE", {}).clear()
        c0, t0 = cpu_seconds(), time.perf_counter()
        for p in params:
            run_point(p, sweep.solver, sweep.output.kernel_output)
        return {"wall": time.perf_counter() - t0, "cpu": cpu_seconds() - c0}


def sweep_run(sweep, scheduler: str, workers: int) -> dict:
    """One :func:`execute` into a temporary folder: its timings, wall and CPU time [s]."""
    from cpd_sweep.model import stability
    from cpd_sweep.sweep.engine import execute
    if scheduler in ("distributed", "processes"):
        time.sleep(1.0)  # the previous pool's processes finish exiting: they would compete
    getattr(stability, "_CACHE", {}).clear()  # the driver solves the limits, as a fresh one
    with tempfile.TemporaryDirectory() as tmp:
        c0, t0 = cpu_seconds(), time.perf_counter()
        t = execute(sweep, Path(tmp) / "bench.nc", scheduler=scheduler, workers=workers,
                    quiet=True).timings
        wall, cpu = time.perf_counter() - t0, cpu_seconds() - c0
    keep = ("setup", "scheduler_start", "warm_up", "limits", "cluster_start", "compute",
            "cluster_stop", "write", "kernel_in_workers", "chunk_size")
    # (.get: an older checkout, measured with PYTHONPATH, times fewer phases)
    return {**{k: t.get(k, 0.0) for k in keep}, "wall": wall, "cpu": cpu}


def machine_ceiling(t_end: float) -> float:
    """Speed-up the machine itself gives two processes: the same in-process kernel loop run
    alone, then twice at once (fresh processes). On a shared or throttled machine this is
    below 2, and no orchestrator can beat it."""
    code = ("import sys; sys.path.insert(0, %r); import bench_sweep as b; "
            "print(b.kernel_run(b.bench_sweep(%r))['wall'])") % (str(Path(__file__).parent),
                                                                  t_end)

    def launch(n):
        procs = [subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE,
                                  text=True) for _ in range(n)]
        return [float(p.communicate()[0].split()[-1]) for p in procs]

    solo = launch(1)[0]
    return 2.0 * solo / max(launch(2))


def measure(t_end: float, schedulers: list, repeats: int) -> dict:
    """Interleaved repeats at one run length; medians and the derived figures."""
    from cpd_sweep.sweep.engine import execute
    sweep = bench_sweep(t_end)
    with tempfile.TemporaryDirectory() as tmp:  # first use of netCDF4, dask, each pool
        for s in schedulers:
            execute(bench_sweep(0.2), Path(tmp) / f"warm_{s}.nc", scheduler=s, workers=1,
                    quiet=True)
    reps = []
    for _ in range(repeats):
        rep = {"kernel": kernel_run(sweep)}
        for s in schedulers:
            for w in (1, 2):
                rep[f"{s}/{w}"] = sweep_run(sweep, s, w)
        reps.append(rep)
    med = {name: {k: statistics.median(r[name][k] for r in reps) for k in reps[0][name]}
           for name in reps[0]}
    k = med["kernel"]
    n = sweep.grid.size
    out = {"t_end_s": t_end, "points": n, "repeats": repeats, "medians": med, "by": {}}
    for s in schedulers:
        one, two = med[f"{s}/1"], med[f"{s}/2"]
        ratios = {  # per repeat, then the median: the load drifts between repeats
            "overhead": [r[f"{s}/1"]["wall"] / r["kernel"]["wall"] - 1 for r in reps],
            "overhead_cpu": [r[f"{s}/1"]["cpu"] / r["kernel"]["cpu"] - 1 for r in reps],
            "overhead_no_start": [(r[f"{s}/1"]["wall"] - r[f"{s}/1"]["scheduler_start"])
                                  / r["kernel"]["wall"] - 1 for r in reps],
            "speedup": [r[f"{s}/1"]["compute"] / r[f"{s}/2"]["compute"] for r in reps],
            "speedup_end_to_end": [(r[f"{s}/1"]["wall"] - r[f"{s}/1"]["scheduler_start"])
                                   / (r[f"{s}/2"]["wall"] - r[f"{s}/2"]["scheduler_start"])
                                   for r in reps]}
        fig = {key: statistics.median(v) for key, v in ratios.items()}
        fig["breakdown_ms"] = breakdown(one, k["wall"])
        fig["one"], fig["two"] = one, two
        out["by"][s] = fig
    return out


def breakdown(one: dict, kernel_wall: float) -> dict:
    """Where the 1-worker sweep's wall time beyond the in-process kernel goes [ms]: set-up
    (checks, lock, journal, provenance; less a cluster's start), the cluster's start, the
    warm-up, the stability limits solved in the driver, the fan-out (compute phase minus
    ``run_point`` inside the workers), ``run_point`` in the sweep minus the in-process kernel
    (which includes its one stability limit), the final write, and the rest (teardown)."""
    parts = {"setup": one["setup"] - one["scheduler_start"],
             "scheduler_start": one["scheduler_start"], "warm_up": one["warm_up"],
             "limits": one["limits"], "fan_out": one["compute"] - one["kernel_in_workers"],
             "run_point_vs_in_process": one["kernel_in_workers"] - kernel_wall,
             "final_write": one["write"]}
    parts["rest"] = one["wall"] - kernel_wall - sum(parts.values())
    return {k: 1e3 * v for k, v in parts.items()}


def flags_for(res: dict, ceiling: float | None) -> dict:
    """The figures of one run length that cannot be right (``sanity.py``)."""
    n = res["points"]
    arithmetic = n / math.ceil(n / 2)
    out = {"repeats": sanity.too_few_repeats(res["repeats"])}
    for s, fig in res["by"].items():
        out[f"{s}/speedup"] = sanity.first(
            sanity.above_ceiling(fig["speedup"], arithmetic),
            sanity.above_ceiling(fig["speedup"], ceiling, "speed-up over the machine's"))
        for key in ("overhead", "overhead_cpu", "overhead_no_start"):
            out[f"{s}/{key}"] = sanity.negative(fig[key], key.replace("_", " "))
    return {k: v for k, v in out.items() if v}


def report(res: dict) -> list:
    """Markdown lines of one run length."""
    t_end, n, flags = res["t_end_s"], res["points"], res["flags"]
    k = res["medians"]["kernel"]
    target = TARGETS.get(t_end)
    reps = (f"medians of {res['repeats']} interleaved repeats" if "repeats" not in flags
            else f"FLAGGED: {flags['repeats']}")
    lines = [f"### {n} points x {t_end:g} s simulated (81 nodes, dt 1e-4): {reps}; load "
             f"average {res['load'][0]:.1f} before, {res['load'][1]:.1f} after", "",
             f"kernel (run_point in-process): {k['wall'] * 1e3:.1f} ms wall, {k['cpu'] * 1e3:.1f}"
             f" ms CPU for the grid ({k['wall'] / n * 1e3:.2f} ms per point); two plain "
             f"processes on this machine: {res['ceiling']:.2f}x", "",
             "| scheduler | overhead, 1 worker, with the write (wall) | (CPU) | without the "
             "cluster start | cluster start s | speed-up, 2 workers (compute) | end to end | "
             "chunk 1 / 2 workers |", "|---|---|---|---|---|---|---|---|"]

    def shown(key, text):
        return f"FLAGGED ({flags[key]})" if key in flags else text

    for s, fig in res["by"].items():
        lines.append(
            f"| {s} | " + shown(f"{s}/overhead", f"{100 * fig['overhead']:.1f} %") + " | "
            + shown(f"{s}/overhead_cpu", f"{100 * fig['overhead_cpu']:.1f} %") + " | "
            + shown(f"{s}/overhead_no_start", f"{100 * fig['overhead_no_start']:.1f} %")
            + f" | {fig['one']['scheduler_start']:.2f} | "
            + shown(f"{s}/speedup", f"{fig['speedup']:.3f}x") + f" | "
            f"{fig['speedup_end_to_end']:.3f}x | {fig['one']['chunk_size']:.0f} / "
            f"{fig['two']['chunk_size']:.0f} |")
    lines += ["", f"Targets: overhead < {100 * target:g} % with the write; " if target else "",
              f"speed-up >= {TARGET_SPEEDUP} (ceiling {n}/{math.ceil(n / 2)} = "
              f"{n / math.ceil(n / 2):.3f})", "",
              "Breakdown, 1 worker, ms of wall time beyond the in-process kernel (medians):", "",
              "| scheduler | " + " | ".join(next(iter(res["by"].values()))["breakdown_ms"])
              + " |", "|---" * (1 + len(next(iter(res["by"].values()))["breakdown_ms"])) + "|"]
    for s, fig in res["by"].items():
        lines.append(f"| {s} | " + " | ".join(f"{v:.1f}" for v in fig["breakdown_ms"].values())
                     + " |")
    return lines


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true",
                    help="CI: the default scheduler at 2 s, 3 repeats, no parts (under 60 s)")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--t-end", type=float, action="append",
                    help="simulated seconds per point (repeatable; default 2 and 60)")
    ap.add_argument("--schedulers", default=None,
                    help="comma-separated; default threads,distributed,processes "
                         "(--quick: the default scheduler)")
    ap.add_argument("--json", default=None, help="default benchmarks/results/bench_sweep.json")
    args = ap.parse_args(argv)
    from cpd_sweep.sweep.sweepfile import Compute
    if args.quick:
        args.repeats, args.t_end = 3, args.t_end or [2.0]
    schedulers = (args.schedulers.split(",") if args.schedulers else [Compute.scheduler]
                  if args.quick else ["threads", "distributed", "processes"])
    result = {"machine": f"{platform.node()} {platform.processor() or platform.machine()}, "
                         f"{os.cpu_count()} CPUs", "python": sys.version.split()[0],
              "default_scheduler": Compute.scheduler, "runs": [], "flags": {}}
    lines = [f"Short sweeps (benchmarks/bench_sweep.py{' --quick' if args.quick else ''}), "
             f"default scheduler {Compute.scheduler}", ""]
    for t_end in args.t_end or [2.0, 60.0]:
        load = os.getloadavg()[0]
        res = measure(t_end, schedulers, args.repeats)
        res["ceiling"] = machine_ceiling(t_end)
        res["load"] = (load, os.getloadavg()[0])
        res["flags"] = flags_for(res, res["ceiling"])
        result["flags"].update({f"{t_end:g}s/{k}": v for k, v in res["flags"].items()})
        result["runs"].append(res)
        lines += report(res) + [""]
    if not args.quick:  # (CI's budget for this script is 90 s)
        parts = sweep_parts.measure(bench_sweep(2.0), 9)
        result["parts"] = parts
        lines += sweep_parts.report(parts)
    print("\n".join(lines))
    path = Path(args.json or Path(__file__).parent / "results" / "bench_sweep.json")
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(result, indent=2, default=str))
    print(f"-> {path}")
    return result


if __name__ == "__main__":
    main()
