"""Prototype: a batched ensemble kernel, B grid points in one call with the batch as the
innermost (unit-stride, SIMD) dimension, against the per-point layout, on the chain part.

The chain part is everything of the model that costs O(n): the axial and torsional chain
accelerations (element forces, node balances, buoyed weight), the top-drive spring-dampers
and the RK4 stages. The bit-rock law and the delay history (O(1) per point and step) are
replaced by a fixed load per lane, ``F sin(omega t) - W0`` (impacts minus the steady WOB /
TOB), so both layouts do exactly the same arithmetic:

- ``point_integrate``: per point, state ``(4 n,)``, the production helpers
  (``physics.rhs.chain_acceleration``, ``numerics.rk4``), one point after the other;
- ``batch_integrate``: state ``(4 n, B)`` flattened (node ``i``, lane ``j`` at ``i B + j``)
  with the chain table expanded to the same layout, so each pass is one long unit-stride loop
  (SIMD over the lanes and nodes at once) whose neighbour node is B elements away. The lanes
  may then differ in every chain value too. (A first version with a short inner loop over B
  lanes per node ran 1.3-3.5x slower than per point: per-row overhead and gathers.)

Both use the kernel's JIT flags (no fastmath) and allocate nothing in the loop.

    python benchmarks/batched.py [--steps 20000] [--json FILE]
"""
from __future__ import annotations

import argparse
import json
import math
import time

import numpy as np

from cpd_sweep.numerics.jit import njit_loop
from cpd_sweep.numerics.rk4 import rk4_combine, rk4_stage
from cpd_sweep.physics.rhs import chain_acceleration

jit = njit_loop


# ---------------------------------------------------------------- per point (production layout)
@njit_loop
def point_integrate(tab, ys, fa, ft, w0, t0, top, omega, dt, n_steps, work):
    """Integrate every row of ``ys`` (B, 4 n) in turn; ``top = (V0, Omega0, k0a, c0a, k0t,
    c0t)``; ``work`` (6, 4 n) scratch."""
    n = tab.shape[1]
    v0_, om0_, k0a, c0a, k0t, c0t = top[0], top[1], top[2], top[3], top[4], top[5]
    k = (work[0], work[1], work[2], work[3])
    stage = work[4]
    f = work[5, :n]
    zero = tab[7]
    for pt in range(ys.shape[0]):
        y = ys[pt]
        for step in range(n_steps):
            t = step * dt
            for s in range(4):
                x = y if s == 0 else stage
                ts = t if s == 0 else (t + dt if s == 3 else t + 0.5 * dt)
                out = k[s]
                hook = k0a * (x[0] - v0_ * ts) + c0a * (x[n] - v0_)
                torque = k0t * (om0_ * ts - x[2 * n]) + c0t * (om0_ - x[3 * n])
                w = math.sin(omega * ts)
                for i in range(n):
                    out[i] = x[n + i]
                    out[2 * n + i] = x[3 * n + i]
                chain_acceleration(x[0:n], x[n:2 * n], tab[0], tab[2], tab[4], tab[6], -hook,
                                   fa[pt] * w - w0[pt], f, out[n:2 * n])
                chain_acceleration(x[2 * n:3 * n], x[3 * n:4 * n], tab[1], tab[3], tab[5],
                                   zero, torque, ft[pt] * w - t0[pt], f, out[3 * n:4 * n])
                if s < 3:
                    rk4_stage(stage, y, dt if s == 2 else 0.5 * dt, out)
            rk4_combine(y, dt, k[0], k[1], k[2], k[3])


