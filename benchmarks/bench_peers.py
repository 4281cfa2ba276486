"""Our kernel against its peers on the same equations.

1. Accuracy study (smooth case, 81 nodes, 1 s, no switch fires): every method's error
   against a tight reference, and its wall time for the same simulated second. The error is
   ``max(max|dv_b| / ptp(v_b), max|domega_b| / ptp(omega_b))`` over samples every 10 ms: the
   bit axial velocity and rotary speed errors relative to the size of their oscillation. The
   reference is our kernel at dt = 1e-5 s, cross-checked against DOP853 at rtol 1e-12 (full
   mode) through the independent numpy equations; its own uncertainty (the "floor", about
   1e-8, set by round-off in long runs) is measured too, and errors below 3x the floor are
   flagged as not resolved. "Equal or better accuracy" allows 5 % slack (ERROR_SLACK), the
   resolution of a single measured error.
2. Full case (bit law, delay, impacts, switches firing): cost per step at equal step count
   (numpy RK4, short run extrapolated per step), and simulated time per wall second for the
   adaptive peers within a wall-clock budget, at the tolerance that matched our accuracy.

    python benchmarks/bench_peers.py [--quick] [--json FILE]
"""
from __future__ import annotations

import argparse
import json
import math
import time

import numpy as np
from bench_kernel import prepared_run
from common import CASE, SMOOTH_CASE, make_problem, median
from peers import jitcdde_peer, rk4_numpy, scipy_ivp

T_SMOOTH = 1.0
SAMPLE_DT = 0.01
REF_DT = 1e-5
ERROR_SLACK = 1.05


def sample_times():
    return np.arange(int(round(T_SMOOTH / SAMPLE_DT)) + 1) * SAMPLE_DT


def ours_samples(case, n, dt, t_end=T_SMOOTH, repeats=5):
    """Our kernel: samples ``(t, v_b, omega_b)`` every SAMPLE_DT and median kernel seconds."""
    from cpd_sweep.physics.layout import TRACE_NAMES
    stride = int(round(SAMPLE_DT / dt))
    run = prepared_run(n, int(round(t_end / dt)), dt, case, stride)
    run()
    secs = median([run() for _ in range(repeats)])
    tr = run.traces
    return (np.vstack([tr[0], tr[TRACE_NAMES.index("bit_axial_velocity")],
                       tr[TRACE_NAMES.index("bit_rotary_speed")]]), secs)


def run_point_seconds(case, n, dt, t_end=T_SMOOTH, repeats=3):
    """Wall time of the public ``run_point`` (set-up included: chain, RK4 stability check by
    eigen-analysis, allocation) for the same run, summaries only."""
    from bench_kernel import ELEMENT_LENGTHS

    from cpd_sweep.model.params import make_params
    from cpd_sweep.model.point import run_point
    from cpd_sweep.model.solver import Output, Solver
    p = make_params(dict(case, element_length=ELEMENT_LENGTHS[n]))
    out = []
    for _ in range(repeats):
        start = time.perf_counter()
        run_point(p, Solver(dt=dt, t_end=t_end), Output(stride=0))
        out.append(time.perf_counter() - start)
    return median(out)


def error(samples, ref):
    """Largest sampled error of v_b and omega_b, each relative to the reference's range."""
    assert samples.shape == ref.shape and np.allclose(samples[0], ref[0]), "sample times differ"
    ev = np.abs(samples[1] - ref[1]).max() / np.ptp(ref[1])
    ew = np.abs(samples[2] - ref[2]).max() / np.ptp(ref[2])
    return float(max(ev, ew))


def smooth_margins(ref):
    """The smallest bit axial velocity and rotary speed of the reference (> 0: no switch)."""
    return {"v_b_min": float(ref[1].min()), "omega_b_min": float(ref[2].min())}


