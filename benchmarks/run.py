"""The benchmark suite: our kernel, its peers, the machine's limits and the scaling, side by
side in one run; prints markdown tables and writes JSON into ``benchmarks/results/``.

    python benchmarks/run.py [--quick] [--json FILE]

``--quick`` (CI) keeps every section short (under 3 minutes on 2 cores with the package's
kernels already in the numba cache) and skips JiTCDDE. The exit status is 1 only on a GROSS
regression, judged by ratios measured in this same run, never by absolute times (the machine
is shared and noisy): see :data:`GATES`. Any section that fails is reported and the rest go on.

Everything runs on one core with BLAS limited to one thread, as a sweep worker runs (with the
default two BLAS threads the eigen-analysis inside ``run_point`` is several times slower and
far noisier on this 2-core machine).
"""
from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # before numpy is imported

import argparse  # noqa: E402
import json  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
import traceback  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

import batched  # noqa: E402
import bench_kernel  # noqa: E402
import bench_limits  # noqa: E402
import bench_peers  # noqa: E402
import bench_scaling  # noqa: E402
import profile_parts  # noqa: E402
import sanity  # noqa: E402
from common import machine_info  # noqa: E402

GATES = {
    "numpy_rk4_over_ours_at_81": ("min", 1.0,
                                  "our kernel slower per step than the numpy RK4 peer"),
    "ns_state_step_321_over_81": ("max", 2.0, "cost per state and step not O(n)"),
    "memory_long_over_short": ("max", 1.5, "memory per point grows with the run length"),
}
TARGETS = {"ns_per_state_step": 3.0, "vs_solve_ivp": 100.0, "vs_jitcdde": 5.0}


def sweep_bench(quick: bool) -> dict:
    """Run ``benchmarks/bench_sweep.py`` (written with the sweep orchestrator) if it exists.

    Contract: it accepts ``--json PATH`` (and ``--quick`` to be run in CI mode) and prints a
    markdown table; its JSON is embedded as is."""
    path = os.path.join(HERE, "bench_sweep.py")
    if not os.path.exists(path):
        return {"status": "TODO", "note": "benchmarks/bench_sweep.py does not exist yet "
                "(sweep orchestrator): points/s on 1 and 2 workers not measured"}
    helptext = subprocess.run([sys.executable, path, "--help"], capture_output=True,
                              text=True).stdout
    if quick and "--quick" not in helptext:
        return {"status": "skipped", "note": "bench_sweep.py has no --quick mode"}
    with tempfile.TemporaryDirectory() as tmp:
        out_json = os.path.join(tmp, "sweep.json")
        cmd = [sys.executable, path] + (["--quick"] if quick else [])
        cmd += ["--json", out_json] if "--json" in helptext else []
        try:
            proc = subprocess.run(cmd, capture_output=True, text=True,
                                  timeout=90 if quick else 1800)
        except subprocess.TimeoutExpired:
            return {"status": "failed", "note": "bench_sweep.py timed out"}
        res = {"status": "ok" if proc.returncode == 0 else "failed",
               "returncode": proc.returncode, "stdout": proc.stdout[-4000:],
               "stderr": proc.stderr[-2000:]}
        if os.path.exists(out_json):
            with open(out_json) as fh:
                res["result"] = json.load(fh)
    return res


def run_sections(quick: bool) -> dict:
    """Every measurement, in one process and one run; a failing section records its error."""
    res = {"mode": "quick" if quick else "full", "machine": machine_info()}

    def section(name, fn):
        start = time.perf_counter()
        try:
            res[name] = fn()
        except Exception:  # noqa: BLE001 (report the section as failed, run the others)
            res[name] = {"error": traceback.format_exc(limit=4)}
        print(f"[{name}: {time.perf_counter() - start:.1f} s]", file=sys.stderr, flush=True)

    sizes = bench_kernel.SIZES if quick else (41,) + bench_kernel.SIZES + (641,)
    section("compile", bench_kernel.compile_times)
    section("kernel", lambda: bench_kernel.measure(sizes, 30_000 if quick else 100_000,
                                                   5 if quick else 7))
    res["kernel_fit"] = bench_kernel.linear_fit(res["kernel"]) if "error" not in res["kernel"] \
        else None
    section("accuracy", lambda: bench_peers.accuracy_study(quick))
    rtol = bench_peers.matched_rtol(res["accuracy"]) if "error" not in res["accuracy"] \
        else 1e-7
    section("full_case", lambda: bench_peers.full_case(quick, res["kernel"], rtol))
    section("limits", bench_limits.limits)
    section("profile", lambda: profile_parts.profile(repeats=11 if quick else 31))
    section("scaling", lambda: bench_scaling.element_length_scaling(quick))
    section("memory", lambda: bench_scaling.memory(quick))
    section("sweep", lambda: sweep_bench(quick))
    section("batched", lambda: batched.compare(
        n_nodes=(81,) if quick else (81, 321), lanes=(4, 8) if quick else (2, 4, 8, 16),
        steps=10_000 if quick else 20_000, repeats=3 if quick else 5))
    return res


