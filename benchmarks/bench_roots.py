"""Stability roots against the time-domain run they replace (issue 12).

- ``stability_roots`` of the 81-node `paper` string per point, over a row of rotary speeds (the
  chain's eigen-decomposition is remembered per chain, as in a map), median ms, wall and CPU;
  the first point (cold: the chain's eigenproblem solved) apart; the parts: the fast path
  (``rightmost_roots``), its two proven counts, ``leading_root`` (what a map point runs), and
  the collocation path (``n_cheb = 32``) with its eigenproblem alone, for comparison.
- The time-domain alternative: a run of the same string at the figure sweeps' dt = 1e-4 s,
  timed over ``--sim-seconds`` and scaled to the 600 s per point the figure sweeps run.
- A 50 x 50 map, extrapolated from the ``leading_root`` median on 2 processes (a real map:
  benchmarks/README.md, "Stability roots").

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
from cpd_sweep.model.root_count import line_count  # noqa: E402
from cpd_sweep.model.root_dataset import leading_root  # noqa: E402
from cpd_sweep.model.solver import Output, Solver  # noqa: E402


def _timed(fn, *args, **kw):
    t0, c0 = time.perf_counter(), time.process_time()
    out = fn(*args, **kw)
    return out, time.perf_counter() - t0, time.process_time() - c0


def per_point(rpms) -> dict:
    """Medians over the row (the first point apart: it solves the chain's eigenproblem)."""
    rows = {k: [] for k in ("wall", "cpu", "rightmost", "rightmost_cpu", "counts", "leading",
                            "leading_cpu", "collocation_path", "collocation_path_cpu",
                            "collocation_eig")}
    fallbacks = 0
    for rpm in rpms:
        params = merged_params("paper", {"rotary_speed_rpm": float(rpm)})
        _, wall, cpu = _timed(cpd_sweep.stability_roots, params, count=6)
        rows["wall"].append(wall)
        rows["cpu"].append(cpu)
        model = linear_model(params)  # the parts, timed apart on the same point
        poles, residues = model.poles()
        found, wall, cpu = _timed(roots.rightmost_roots, model, 6)
        rows["rightmost"].append(wall)
        rows["rightmost_cpu"].append(cpu)
        fallbacks += found.n_cheb > 0
        t0 = time.perf_counter()
        for line in (found.unstable_line, found.checked_line):
            line_count(model, line, poles, residues)
        rows["counts"].append(time.perf_counter() - t0)
        for key, timed in (("leading", _timed(leading_root, params)),
                           ("collocation_path", _timed(roots.rightmost_roots, model, 6, n_cheb=32))):
            rows[key].append(timed[1])
            rows[f"{key}_cpu"].append(timed[2])
        rows["collocation_eig"].append(_timed(np.linalg.eigvals, roots.generator_matrix(
            model, roots.N_CHEB_START))[1])
    out = {f"{k}_ms": 1e3 * float(np.median(v[1:])) for k, v in rows.items()}
    out.update(first_ms=1e3 * rows["wall"][0], points=len(rpms), fallbacks=int(fallbacks))
    return out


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
           "map_50x50_2cores_s": 2500 * roots_res["leading_ms"] / 1e3 / 2,
           "map_50x50_2cores_cpu_s": 2500 * roots_res["leading_cpu_ms"] / 1e3 / 2,
           "speedup_per_point": sim["per_600s_point_s"] / (roots_res["wall_ms"] / 1e3)}
    r = roots_res
    print(f"paper string, {r['points']} points 60-200 rpm, medians; fast path fell back to the "
          f"collocation on {r['fallbacks']} of them; load: {os.getloadavg()[0]:.1f}")
    print("| quantity | value |\n|---|---|")
    for key, val in (("stability_roots, first point (chain eigenproblem) [ms]", r["first_ms"]),
                     ("stability_roots(count=6) per point [ms]", r["wall_ms"]),
                     ("  the same in CPU time (process_time) [ms]", r["cpu_ms"]),
                     ("  rightmost_roots (fast path) [ms]", r["rightmost_ms"]),
                     ("  the same in CPU time [ms]", r["rightmost_cpu_ms"]),
                     ("  of which the two proven counts [ms]", r["counts_ms"]),
                     ("leading_root (a map's point, count=1) [ms]", r["leading_ms"]),
                     ("  the same in CPU time [ms]", r["leading_cpu_ms"]),
                     ("collocation path (n_cheb = 32), for comparison [ms]", r["collocation_path_ms"]),
                     ("  the same in CPU time [ms]", r["collocation_path_cpu_ms"]),
                     ("  its eigenproblem alone (N = 32, size 356) [ms]", r["collocation_eig_ms"]),
                     ("time-domain run, 600 s at dt = 1e-4 s (extrapolated) [s]", sim["per_600s_point_s"]),
                     ("  the same in CPU time [s]", sim["per_600s_point_cpu_s"]),
                     ("50 x 50 map on 2 processes (extrapolated from leading_root) [s]",
                      out["map_50x50_2cores_s"]),
                     ("  the same from its CPU time (an idle machine) [s]",
                      out["map_50x50_2cores_cpu_s"]),
                     ("speed-up per point", out["speedup_per_point"])):
        print(f"| {key} | {val:.4g} |")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(out, fh, indent=2)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