def accuracy_study(quick: bool, n: int = 81) -> dict:
    """Error and wall time of every method for 1 s of the smooth case."""
    prob = make_problem(SMOOTH_CASE, n)
    ts = sample_times()
    ref, _ = ours_samples(SMOOTH_CASE, n, REF_DT, repeats=1)
    half, _ = ours_samples(SMOOTH_CASE, n, 2 * REF_DT, repeats=1)
    floor = error(half, ref)
    out = {"case": "smooth", "nodes": n, "t_end": T_SMOOTH, "reference": f"ours dt={REF_DT:g}",
           "margins": smooth_margins(ref), "floor": floor, "rows": []}
    rows = out["rows"]
    for dt in ((1e-3, 5e-4) if quick else (1e-3, 5e-4, 2.5e-4, 1e-4)):
        s, secs = ours_samples(SMOOTH_CASE, n, dt)
        rows.append({"method": "ours (numba RK4)", "setting": f"dt={dt:g}", "dt": dt,
                     "error": error(s, ref), "seconds": secs, "steps": int(round(1 / dt)),
                     "run_point_seconds": run_point_seconds(SMOOTH_CASE, n, dt)})
    r = rk4_numpy.integrate(prob, 1e-3, 1000, stride=10)
    rows.append({"method": "numpy RK4", "setting": "dt=0.001", "dt": 1e-3,
                 "error": error(r["samples"], ref), "seconds": r["seconds"], "steps": 1000})
    for rtol in ((1e-7, 1e-8) if quick else (1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10)):
        r = scipy_ivp.integrate(prob, T_SMOOTH, rtol, t_eval=ts)
        rows.append({"method": "solve_ivp RK45", "setting": f"rtol={rtol:g}", "rtol": rtol,
                     "error": error(r["samples"], ref), "seconds": r["seconds"],
                     "steps": r["steps"], "nfev": r["nfev"]})
    if not quick:
        r = scipy_ivp.integrate(prob, T_SMOOTH, 1e-12, atol=1e-15, method="DOP853", t_eval=ts)
        out["reference_check"] = {"method": "solve_ivp DOP853 rtol=1e-12 (numpy equations)",
                                  "difference": error(r["samples"], ref),
                                  "seconds": r["seconds"], "steps": r["steps"]}
        ok, why = jitcdde_peer.available()
        out["jitcdde"] = {"available": ok, "version_or_reason": why}
        if ok:
            try:
                dde, compile_s = jitcdde_peer.build(prob)
                out["jitcdde"]["compile_seconds"] = compile_s
                for rtol in (1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10):
                    r = jitcdde_peer.run(dde, prob, ts, rtol)
                    rows.append({"method": "JiTCDDE", "setting": f"rtol={rtol:g}",
                                 "rtol": rtol, "error": error(r["samples"], ref),
                                 "seconds": r["seconds"]})
            except Exception as exc:  # noqa: BLE001 (report and go on)
                out["jitcdde"]["error"] = f"{type(exc).__name__}: {exc}"
    for row in rows:
        row["resolved"] = row["error"] > 3.0 * floor
    out["equal_accuracy"] = equal_accuracy(rows)
    return out


def equal_accuracy(rows: list[dict]) -> list[dict]:
    """For each of our resolved settings: the cheapest run of each peer with an error no
    larger than ours (times ERROR_SLACK), and the speed-up (peer seconds / our seconds, for
    our kernel call and for the whole ``run_point``)."""
    ours = [r for r in rows if r["method"].startswith("ours") and r["resolved"]]
    peers = sorted({r["method"] for r in rows} - {r["method"] for r in ours})
    peers = [m for m in peers if not m.startswith("ours")]
    out = []
    for o in ours:
        for m in peers:
            ok = [r for r in rows if r["method"] == m
                  and r["error"] <= ERROR_SLACK * o["error"]]
            best = min(ok, key=lambda r: r["seconds"]) if ok else None
            tried = [r for r in rows if r["method"] == m]
            out.append({
                "ours": o["setting"], "ours_error": o["error"], "ours_seconds": o["seconds"],
                "ours_run_point_seconds": o["run_point_seconds"], "peer": m,
                "peer_setting": best["setting"] if best else None,
                "peer_error": best["error"] if best else min(r["error"] for r in tried),
                "peer_seconds": best["seconds"] if best else None,
                "speedup_kernel": best["seconds"] / o["seconds"] if best else None,
                "speedup_run_point": best["seconds"] / o["run_point_seconds"] if best else None,
                "reached": best is not None})
    return out


def _budgeted_ivp(prob, rtol, budget_s):
    """solve_ivp on the full case until ``budget_s`` of wall time: simulated time reached."""
    class OutOfTime(Exception):
        pass
    eq_t = [0.0]
    from peers.equations import Equations
    from peers.history import AngleHistory
    from scipy import integrate as si
    eq = Equations(prob)
    n = prob.n
    hist = AngleHistory(prob.hist0, prob.y0[3 * n - 1], 4.0 * math.pi / prob.rec["N"])
    counter = [0]
    cls = scipy_ivp._recording(si.RK45, hist, 3 * n - 1, n - 1, counter)
    deadline = time.perf_counter() + budget_s

    def fun(t, y):
        if time.perf_counter() > deadline:
            raise OutOfTime
        return eq(t, y, hist)

    def track(t, y):  # an "event" that never fires: records the time reached
        eq_t[0] = t
        return 1.0
    start = time.perf_counter()
    try:
        si.solve_ivp(fun, (0.0, 1.0), prob.y0, method=cls, rtol=rtol, atol=1e-3 * rtol,
                     events=track)
        finished = True
    except OutOfTime:
        finished = False
    secs = time.perf_counter() - start
    return {"simulated_s": eq_t[0], "seconds": secs, "steps": counter[0], "finished": finished}