def gates(res: dict) -> dict:
    """The gated ratios of this run: ``{name: (value or None, ok)}``."""
    vals = {}
    try:
        row = next(r for r in res["full_case"]["rows"]
                   if r["method"] == "numpy RK4" and r["nodes"] == 81)
        vals["numpy_rk4_over_ours_at_81"] = row["speedup"]
    except (KeyError, StopIteration, TypeError):
        vals["numpy_rk4_over_ours_at_81"] = None
    try:
        ns = {r["nodes"]: r["ns_per_state_step"] for r in res["kernel"]}
        vals["ns_state_step_321_over_81"] = ns[321] / ns[81]
    except (KeyError, TypeError):
        vals["ns_state_step_321_over_81"] = None
    try:
        short, long_ = res["memory"]
        vals["memory_long_over_short"] = (long_["tracemalloc_peak_bytes"]
                                          / short["tracemalloc_peak_bytes"])
    except (KeyError, TypeError, ValueError):
        vals["memory_long_over_short"] = None
    out = {}
    for name, (kind, limit, what) in GATES.items():
        v = vals[name]
        ok = v is not None and (v >= limit if kind == "min" else v <= limit)
        out[name] = {"value": v, "limit": f"{'>=' if kind == 'min' else '<='} {limit}",
                     "ok": ok, "meaning_if_failed": what}
    return out


def _f(x, fmt="{:.3g}"):
    return "n/a" if x is None else fmt.format(x)