# ---------------------------------------------------------------- batched (lanes innermost)
@jit
def _chain_b(x, xd, inv_m, kk, cc, load, top, bit, f, out, nb):
    """Chain accelerations of B lanes on flat blocks (node ``i``, lane ``j`` at ``i B + j``):
    ``x``, ``xd``, ``out``, ``f`` and the chain rows ``inv_m, kk, cc, load`` are all (n B,)
    (the table expanded to the lanes), so each pass is one long unit-stride loop whose
    neighbour is ``B`` elements away; ``top``, ``bit`` (B,) per lane."""
    # Offsets by a runtime B are taken as views, never as ``x[i + nb]``: numba's negative-index
    # wrap-around on an index it cannot prove >= 0 defeats the vectoriser (measured 2x).
    m = x.size - nb
    xa, xb, va, vb = x[:m], x[nb:], xd[:m], xd[nb:]
    for i in range(m):
        f[i] = kk[i] * (xb[i] - xa[i]) + cc[i] * (vb[i] - va[i])
    for j in range(nb):
        out[j] = (f[j] + top[j] + load[j]) * inv_m[j]
    o, fi, fp, li, mi = out[nb:m], f[nb:m], f[:m - nb], load[nb:m], inv_m[nb:m]
    for i in range(m - nb):
        o[i] = (fi[i] - fp[i] + li[i]) * mi[i]
    o, fp, li, mi = out[m:], f[m - nb:m], load[m:], inv_m[m:]
    for j in range(nb):
        o[j] = (bit[j] - fp[j] + li[j]) * mi[j]


@jit
def _rhs_b(ts, x, out, tab, fa, ft, w0, t0, top, omega, f, lanes):
    """Right-hand side of the chain part for flat (4 n B,) state ``x`` into ``out``;
    ``tab`` is the chain table expanded to (8, n B)."""
    nb = fa.size
    nn = tab.shape[1]
    v0_, om0_, k0a, c0a, k0t, c0t = top[0], top[1], top[2], top[3], top[4], top[5]
    hook, torque, bit_a, bit_t = lanes[0], lanes[1], lanes[2], lanes[3]
    w = math.sin(omega * ts)
    for j in range(nb):
        hook[j] = -(k0a * (x[j] - v0_ * ts) + c0a * (x[nn + j] - v0_))
        torque[j] = k0t * (om0_ * ts - x[2 * nn + j]) + c0t * (om0_ - x[3 * nn + j])
        bit_a[j] = fa[j] * w - w0[j]
        bit_t[j] = ft[j] * w - t0[j]
    du, v, dth, om = out[:nn], x[nn:2 * nn], out[2 * nn:3 * nn], x[3 * nn:]
    for i in range(nn):
        du[i] = v[i]
        dth[i] = om[i]
    _chain_b(x[0:nn], x[nn:2 * nn], tab[0], tab[2], tab[4], tab[6], hook, bit_a, f,
             out[nn:2 * nn], nb)
    _chain_b(x[2 * nn:3 * nn], x[3 * nn:4 * nn], tab[1], tab[3], tab[5], tab[7], torque, bit_t,
             f, out[3 * nn:4 * nn], nb)


@jit
def batch_integrate(tab, y, fa, ft, w0, t0, top, omega, dt, n_steps, work, f, lanes):
    """Integrate the B lanes of flat ``y`` (4 n B,) together; ``tab`` (8, n B) is the chain
    table expanded to the lanes; ``work`` (5, 4 n B), ``f`` (n B,), ``lanes`` (4, B)."""
    k1, k2, k3, k4, stage = work[0], work[1], work[2], work[3], work[4]
    for step in range(n_steps):
        t = step * dt
        _rhs_b(t, y, k1, tab, fa, ft, w0, t0, top, omega, f, lanes)
        rk4_stage(stage, y, 0.5 * dt, k1)
        _rhs_b(t + 0.5 * dt, stage, k2, tab, fa, ft, w0, t0, top, omega, f, lanes)
        rk4_stage(stage, y, 0.5 * dt, k2)
        _rhs_b(t + 0.5 * dt, stage, k3, tab, fa, ft, w0, t0, top, omega, f, lanes)
        rk4_stage(stage, y, dt, k3)
        _rhs_b(t + dt, stage, k4, tab, fa, ft, w0, t0, top, omega, f, lanes)
        rk4_combine(y, dt, k1, k2, k3, k4)


