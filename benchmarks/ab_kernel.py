"""A/B of the kernel between two checkouts, in one run: wall time interleaved and instruction
counts under callgrind (repeatable on a loaded machine).

    python benchmarks/ab_kernel.py /work/main /work/wt_perf [--rounds 150] [--steps 5000]
                                   [--sizes 1 81] [--callgrind] [--json FILE]

Wall time: one long-lived worker process per checkout (``PYTHONPATH=<checkout>``, its own
numba cache), each with the benchmark's CASE prepared at every size
(``bench_kernel.prepared_run``; ``n = 1`` is the bit alone, the fixed part per step). The
driver asks the workers in turn, round after round, to time one kernel call of ``steps``
steps, so the load of the shared machine falls on both alike; it reports the p10 and the
median of the rounds in ns per step, and from the p10s the fixed part (``n = 1``), the part
per node ``(t(n) - t(1)) / (n - 1)`` and the ns per state per step.

Instructions (``--callgrind``): for each checkout and size, ``valgrind --tool=callgrind`` of a
fresh process running ``s1`` and, separately, ``s2`` steps (cached kernels); the difference of
the two totals over ``s2 - s1`` is the instructions per step, import and set-up cancelling.
"""
from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))

_WORKER = """
import sys; sys.path.insert(0, %(here)r)
import cpd_sweep
from bench_kernel import prepared_run
print(cpd_sweep.__file__, flush=True)
runs = {}
for line in sys.stdin:
    n, steps = map(int, line.split())
    if (n, steps) not in runs:
        runs[n, steps] = prepared_run(n, steps)
        runs[n, steps]()
    print(runs[n, steps](), flush=True)
"""

_COUNT = """
import sys; sys.path.insert(0, %(here)r)
from bench_kernel import prepared_run
prepared_run(%(n)d, %(steps)d)()
"""


def _env(root: str, cache: str) -> dict:
    env = dict(os.environ, PYTHONPATH=root, NUMBA_CACHE_DIR=cache, OMP_NUM_THREADS="1",
               OPENBLAS_NUM_THREADS="1", MKL_NUM_THREADS="1")
    return env


def wall(roots: list[str], sizes: list[int], steps: int, rounds: int, caches: list[str]) -> dict:
    """``{root: {n: [seconds per round]}}``, the checkouts interleaved round by round."""
    procs = [subprocess.Popen([sys.executable, "-c", _WORKER % {"here": HERE}],
                              stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True,
                              env=_env(root, cache), cwd=root)
             for root, cache in zip(roots, caches)]
    for root, proc in zip(roots, procs):  # python -c puts the cwd first on sys.path
        where = proc.stdout.readline().strip()
        if not where.startswith(os.path.join(root, "cpd_sweep")):
            raise RuntimeError(f"the worker for {root} imported {where}")
    times = {root: {n: [] for n in sizes} for root in roots}
    try:
        for r in range(rounds + 1):  # round 0: compile / load and warm up
            order = list(zip(roots, procs))
            if r % 2:  # alternate who goes first
                order.reverse()
            for n in sizes:
                for root, proc in order:
                    proc.stdin.write(f"{n} {steps}\n")
                    proc.stdin.flush()
                    secs = float(proc.stdout.readline())
                    if r:
                        times[root][n].append(secs)
    finally:
        for proc in procs:
            proc.stdin.close()
            proc.wait()
    return times


def summarise(times: dict, steps: int) -> dict:
    """p10 and median ns per step per size, and the parts from the p10s."""
    out = {}
    for root, by_n in times.items():
        row = {}
        for n, secs in by_n.items():
            ns = np.array(secs) / steps * 1e9
            row[n] = {"p10_ns_per_step": float(np.percentile(ns, 10)),
                      "median_ns_per_step": float(np.median(ns)), "rounds": len(ns)}
        if 1 in row:
            row["fixed_ns_per_step"] = row[1]["p10_ns_per_step"]
            for n in by_n:
                if n > 1:
                    row[f"per_node_ns_{n}"] = ((row[n]["p10_ns_per_step"] - row["fixed_ns_per_step"])
                                               / (n - 1))
        for n in by_n:
            if n > 1:
                row[f"ns_per_state_step_{n}"] = row[n]["p10_ns_per_step"] / (4 * n)
        out[root] = row
    return out


def instructions(root: str, n: int, steps: int, cache: str) -> int:
    """Instructions of a fresh process that runs ``steps`` steps at ``n`` nodes (callgrind)."""
    with tempfile.TemporaryDirectory() as tmp:
        cmd = ["valgrind", "--tool=callgrind", f"--callgrind-out-file={tmp}/cg.out",
               sys.executable, "-c", _COUNT % {"here": HERE, "n": n, "steps": steps}]
        proc = subprocess.run(cmd, env=_env(root, cache), capture_output=True, text=True,
                              cwd=root)
    found = re.findall(r"Collected\s*:\s*(\d+)", proc.stderr)
    if proc.returncode != 0 or not found:
        raise RuntimeError(f"callgrind failed for {root} n={n}: {proc.stderr[-2000:]}")
    return int(found[-1])


def per_step_instructions(roots, sizes, caches, s1=1000, s2=11000) -> dict:
    """``{root: {n: instructions per step}}`` from the difference of two runs."""
    out = {}
    for root, cache in zip(roots, caches):
        out[root] = {n: (instructions(root, n, s2, cache) - instructions(root, n, s1, cache))
                     / (s2 - s1) for n in sizes}
    return out


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("roots", nargs=2, help="the two checkouts, A (baseline) then B")
    ap.add_argument("--rounds", type=int, default=150)
    ap.add_argument("--steps", type=int, default=5000)
    ap.add_argument("--sizes", type=int, nargs="+", default=[1, 81])
    ap.add_argument("--callgrind", action="store_true")
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    roots = [os.path.abspath(r) for r in args.roots]
    caches = [os.environ.get("AB_CACHE_A", "/tmp/nc_ab_a"),
              os.environ.get("AB_CACHE_B", "/tmp/nc_ab_b")]
    res = {"steps": args.steps, "rounds": args.rounds, "sizes": args.sizes}
    if args.rounds:
        res["wall"] = summarise(wall(roots, args.sizes, args.steps, args.rounds, caches),
                                args.steps)
    if args.callgrind:
        res["instructions_per_step"] = per_step_instructions(roots, args.sizes, caches)
    print(json.dumps(res, indent=1))
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(res, fh, indent=2)
    return res


if __name__ == "__main__":
    main()