def report(res: dict) -> str:
    """The markdown tables of one run."""
    m = res["machine"]
    out = [f"## Benchmarks ({res['mode']}), {m.get('date')}",
           f"Machine: {m.get('Model name')}, {m.get('cores')} cores "
           f"({m.get('Hypervisor vendor', 'bare metal')}), L1d {m.get('L1d cache')}, "
           f"L2 {m.get('L2 cache')}; LLVM target {m.get('llvm_target_cpu')}. "
           f"Python {m.get('python')}, numpy {m.get('numpy')}, numba {m.get('numba')}, "
           f"scipy {m.get('scipy')}, jitcdde {m.get('jitcdde')}, {m.get('gcc')}. "
           f"Load average at start {m.get('load_average')}.", ""]
    lim = res.get("limits", {})
    bd = lim.get("bounds", {})
    bound = bd.get("port_bound_ns_per_state_step")
    loops = bd.get("loops_bound_ns_per_state_step")
    flagged = res.get("flags", {})
    c = res.get("compile", {})
    out += ["### 1. Our kernel, full model (CASE of bench_kernel.py, dt = 1e-4 s)",
            f"Import + compile in a fresh process: cold cache {_f(c.get('compile_cold_s'))} s, "
            f"cached {_f(c.get('compile_cached_s'))} s.", "",
            "| nodes | states | steps/s | ns/step | ns/state/step (median) | x port bound | "
            "x sum of isolated loops |", "|---|---|---|---|---|---|---|"]
    for r in res.get("kernel", []) if isinstance(res.get("kernel"), list) else []:
        why = flagged.get(f"kernel/{r['nodes']}")
        if why:
            out.append(f"| {r['nodes']} | {r['states']} | FLAGGED: {why} | | | | |")
            continue
        ns = r["ns_per_state_step"]
        out.append(f"| {r['nodes']} | {r['states']} | {r['steps_per_s']:.3g} | "
                   f"{r['ns_per_step']:.0f} | {ns:.2f} | {_f(bound and ns / bound, '{:.2f}')} | "
                   f"{_f(loops and ns / loops, '{:.2f}')} |")
    fit = res.get("kernel_fit")
    if fit and not flagged.get("kernel_fit"):
        out += ["", f"Fit ns/step = a + b nodes over the L1-resident sizes {fit['sizes']}: "
                f"fixed a = {fit['fixed_ns_per_step']:.0f} ns "
                f"per step (bit law, delay, impacts, summaries), b = {fit['ns_per_node_step']:.2f}"
                f" ns per node, i.e. {fit['ns_per_state_step_marginal']:.2f} ns per state per "
                "step at the margin."]
    acc = res.get("accuracy", {})
    if "rows" in acc:
        out += ["", "### 2a. Equal accuracy: smooth case (soft rock, Fa 300 N, Ft 30 N m, "
                f"81 nodes, {acc['t_end']} s, no switch fires: min v_b "
                f"{acc['margins']['v_b_min']:.2e} m/s, min omega_b "
                f"{acc['margins']['omega_b_min']:.2f} rad/s)",
                f"Error: max over samples every 10 ms of |dv_b|/ptp(v_b) and "
                f"|domega_b|/ptp(omega_b) against {acc['reference']}; reference floor "
                f"(dt 2e-5 vs 1e-5) {acc['floor']:.1e}"
                + (f"; DOP853 rtol 1e-12 on the numpy equations differs from it by "
                   f"{acc['reference_check']['difference']:.1e}" if "reference_check" in acc
                   else "") + ".", "",
                "| method | setting | error | wall s (1 s simulated) | steps |",
                "|---|---|---|---|---|"]
        for r in acc["rows"]:
            flag = "" if r.get("resolved", True) else " (below floor)"
            wall = f"{r['seconds']:.4f}"
            if "run_point_seconds" in r:
                wall += f" (run_point {r['run_point_seconds']:.3f})"
            out.append(f"| {r['method']} | {r['setting']} | {r['error']:.2e}{flag} | {wall} | "
                       f"{r.get('steps', '')} |")
        j = acc.get("jitcdde")
        if j:
            out.append("")
            out.append(f"JiTCDDE {j.get('version_or_reason')}: compile "
                       f"{_f(j.get('compile_seconds'))} s" + (f"; ERROR {j['error']}"
                                                             if "error" in j else ""))
        out += ["", "| ours | our error | peer | peer setting (equal or better) | peer error | "
                "speed-up vs kernel | vs run_point |", "|---|---|---|---|---|---|---|"]
        for r in acc["equal_accuracy"]:
            out.append(f"| {r['ours']} | {r['ours_error']:.2e} | {r['peer']} | "
                       f"{r['peer_setting'] or 'not reached'} | {r['peer_error']:.2e} | "
                       f"{_f(r['speedup_kernel'], '{:.1f}x')} | "
                       f"{_f(r['speedup_run_point'], '{:.2f}x')} |")
    fc = res.get("full_case", {})
    if "rows" in fc:
        out += ["", "### 2b. Full case (switches firing), same equations",
                "| method | nodes | measure | value | ours | ratio (peer/ours) |",
                "|---|---|---|---|---|---|"]
        for r in fc["rows"]:
            if r["method"] == "numpy RK4":
                out.append(f"| numpy RK4 dt 1e-4 ({r['steps_run']} steps, per step "
                           f"extrapolated) | {r['nodes']} | ns/step | {r['ns_per_step']:.0f} | "
                           f"{_f(r.get('ours_ns_per_step'), '{:.0f}')} | "
                           f"{_f(r.get('speedup'), '{:.0f}x')} |")
            elif flagged.get(f"full_case/{r['method']}/{r['nodes']}"):
                why = flagged[f"full_case/{r['method']}/{r['nodes']}"]
                out.append(f"| {r['method']} rtol {r['rtol']:g} (budget {r['budget_s']:.0f} s) "
                           f"| {r['nodes']} | wall s per simulated s | FLAGGED: {why} | | |")
            else:
                out.append(f"| {r['method']} rtol {r['rtol']:g} (budget {r['budget_s']:.0f} s: "
                           f"{r['simulated_s']:.3g} s simulated in {r['seconds']:.3g} s wall) | "
                           f"{r['nodes']} | "
                           f"wall s per simulated s | {_f(r.get('wall_per_simulated_s'))} | "
                           f"{fc['ours_wall_per_simulated_s_auto']:.2g} (dt stable "
                           f"{fc['dt_auto']:g}) | {_f(r.get('speedup_vs_auto'), '{:.2g}x')} |")
    if "counts" in lim:
        cn, tr, dg, pt, lp = lim["counts"], lim["triad"], lim["dgemm"], lim["ports"], lim["loops"]
        cyc = ", ".join(f"{k} {v:.2f}" for k, v in pt["cycles_per_state"].items())
        out += ["", "### 3. The limit",
                f"- One RK4 step, per state (counted from the code): {cn['loads']:.0f} loads, "
                f"{cn['stores']:.0f} stores, {cn['flops']:.0f} flops.",
                f"- Port bound: {lim['vector']['doubles']} doubles per vector (the chain pass's "
                f"assembly), core {pt['cpu']} {pt['ports']}, clock {lim['clock']['ghz']:.2f} GHz "
                f"(dependent adds): cycles per state {cyc}; binding {pt['binding']}: "
                f"**{bound:.2f} ns/state/step**. No loop beats it.",
                f"- Practical bound of the loop structure: the loops of one step timed alone at "
                f"{lp['nodes']} nodes (ns per call: "
                + ", ".join(f"{k} {v:.0f}" for k, v in lp["ns_per_call"].items())
                + "; 8 chain passes (per channel 2 stage, 1 sum, 1 combine) = "
                f"{lp['ns_per_step']:.0f} ns per step): **{loops:.2f} ns/state/step**.",
                f"- For scale: L1 triad (numba, {tr['kib']:.0f} KiB) {tr['bytes_per_s'] / 1e9:.0f}"
                f" GB/s; DGEMM 1 thread n={dg['n']}: {dg['flops_per_s'] / 1e9:.1f} GFlop/s "
                f"({bd['flop_rate_bound_ns_per_state_step']:.2f} ns/state/step at that rate)."]
        if fit and not flagged.get("kernel_fit"):
            m = fit["ns_per_state_step_marginal"]
            out.append(f"- At the margin (per extra node) the kernel takes {m:.2f} ns/state/step: "
                       f"{m / bound:.2f}x the port bound, {m / loops:.2f}x the isolated loops.")
    prof = res.get("profile")
    if isinstance(prof, dict) and "error" not in prof:
        out += ["", "### 3b. Profile of one step by parts (profile_parts.py; p10, ns)", "",
                profile_parts.table(prof)]
    sc = res.get("scaling")
    if isinstance(sc, list):
        out += ["", "### 4. Scaling",
                "Element length, dt = auto, 1 BLAS thread (fresh process each):", "",
                "| element m | nodes | dt s | steps | run_point s | of which RK4 stability "
                "set-up s | kernel s |", "|---|---|---|---|---|---|---|"]
        for r in sc:
            out.append(f"| {r['element_length']} | {r['nodes']} | {r['dt']:.3g} | {r['steps']} "
                       f"| {r['run_point_s']:.3f} | {r['stability_limit_s']:.3f} | "
                       f"{_f(r['kernel_s'], '{:.4f}')} |")
    mem = res.get("memory")
    if isinstance(mem, list):
        out += ["", "Memory per point, summaries only (Output(stride=0)), dt 1e-4, 81 nodes:",
                "", "| simulated s | steps | tracemalloc peak MB | peak RSS rise MB | RSS before "
                "MB |", "|---|---|---|---|---|"]
        for r in mem:
            rise = r["peak_rss_increase_bytes"]
            out.append(f"| {r['t_end']:g} | {r['steps']} | "
                       f"{r['tracemalloc_peak_bytes'] / 1e6:.2f} | "
                       f"{_f(rise and rise / 1e6, '{:.2f}')} | {r['rss_before_bytes'] / 1e6:.0f} |")
    sw = res.get("sweep", {})
    out += ["", f"Sweep throughput, 1 and 2 workers: **{sw.get('status')}** "
            f"{sw.get('note', '')}"]
    if sw.get("stdout"):
        out += ["", sw["stdout"].strip()]
    bt = res.get("batched")
    if isinstance(bt, list):
        out += ["", "### 5. Batched ensemble prototype (chain part, benchmarks/batched.py)",
                "| nodes | lanes B | per point ns/state/step | batched | batched speed-up |",
                "|---|---|---|---|---|"]
        for r in bt:
            out.append(f"| {r['nodes']} | {r['lanes']} | {r['point_ns_per_state_step']:.2f} | "
                       f"{r['batch_ns_per_state_step']:.2f} | {r['batch_speedup']:.2f}x |")
    out += ["", "### Targets and gates", "| item | value | target / limit | met |",
            "|---|---|---|---|"]
    for name, t in targets(res).items():
        out.append(f"| {name} | {t['value']} | {t['target']} | {t['met']} |")
    for name, g in res["gates"].items():
        out.append(f"| gate {name} | {_f(g['value'])} | {g['limit']} | "
                   f"{'yes' if g['ok'] else 'NO: ' + g['meaning_if_failed']} |")
    if flagged:
        out += ["", "### Flagged figures (not printed: they cannot be right)",
                "| where | why |", "|---|---|"]
        out += [f"| {k} | {v} |" for k, v in flagged.items()]
    for name in res:
        if isinstance(res[name], dict) and "error" in res[name]:
            out += ["", f"Section {name} FAILED:", "```", res[name]["error"], "```"]
    return "\n".join(out)