# ---------------------------------------------------------------- set-up and measurement
def ensemble(n_nodes: int, lanes: int):
    """Shared chain table, B initial states and per-lane loads from the benchmark CASE with
    the impact amplitudes spread over the lanes."""
    from common import CASE, make_problem

    from cpd_sweep.model.initial import steady_loads
    prob = make_problem(CASE, n_nodes)
    r = prob.rec
    _, wob, tob = steady_loads(prob.params)
    spread = np.linspace(0.5, 1.5, lanes)
    top = np.array([r["V0"], r["Omega0"], r["k0a"], r["c0a"], r["k0t"], r["c0t"]])
    return dict(tab=prob.tab, y0=np.tile(prob.y0, (lanes, 1)), fa=r["Fa"] * spread,
                ft=r["Ft"] * spread, w0=np.full(lanes, wob), t0=np.full(lanes, tob),
                top=top, omega=r["omega_impact"])


def run_point_layout(e, dt, steps):
    ys = e["y0"].copy()
    work = np.zeros((6, ys.shape[1]))
    start = time.perf_counter()
    point_integrate(e["tab"], ys, e["fa"], e["ft"], e["w0"], e["t0"], e["top"], e["omega"],
                    dt, steps, work)
    return time.perf_counter() - start, ys


def run_batch_layout(e, dt, steps):
    nb, s = e["y0"].shape
    y = np.ascontiguousarray(e["y0"].T).ravel()  # (4 n, B) flattened: lanes innermost
    tab = np.repeat(e["tab"], nb, axis=1)         # (8, n B): row i repeated for each lane
    work = np.zeros((5, s * nb))
    f = np.zeros(s * nb // 4)
    lanes = np.zeros((4, nb))
    start = time.perf_counter()
    batch_integrate(tab, y, e["fa"], e["ft"], e["w0"], e["t0"], e["top"], e["omega"], dt,
                    steps, work, f, lanes)
    return time.perf_counter() - start, y.reshape(s, nb).T


def compare(n_nodes=(81, 321), lanes=(2, 4, 8, 16), steps=20_000, repeats=5, dt=1e-4):
    """Median ns per state per step of both layouts (round-robin), and their ratio."""
    rows = []
    for n in n_nodes:
        for b in lanes:
            e = ensemble(n, b)
            _, yp = run_point_layout(e, dt, 10)
            _, yb = run_batch_layout(e, dt, 10)
            agree = float(np.abs(yp - yb).max() / np.abs(yp).max())
            tp, tb = [], []
            for _ in range(repeats):
                tp.append(run_point_layout(e, dt, steps)[0])
                tb.append(run_batch_layout(e, dt, steps)[0])
            scale = 1e9 / (steps * 4 * n * b)
            p_ns, b_ns = float(np.median(tp)) * scale, float(np.median(tb)) * scale
            rows.append({"nodes": n, "lanes": b, "steps": steps,
                         "point_ns_per_state_step": p_ns, "batch_ns_per_state_step": b_ns,
                         "batch_speedup": p_ns / b_ns, "max_rel_difference": agree,
                         "batch_working_set_kib": (6 * 4 * n * b + 8 * n * b) * 8 / 1024,
                         "point_working_set_kib": (6 * 4 * n + 8 * n) * 8 / 1024})
    return rows


def main(argv=None) -> list[dict]:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=20_000)
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    rows = compare(steps=args.steps)
    print("| nodes | lanes B | per point ns/state/step | batched | speed-up | max rel diff |")
    print("|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['nodes']} | {r['lanes']} | {r['point_ns_per_state_step']:.2f} | "
              f"{r['batch_ns_per_state_step']:.2f} | {r['batch_speedup']:.2f}x | "
              f"{r['max_rel_difference']:.1e} |")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(rows, fh, indent=2)
    return rows


if __name__ == "__main__":
    import os
    import sys
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    main()