def _budgeted_jitcdde(dde, prob, rtol, budget_s, chunk=1e-5):
    """JiTCDDE on the full case in chunks of ``chunk`` s until ``budget_s`` of wall time.

    JiTCDDE keeps every anchor of the last ``max_delay`` (0.2 s); at the contact switch its
    steps shrink so far that this past reached 5-9 GB in a 30 s budget, so keep budgets short.
    Chunks shorter than its step are fine (it interpolates)."""
    import warnings
    start = time.perf_counter()
    t_reached = 0.0
    finished, message = True, None
    try:
        with warnings.catch_warnings():  # "target time smaller than current time" is fine:
            warnings.simplefilter("ignore")  # a chunk can be shorter than JiTCDDE's step
            first = True
            t = 0.0
            while t < 1.0 - 1e-12:
                t += chunk
                if first:
                    jitcdde_peer.run(dde, prob, [0.0, t], rtol)
                    first = False
                else:
                    dde.integrate(t)
                t_reached = t
                if time.perf_counter() - start > budget_s:
                    finished = False
                    break
    except Exception as exc:  # noqa: BLE001 (an integration failure is a result here)
        finished, message = False, f"{type(exc).__name__}: {exc}"
    return {"simulated_s": t_reached, "seconds": time.perf_counter() - start,
            "finished": finished, "message": message}


def full_case(quick: bool, ours_rows: list[dict], rtol: float) -> dict:
    """Full case: numpy RK4 per step at equal step count (dt = 1e-4, short runs, per-step
    cost extrapolated); the adaptive peers per simulated second within a wall budget, at
    ``rtol`` (the tolerance that matched our accuracy at dt = auto in the smooth study),
    against our kernel per simulated second at dt = auto and at dt = 1e-4."""
    out = {"case": "full (bench_kernel.CASE)", "rows": []}
    ours = {r["nodes"]: r for r in ours_rows}
    for n, steps in ((81, 300), (321, 150)) if quick else ((81, 2000), (161, 1000), (321, 600)):
        prob = make_problem(CASE, n)
        r = rk4_numpy.integrate(prob, 1e-4, steps)
        per_step = r["seconds"] / steps
        row = {"method": "numpy RK4", "nodes": n, "dt": 1e-4, "steps_run": steps,
               "ns_per_step": per_step * 1e9, "ns_per_state_step": per_step * 1e9 / (4 * n)}
        if n in ours:
            row["ours_ns_per_step"] = ours[n]["ns_per_step"]
            row["speedup"] = row["ns_per_step"] / ours[n]["ns_per_step"]
        out["rows"].append(row)
    dt_auto = auto_dt(CASE, 81)
    run = prepared_run(81, int(round(1.0 / dt_auto)), dt_auto, CASE)
    run()
    ours_auto = median([run() for _ in range(5)])
    ours_1e4 = ours[81]["ns_per_step"] * 1e-9 * 1e4
    out.update(dt_auto=dt_auto, ours_wall_per_simulated_s_auto=ours_auto,
               ours_wall_per_simulated_s_dt1e4=ours_1e4)
    prob = make_problem(CASE, 81)
    budget = 5.0 if quick else 15.0  # JiTCDDE's kept past reached 5.5 GB in 30 s here
    peers = [("solve_ivp RK45", lambda: _budgeted_ivp(prob, rtol, budget))]
    ok, why = jitcdde_peer.available()
    if not quick and ok:
        peers.append(("JiTCDDE", lambda: _budgeted_jitcdde(jitcdde_peer.build(prob)[0], prob,
                                                           rtol, budget)))
    for name, fn in peers:
        r = fn()
        r.update(method=name, nodes=81, rtol=rtol, budget_s=budget)
        if r["simulated_s"]:
            r["wall_per_simulated_s"] = r["seconds"] / r["simulated_s"]
            r["speedup_vs_auto"] = r["wall_per_simulated_s"] / ours_auto
            r["speedup_vs_dt1e-4"] = r["wall_per_simulated_s"] / ours_1e4
        out["rows"].append(r)
    return out


def auto_dt(case, n):
    """The step ``Solver(dt="stable")`` chooses for ``case`` at ``n`` nodes."""
    from bench_kernel import ELEMENT_LENGTHS

    from cpd_sweep.model.chain import build_chain
    from cpd_sweep.model.params import make_params
    from cpd_sweep.model.point import resolve_dt
    from cpd_sweep.model.solver import Solver
    p = make_params(dict(case, element_length=ELEMENT_LENGTHS[n]))
    return resolve_dt(p, build_chain(p), Solver(dt="stable", t_end=1.0))


def matched_rtol(study: dict, method: str = "solve_ivp RK45", ours: str = "dt=0.001"):
    """The loosest tolerance of ``method`` whose error is no larger than ours at ``ours``."""
    for row in study["equal_accuracy"]:
        if row["ours"] == ours and row["peer"] == method and row["reached"]:
            return float(row["peer_setting"].split("=")[1])
    return 1e-10


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    from bench_kernel import measure
    study = accuracy_study(args.quick)
    full = full_case(args.quick, measure(steps=20_000, repeats=3), matched_rtol(study))
    result = {"accuracy": study, "full_case": full}
    print(json.dumps(result, indent=1, default=str))
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(result, fh, indent=2, default=str)
    return result


if __name__ == "__main__":
    main()