def targets(res: dict) -> dict:
    """The issue's targets against the numbers of this run (reported, not gated)."""
    out = {}
    kern = res.get("kernel")
    if isinstance(kern, list):
        worst = max(r["ns_per_state_step"] for r in kern if r["nodes"] in bench_kernel.SIZES)
        out["full model ns/state/step, worst of 81/161/321"] = {
            "value": f"{worst:.3f}", "target": f"<= {TARGETS['ns_per_state_step']}",
            "met": "yes" if worst <= TARGETS["ns_per_state_step"] else "no"}
    acc = res.get("accuracy", {})
    for peer, key in (("solve_ivp RK45", "vs_solve_ivp"), ("JiTCDDE", "vs_jitcdde")):
        rows = [r for r in acc.get("equal_accuracy", []) if r["peer"] == peer
                and r["ours"] == "dt=0.001"]
        if not rows:
            out[f"x faster than {peer}"] = {"value": "not measured", "target": "",
                                           "met": "n/a"}
            continue
        r = rows[0]
        out[f"x faster than {peer} (1 s smooth, equal accuracy, ours dt stable = 1e-3)"] = {
            "value": f"kernel {_f(r['speedup_kernel'], '{:.0f}')}x, run_point "
                     f"{_f(r['speedup_run_point'], '{:.2f}')}x",
            "target": f">= {TARGETS[key]:g}x",
            "met": ("kernel yes" if (r["speedup_kernel"] or 0) >= TARGETS[key] else "kernel no")
            + ("; run_point yes" if (r["speedup_run_point"] or 0) >= TARGETS[key]
               else "; run_point no")}
    mem = res.get("memory")
    if isinstance(mem, list):
        ratio = mem[1]["tracemalloc_peak_bytes"] / mem[0]["tracemalloc_peak_bytes"]
        out["memory long/short run"] = {"value": f"{ratio:.3f}", "target": "1 (independent)",
                                        "met": "yes" if ratio <= 1.05 else "no"}
    return out


