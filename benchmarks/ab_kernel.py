"""A/B of the kernel between two checkouts, in one run: wall time interleaved and instruction
counts under callgrind (repeatable on a loaded machine).

    python benchmarks/ab_kernel.py /work/main /work/wt_perf [--rounds 150] [--steps 5000]
                                   [--sizes 1 81] [--callgrind] [--json FILE]

Wall time: one process holds both checkouts' kernels, compiled (checkout A's ``cpd_sweep``
is imported, its runs prepared, then its modules are dropped from ``sys.modules`` and B's are
imported; each prepared run keeps its own module objects), each with the benchmark's CASE
prepared at every size (``bench_kernel.prepared_run``; ``n = 1`` is the bit alone, the fixed
part per step). The rounds alternate which checkout goes first; every round times one kernel
call of ``steps`` steps of each, so the load of the shared machine falls on both alike. It
reports the p10 and the median of the rounds in ns per step, and from the p10s the fixed part
(``n = 1``), the part per node ``(t(n) - t(1)) / (n - 1)`` and the ns per state per step; and,
as a check of the method, the B / A ratio of the p10s over the rounds A went first and
over those B went first (``order_check``: equal within noise for an unbiased A/B, and about
1.0 for an A/A run of two checkouts of one commit). The former two-worker version (one
process per checkout) showed a bias of up to 25 % that followed the process, not the code.

Instructions (``--callgrind``): per checkout, one process under ``valgrind --tool=callgrind``
that counts only its kernel runs of ``s1`` and ``s2`` steps at each size; the difference over
``s2 - s1`` is the instructions per step (the set-up in each run cancels). Valgrind has no
AVX-512, so these kernels are built for an AVX2 CPU (``CG_CPU``), unlike the timed ones.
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
import sys
sys.path.insert(0, %(here)r)
from bench_kernel import prepared_run
roots, sizes, steps = %(roots)r, %(sizes)r, %(steps)r
runs = {}
for tag, root in enumerate(roots):
    for name in [m for m in sys.modules if m == "cpd_sweep" or m.startswith("cpd_sweep.")]:
        del sys.modules[name]  # the runs prepared so far keep their own module objects
    sys.path.insert(0, root)
    import cpd_sweep
    if not cpd_sweep.__file__.startswith(root):
        raise RuntimeError("checkout %%s: imported %%s" %% (root, cpd_sweep.__file__))
    for n in sizes:
        runs[tag, n] = prepared_run(n, steps)
        runs[tag, n]()  # compile / load and warm up
    sys.path.remove(root)
print("ready", flush=True)
for line in sys.stdin:
    r = int(line)
    order = (0, 1) if r %% 2 == 0 else (1, 0)  # alternate who goes first
    out = []
    for n in sizes:
        for tag in order:
            out.append("%%d %%d %%r" %% (tag, n, runs[tag, n]()))
    print(" ".join(out), flush=True)
"""

_COUNT = """
import ctypes, sys; sys.path.insert(0, %(here)r)
from bench_kernel import prepared_run
cg = ctypes.CDLL(%(lib)r)
runs = {(n, s): prepared_run(n, s) for n in %(sizes)r for s in %(steps)r}
for run in runs.values():
    run()  # load the cached kernels, warm up
for (n, s), run in runs.items():
    cg.cg_begin()
    run()
    cg.cg_end(("n%%d_s%%d" %% (n, s)).encode())
"""
_CG_C = r"""
#include <valgrind/callgrind.h>
void cg_begin(void) { CALLGRIND_START_INSTRUMENTATION; CALLGRIND_ZERO_STATS; }
void cg_end(const char *tag) { CALLGRIND_DUMP_STATS_AT(tag); CALLGRIND_STOP_INSTRUMENTATION; }
"""
# valgrind has no AVX-512: the counted kernels are built for an AVX2 CPU, natively first (into
# their own cache) so that nothing compiles under valgrind
CG_CPU = {"NUMBA_CPU_NAME": "haswell", "NUMBA_CPU_FEATURES": (
    "+64bit,+avx,+avx2,+bmi,+bmi2,+cmov,+cx16,+f16c,+fma,+fxsr,+lzcnt,+mmx,+movbe,+popcnt,"
    "+sse,+sse2,+sse3,+sse4.1,+sse4.2,+ssse3,+xsave")}


def _env(root: str, cache: str) -> dict:
    env = dict(os.environ, PYTHONPATH=root, NUMBA_CACHE_DIR=cache, OMP_NUM_THREADS="1",
               OPENBLAS_NUM_THREADS="1", MKL_NUM_THREADS="1")
    return env


