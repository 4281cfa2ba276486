"""Profile of one RK4 step of the kernel by parts: each part of the fixed (per-step) work timed
alone in a hot loop, times its calls per step, beside the whole step on a one-node string (the
fixed part) and the part per node (81-node step minus the one-node step, over 80).

    python benchmarks/profile_parts.py [--repeats 31] [--steps 5000] [--json FILE]

Parts and calls per step: the impact loads (3: once per distinct time, ``impact_loads``), the
delay lookup (4: one per rhs call, ``history_deepest_cell``), the history record (1), the
bit-rock law (4), the summary accumulators (1). Each is fed the state of a real run of the
benchmark's CASE (the history after 5000 steps) with inputs that change every call, so nothing
is hoisted. The remainder (the whole step minus the parts) is the RK4 stages and combine on 4
states, the rest of the rhs and the loop, less whatever the parts overlap in the full step.
Timings: p10 of ``--repeats`` short repeats (a shared machine slows repeats, never speeds them).
"""
from __future__ import annotations

import argparse
import math
import os
import sys

import numba
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from bench_kernel import prepared_run  # noqa: E402
from report import print_and_save  # noqa: E402

from cpd_sweep.numerics.accumulate import acc_update  # noqa: E402
from cpd_sweep.numerics.history import M_DPHI, M_FRONT, history_deepest_cell  # noqa: E402
from cpd_sweep.numerics.history import history_record  # noqa: E402
from cpd_sweep.numerics.jit import JIT_FLAGS  # noqa: E402
from cpd_sweep.physics.bit_rock import bit_rock_force  # noqa: E402
from cpd_sweep.physics.impact import impact_loads  # noqa: E402

CALLS = {"impact loads": 3, "delay lookup": 4, "history record": 1, "bit-rock law": 4,
         "accumulators": 1}


@numba.njit(**JIT_FLAGS)
def _impacts(p, reps):
    s = 0.0
    for i in range(reps):
        fa, ft = impact_loads(p, 1.0 + i * p.dt)
        s += fa + ft
    return s


@numba.njit(**JIT_FLAGS)
def _lookups(hist, meta, p, reps):
    s = 0.0
    theta = meta[M_FRONT] - 0.5 * meta[M_DPHI]
    sector = 2.0 * math.pi / p.N
    for i in range(reps):
        u, k0, k1, c = history_deepest_cell(hist, meta, theta - (i % 97) * 1e-2 * meta[M_DPHI],
                                            sector, p.passes)
        s += u + c
    return s


@numba.njit(**JIT_FLAGS)
def _records(hist, meta, p, reps):
    h, om = p.dt, p.Omega0
    for i in range(reps):  # the front advances Omega0 dt per step, as in steady drilling
        th0 = meta[M_FRONT]
        t = i * h
        history_record(hist, meta, t, h, th0, om, 1e-3 * t, 1e-3, th0 + om * h, om,
                       1e-3 * (t + h), 1e-3)
    return meta[M_FRONT]


@numba.njit(**JIT_FLAGS)
def _laws(p, reps):
    s = 0.0
    for i in range(reps):
        d = 1e-4 * (1.0 + 1e-3 * (i % 101))
        w, t = bit_rock_force(d, 1e-3, p.Omega0 + 1e-3 * (i % 7), p.eps, p.sigma, p.a, p.N,
                              p.zeta, p.wear, p.mu, p.gamma, p.contact)
        s += w + t
    return s


@numba.njit(**JIT_FLAGS)
def _accumulators(acc, p, reps):
    for i in range(reps):
        x = 1e-3 * (i % 113)
        acc_update(acc, i * p.dt, x, 1e-3 + x, p.Omega0 + x, i * 1e-7, 2e4 + x, 1e3 - x,
                   p.Omega0, p.stick_threshold)
    return acc[0]


def _p10(fn, repeats):
    return float(np.percentile([fn() for _ in range(repeats)], 10))


def profile(repeats: int = 31, reps: int = 20_000, steps: int = 5000) -> dict:
    """ns per step of each part (per call x calls per step), the one-node step, the
    remainder, and the part per node."""
    import time

    one, big = prepared_run(1, steps), prepared_run(81, steps)
    one()
    big()
    inp = one.inputs
    p, hist, meta, acc = inp["rec"], inp["hist"], inp["meta"], inp["acc"]
    parts = {"impact loads": lambda r: _impacts(p, r),
             "delay lookup": lambda r: _lookups(hist, meta, p, r),
             "history record": lambda r: _records(hist.copy(), meta.copy(), p, r),
             "bit-rock law": lambda r: _laws(p, r),
             "accumulators": lambda r: _accumulators(acc.copy(), p, r)}

    def timed(fn):
        fn(10)
        start = time.perf_counter()
        fn(reps)
        return (time.perf_counter() - start) / reps * 1e9

    per_call = {name: _p10(lambda: timed(fn), repeats) for name, fn in parts.items()}
    step_1 = _p10(one, repeats) / steps * 1e9
    step_81 = _p10(big, repeats) / steps * 1e9
    per_step = {name: per_call[name] * CALLS[name] for name in parts}
    return {"ns_per_call": per_call, "calls_per_step": CALLS, "ns_per_step": per_step,
            "fixed_ns_per_step": step_1, "remainder_ns_per_step": step_1 - sum(per_step.values()),
            "step_81_ns": step_81, "per_node_ns": (step_81 - step_1) / 80,
            "ns_per_state_step_81": step_81 / (4 * 81)}


def table(prof: dict) -> str:
    """The profile as a markdown table."""
    rows = ["| part | calls per step | ns per call | ns per step |", "|---|---|---|---|"]
    for name, ns in prof["ns_per_step"].items():
        rows.append(f"| {name} | {prof['calls_per_step'][name]} | "
                    f"{prof['ns_per_call'][name]:.1f} | {ns:.0f} |")
    rows += [f"| remainder: RK4 on 4 states, rest of rhs, loop (minus overlap) | | | "
             f"{prof['remainder_ns_per_step']:.0f} |",
             f"| **fixed part** (one-node step) | | | **{prof['fixed_ns_per_step']:.0f}** |",
             f"| **per node** ((81-node step - one-node step) / 80) | | | "
             f"**{prof['per_node_ns']:.2f}** |",
             f"| 81-node step ({prof['ns_per_state_step_81']:.2f} ns per state) | | | "
             f"{prof['step_81_ns']:.0f} |"]
    return "\n".join(rows)


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=31)
    ap.add_argument("--steps", type=int, default=5000,
                    help="steps per timed kernel call (fewer: a call less often preempted)")
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    prof = profile(args.repeats, steps=args.steps)
    print(table(prof))
    return print_and_save(prof, args.json)


if __name__ == "__main__":
    main()