def _previous(path: str) -> dict | None:
    """The last run of the same mode (``latest-<mode>.json``), if readable."""
    try:
        with open(path) as fh:
            return json.load(fh)
    except (OSError, ValueError):
        return None


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="CI mode: short, no JiTCDDE")
    ap.add_argument("--json", default=None, help="also write the JSON here")
    args = ap.parse_args(argv)
    start = time.perf_counter()
    res = run_sections(args.quick)
    res["gates"] = gates(res)
    res["targets"] = targets(res)
    results = os.path.join(HERE, "results")
    res["flags"] = sanity.run_flags(res, _previous(os.path.join(results,
                                                                f"latest-{res['mode']}.json")))
    res["wall_seconds"] = time.perf_counter() - start
    text = report(res)
    print(text)
    print(f"\n(total {res['wall_seconds']:.0f} s)")
    os.makedirs(results, exist_ok=True)
    stamp = time.strftime("%Y%m%d-%H%M%S")
    paths = [os.path.join(results, f"run-{stamp}-{res['mode']}.json"),
             os.path.join(results, f"latest-{res['mode']}.json")]
    if args.json:
        paths.append(args.json)
    for path in paths:
        with open(path, "w") as fh:
            json.dump(res, fh, indent=2, default=str)
    with open(os.path.join(results, f"latest-{res['mode']}.md"), "w") as fh:
        fh.write(text + "\n")
    failed = [n for n, g in res["gates"].items() if not g["ok"]]
    if failed:
        print("GROSS REGRESSION: " + ", ".join(f"{n} ({res['gates'][n]['meaning_if_failed']})"
                                             for n in failed), file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