def wall(roots: list[str], sizes: list[int], steps: int, rounds: int, cache: str) -> dict:
    """``{root: {n: [(seconds, went_first)]}}``: both checkouts in one worker process, round
    by round, the order alternating."""
    env = _env("", cache)
    env.pop("PYTHONPATH")
    code = _WORKER % {"here": HERE, "roots": roots, "sizes": sizes, "steps": steps}
    proc = subprocess.Popen([sys.executable, "-c", code], stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, text=True, env=env, cwd=tempfile.gettempdir())
    times = {root: {n: [] for n in sizes} for root in roots}
    try:
        if proc.stdout.readline().strip() != "ready":
            raise RuntimeError("the A/B worker failed to start")
        for r in range(rounds):
            proc.stdin.write(f"{r}\n")
            proc.stdin.flush()
            items = proc.stdout.readline().split()
            for i in range(0, len(items), 3):
                tag, n, secs = int(items[i]), int(items[i + 1]), float(items[i + 2])
                times[roots[tag]][n].append((secs, (r % 2 == 0) == (tag == 0)))
    finally:
        proc.stdin.close()
        proc.wait()
    return times


def summarise(times: dict, steps: int) -> dict:
    """p10 and median ns per step per size, the parts from the p10s, and the order check:
    per size, the B / A ratio of the p10s over the rounds A went first and over those B went
    first (on a loaded machine a call is preempted now and then, a few ms each; the p10 is
    what is left without)."""
    out = {}
    for root, by_n in times.items():
        row = {}
        for n, rounds in by_n.items():
            ns = np.array([secs for secs, _ in rounds]) / steps * 1e9
            row[n] = {"p10_ns_per_step": float(np.percentile(ns, 10)),
                      "median_ns_per_step": float(np.median(ns)), "rounds": len(ns)}
        if 1 in row:
            fixed = row["fixed_ns_per_step"] = row[1]["p10_ns_per_step"]
            for n in by_n:
                if n > 1:
                    row[f"per_node_ns_{n}"] = (row[n]["p10_ns_per_step"] - fixed) / (n - 1)
        for n in by_n:
            if n > 1:
                row[f"ns_per_state_step_{n}"] = row[n]["p10_ns_per_step"] / (4 * n)
        out[root] = row
    a, b = times
    check = {}
    for n in times[a]:
        check[n] = {}
        for who in ("A", "B"):
            keep = [i for i, (_, a_first) in enumerate(times[a][n]) if a_first == (who == "A")]
            p10 = [np.percentile([times[root][n][i][0] for i in keep], 10) for root in (a, b)]
            check[n][f"B/A of the p10s, {who} first"] = float(p10[1] / p10[0])
    out["order_check"] = check
    return out


def per_step_instructions(roots, sizes, caches, s1=1000, s2=11000) -> dict:
    """``{root: {n: instructions per step}}``: callgrind instruments only the kernel runs
    (``--instr-atstart=no``, switched on around each run by client requests from a small C
    helper); the difference of the ``s2`` and ``s1`` step runs over ``s2 - s1``."""
    out = {}
    with tempfile.TemporaryDirectory() as tmp:
        lib = os.path.join(tmp, "cg.so")
        with open(os.path.join(tmp, "cg.c"), "w") as fh:
            fh.write(_CG_C)
        subprocess.run(["gcc", "-O1", "-shared", "-fPIC", "-o", lib, os.path.join(tmp, "cg.c")],
                       check=True)
        code = _COUNT % {"here": HERE, "lib": lib, "sizes": tuple(sizes), "steps": (s1, s2)}
        for i, (root, cache) in enumerate(zip(roots, caches)):
            env = dict(_env(root, cache + "_avx2"), **CG_CPU)
            # natively first (client requests are no-ops outside valgrind): fills the cache
            subprocess.run([sys.executable, "-c", code], env=env, cwd=root, check=True)
            prefix = os.path.join(tmp, f"cg{i}.out")
            proc = subprocess.run(["valgrind", "--tool=callgrind", "--instr-atstart=no",
                                   f"--callgrind-out-file={prefix}", sys.executable, "-c", code],
                                  env=env, cwd=root, capture_output=True, text=True)
            if proc.returncode != 0:
                raise RuntimeError(f"callgrind failed for {root}: {proc.stderr[-2000:]}")
            totals = {}
            for name in os.listdir(tmp):
                if name.startswith(f"cg{i}.out."):
                    with open(os.path.join(tmp, name)) as fh:
                        text = fh.read()
                    tag = re.search(r"^desc: Trigger: Client Request: (\S+)", text, re.M)
                    tot = re.search(r"^(?:totals|summary): (\d+)", text, re.M)
                    if tag and tot:
                        totals[tag.group(1)] = int(tot.group(1))
            out[root] = {n: (totals[f"n{n}_s{s2}"] - totals[f"n{n}_s{s1}"]) / (s2 - s1)
                         for n in sizes}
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
    res = {"steps": args.steps, "rounds": args.rounds, "sizes": args.sizes,
           "load_average_start": os.getloadavg()}
    if args.rounds:
        res["wall"] = summarise(wall(roots, args.sizes, args.steps, args.rounds,
                                     os.environ.get("AB_CACHE", "/tmp/nc_ab")), args.steps)
    if args.callgrind:
        res["instructions_per_step"] = per_step_instructions(roots, args.sizes, caches)
    res["load_average_end"] = os.getloadavg()
    print(json.dumps(res, indent=1))
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(res, fh, indent=2)
    return res


if __name__ == "__main__":
    main()
