"""Stability roots against the time-domain run they replace (issue 12).

- ``stability_roots`` of the 81-node `paper` string per point, over a row of rotary speeds (the
  chain's eigen-decomposition is remembered per chain, as in a map), median ms; the first point
  (cold: the chain's eigenproblem solved) apart; the parts: collocation eigenproblem, Newton,
  the two argument-principle counts.
- The time-domain alternative: a run of the same string at the figure sweeps' dt = 1e-4 s,
  timed over ``--sim-seconds`` and scaled to the 600 s per point the figure sweeps run.
- A 50 x 50 map, extrapolated from the per-point median on 2 processes.

    python benchmarks/bench_roots.py [--sim-seconds 10] [--json FILE]

Not in the quick CI suite (``run.py``): it gates nothing.
"""
from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # before numpy is imported

import argparse  # noqa: E402
import json  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

import cpd_sweep  # noqa: E402
from cpd_sweep.config import merged_params  # noqa: E402
from cpd_sweep.model import roots  # noqa: E402
from cpd_sweep.model.linear import linear_model  # noqa: E402
from cpd_sweep.model.solver import Output, Solver  # noqa: E402


def per_point(rpms) -> dict:
    times, cpu, parts = [], [], {"collocation": [], "newton": [], "counts": []}
    for rpm in rpms:
        params = merged_params("paper", {"rotary_speed_rpm": float(rpm)})
        t0, c0 = time.perf_counter(), time.process_time()
        cpd_sweep.stability_roots(params, count=6)
        times.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
        model = linear_model(params)  # the parts, timed apart on the same point
        poles, residues = model.poles()
        t0 = time.perf_counter()
        lam = np.linalg.eigvals(roots.generator_matrix(model, roots.N_CHEB_START))
        t1 = time.perf_counter()
        found = roots._polished(model, roots.N_CHEB_START, 6)
        t2 = time.perf_counter()
        roots._checks(model, found, 6, poles, residues)
        t3 = time.perf_counter()
        parts["collocation"].append(t1 - t0)
        parts["newton"].append(t2 - t1 - (t1 - t0))  # _polished repeats the eigenproblem
        parts["counts"].append(t3 - t2)
        del lam
    return {"first_ms": 1e3 * times[0], "median_ms": 1e3 * float(np.median(times[1:])),
            "median_cpu_ms": 1e3 * float(np.median(cpu[1:])),
            **{f"{k}_ms": 1e3 * float(np.median(v[1:])) for k, v in parts.items()}}


def time_domain(sim_seconds: float) -> dict:
    params = merged_params("paper", {})
    cpd_sweep.simulate(params, Solver(dt=1e-4, t_end=0.1), Output(stride=0))  # compile/load
    t0, c0 = time.perf_counter(), time.process_time()
    cpd_sweep.simulate(params, Solver(dt=1e-4, t_end=sim_seconds), Output(stride=0))
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    return {"simulated_s": sim_seconds, "wall_s": wall, "per_600s_point_s": wall * 600 / sim_seconds,
            "per_600s_point_cpu_s": cpu * 600 / sim_seconds}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sim-seconds", type=float, default=10.0)
    parser.add_argument("--json", default=None)
    args = parser.parse_args(argv)
    roots_res = per_point(np.linspace(60, 200, 21))
    sim = time_domain(args.sim_seconds)
    out = {"roots": roots_res, "time_domain": sim,
           "map_50x50_2cores_s": 2500 * roots_res["median_ms"] / 1e3 / 2,
           "speedup_per_point": sim["per_600s_point_s"] / (roots_res["median_ms"] / 1e3)}
    print("| quantity | value |\n|---|---|")
    for key, val in (("stability_roots, first point (chain eigenproblem) [ms]", roots_res["first_ms"]),
                     ("stability_roots per point, median [ms]", roots_res["median_ms"]),
                     ("  the same in CPU time (process_time) [ms]", roots_res["median_cpu_ms"]),
                     ("  collocation eigenproblem (N = 32, size 356) [ms]", roots_res["collocation_ms"]),
                     ("  Newton [ms]", roots_res["newton_ms"]),
                     ("  two argument-principle counts, twice each [ms]", roots_res["counts_ms"]),
                     ("time-domain run, 600 s at dt = 1e-4 s (extrapolated) [s]", sim["per_600s_point_s"]),
                     ("  the same in CPU time [s]", sim["per_600s_point_cpu_s"]),
                     ("50 x 50 map on 2 processes (extrapolated) [s]", out["map_50x50_2cores_s"]),
                     ("speed-up per point", out["speedup_per_point"])):
        print(f"| {key} | {val:.4g} |")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(out, fh, indent=2)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
