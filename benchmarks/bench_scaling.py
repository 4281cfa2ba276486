"""Scaling of the public entry point ``cpd_sweep.model.point.run_point``.

- Element length: the cost of a fixed simulated time as the elements shrink, with
  ``Solver(dt="stable")``: nodes, the chosen step, the set-up (RK4 stability limit by
  eigen-analysis) and the kernel, timed apart. Expected: kernel cost ~ nodes / dt ~ L^-2.
- Memory per point in summary-only mode (``Output(stride=0)``) for two run lengths: peak of
  Python allocations (tracemalloc, numpy included) during ``run_point`` and the rise of the
  process's peak resident set over the run (VmHWM, reset just before); neither may grow with
  the run length.

Each measurement runs in a fresh process with one BLAS thread, as a sweep worker runs.

    python benchmarks/bench_scaling.py [--quick] [--json FILE]
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ONE_THREAD = {v: "1" for v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")}

from report import print_and_save  # noqa: E402  (benchmarks/ is on sys.path)


def _vm(key: str) -> int:
    """A ``/proc/self/status`` memory figure in bytes (VmRSS, VmHWM)."""
    with open("/proc/self/status") as fh:
        for line in fh:
            if line.startswith(key + ":"):
                return int(line.split()[1]) * 1024
    raise KeyError(key)


def _reset_peak_rss() -> bool:
    """Reset the peak resident set (VmHWM) to the current one (Linux >= 4.0). Needed because
    the peak, like ``ru_maxrss``, otherwise also counts what happened before the run."""
    try:
        with open("/proc/self/clear_refs", "w") as fh:
            fh.write("5")
        return True
    except OSError:
        return False


def _child(argv: list[str]) -> dict:
    """Runs inside the fresh process: ``memory T_END`` or ``length L T_END``."""
    import tracemalloc

    from bench_kernel import CASE

    from cpd_sweep.model.params import make_params
    from cpd_sweep.model.point import run_point
    from cpd_sweep.model.solver import Output, Solver

    kind = argv[0]
    if kind == "memory":
        t_end = float(argv[1])
        p = make_params(dict(CASE))
        run_point(p, Solver(dt=1e-4, t_end=0.01), Output(stride=0))  # load the kernels
        rss_before = _vm("VmRSS")
        reset = _reset_peak_rss()
        tracemalloc.start()
        start = time.perf_counter()
        res = run_point(p, Solver(dt=1e-4, t_end=t_end), Output(stride=0))
        secs = time.perf_counter() - start
        _, peak = tracemalloc.get_traced_memory()
        tracemalloc.stop()
        return {"t_end": t_end, "steps": res.n_steps, "status": int(res.status),
                "tracemalloc_peak_bytes": peak, "seconds": secs,
                "rss_before_bytes": rss_before,
                "peak_rss_bytes": _vm("VmHWM") if reset else None,
                "peak_rss_increase_bytes": _vm("VmHWM") - rss_before if reset else None}
    if kind == "length":
        from bench_kernel import ELEMENT_LENGTHS, prepared_run

        from cpd_sweep.model.chain import build_chain
        from cpd_sweep.model.point import resolve_dt
        from cpd_sweep.model.stability import stability_limit
        length, t_end = float(argv[1]), float(argv[2])
        p = make_params(dict(CASE, element_length=length))
        chain = build_chain(p)
        solver = Solver(dt="stable", t_end=t_end)
        dt = resolve_dt(p, chain, solver)
        run_point(p, Solver(dt=dt, t_end=10 * dt), Output(stride=0))  # load the kernels
        start = time.perf_counter()
        stability_limit(p, chain)
        setup = time.perf_counter() - start
        start = time.perf_counter()
        res = run_point(p, solver, Output(stride=0))
        total = time.perf_counter() - start
        kernel = None
        if chain.n_nodes in ELEMENT_LENGTHS and ELEMENT_LENGTHS[chain.n_nodes] == length:
            run = prepared_run(chain.n_nodes, res.n_steps, dt)
            run()
            kernel = min(run() for _ in range(3))
        return {"element_length": length, "nodes": chain.n_nodes, "dt": dt,
                "steps": res.n_steps, "t_end": t_end, "run_point_s": total,
                "stability_limit_s": setup, "kernel_s": kernel, "status": int(res.status)}
    raise ValueError(kind)


def _spawn(*args) -> dict:
    env = dict(os.environ, **ONE_THREAD)
    out = subprocess.run([sys.executable, os.path.join(HERE, "bench_scaling.py"), "--child",
                          *map(str, args)], env=env, capture_output=True, text=True,
                         check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def element_length_scaling(quick: bool) -> list[dict]:
    """One fresh process per element length (25, 12.5, 6.25 m; 3.125 m in full mode)."""
    lengths = (25.0, 12.5, 6.25) if quick else (25.0, 12.5, 6.25, 3.125)
    return [_spawn("length", length, 1.0 if quick else 5.0) for length in lengths]


def memory(quick: bool) -> list[dict]:
    """Peak memory of one summary-only point for a short and a 10x (30x) longer run."""
    return [_spawn("memory", t) for t in ((1.0, 10.0) if quick else (1.0, 30.0))]


def main(argv=None) -> dict:
    argv = sys.argv[1:] if argv is None else argv
    if argv and argv[0] == "--child":
        sys.path.insert(0, HERE)
        print(json.dumps(_child(argv[1:])))
        return {}
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    result = {"element_length": element_length_scaling(args.quick),
              "memory": memory(args.quick)}
    return print_and_save(result, args.json)


if __name__ == "__main__":
    main()
