"""Short sweeps: the sweep's own costs and overhead against the in-process run, and the
2-worker speed-up.

    python benchmarks/bench_sweep.py [--quick] [--repeats 15] [--t-end 2 --t-end 60]
                                     [--schedulers threads,distributed,processes]
                                     [--against /path/to/other/checkout]

A fig11-sized grid (Fa 5 x Ft 3 = 15 points, hard rock, 81-node string, dt 1e-4) of short runs
(``--t-end`` simulated seconds each). The jobs (sweep_timing.py), in many short rounds, the
order reversed every other round:

* kernel: the grid's points one after the other in this process (the per-point function of
  the sweep's tasks, the model's memos emptied, no dask, no files): the work a sweep
  cannot avoid; wall and CPU time, and each point's elapsed time;
* for each scheduler on 1 and 2 workers, the whole :func:`cpd_sweep.sweep.engine.execute`
  (checks, lock, journal, warm-up, stability limits, fan-out, final NetCDF write), wall and
  CPU time (this process and its children), its phases and its points' elapsed times.

This machine's speed is bimodal at the host level (the same loop takes 2.5 s or 3.4 s in
back-to-back repeats, no steal time shown), so a ratio of two separate runs carries +-35 %
of host noise. Hence, per scheduler (1 worker):

* **own costs** = sweep wall time minus the time its points spent in their per-point
  function (the fixed parts: set-up, warm-up, limits, fan-out, write, teardown), measured
  inside one run, so nearly free of the host's jumps; in ms and over the in-process kernel;
* **points in the sweep vs in-process**: the sum of the points' elapsed times, median over
  rounds, with both p10-p90 spreads, and whether they differ beyond them;
* **end to end** = sweep wall / kernel wall - 1 per round, with the write (targets: < 5 % at
  2 s, < 1 % at 60 s): median, p10, p90; ``sanity.py`` flags it when its p10-p90 spread is
  wider than the target (it cannot then say whether the target is met);
* speed-up = compute phase 1 worker / 2 workers, and end to end (target >= 1.85; ceiling
  15/8 = 1.875; and the machine's own two-process speed-up, measured, on a shared machine).

``--against PATH``: every job also runs on the checkout at PATH, interleaved with this one
(both in server processes): before / after in one run. ``--quick`` (CI): the default
scheduler only, at 2 s, 7 rounds, no parts. Prints markdown and writes JSON
(benchmarks/results/).
"""
from __future__ import annotations

import argparse
import json
import math
import os
import platform
import statistics
import subprocess
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import sanity  # noqa: E402  (benchmarks/)
import sweep_parts  # noqa: E402  (benchmarks/)
import sweep_timing  # noqa: E402  (benchmarks/)
from sweep_timing import bench_sweep  # noqa: E402,F401  (machine_ceiling's processes)

TARGETS = {2.0: 0.05, 60.0: 0.01}  # overhead with the final write, by simulated seconds
TARGET_SPEEDUP = 1.85
HERE = Path(__file__).resolve().parent


def machine_ceiling(t_end: float) -> float:
    """Speed-up the machine itself gives two processes: the same in-process kernel loop run
    alone, then twice at once (fresh processes). On a shared or throttled machine this is
    below 2, and no orchestrator can beat it."""
    code = ("import sys; sys.path.insert(0, %r); import sweep_timing as b; "
            "print(b.kernel_run(b.bench_sweep(%r))['wall'])") % (str(HERE), t_end)

    def launch(n):
        procs = [subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE,
                                  text=True) for _ in range(n)]
        return [float(p.communicate()[0].split()[-1]) for p in procs]

    solo = launch(1)[0]
    return 2.0 * solo / max(launch(2))


def spread(values) -> dict:
    """Median, p10 and p90 of per-round values."""
    v = np.asarray(values, dtype=float)
    return {"median": float(np.median(v)), "p10": float(np.percentile(v, 10)),
            "p90": float(np.percentile(v, 90))}


def rounds(t_end: float, schedulers: list, repeats: int, sides: dict) -> dict:
    """Every job of every side, ``repeats`` rounds, the order reversed every other round:
    ``{side: [{job name: result}, ...]}``."""
    jobs = [("kernel", {"do": "kernel", "t_end": t_end})] + [
        (f"{s}/{w}", {"do": "sweep", "t_end": t_end, "scheduler": s, "workers": w})
        for s in schedulers for w in (1, 2)]
    order = [(side, name, cmd) for name, cmd in jobs for side in sides]
    reps = {side: [{} for _ in range(repeats)] for side in sides}
    for r in range(repeats):
        for side, name, cmd in (order if r % 2 == 0 else order[::-1]):
            reps[side][r][name] = sides[side](cmd)
    return reps


def figures(reps: list, schedulers: list) -> dict:
    """The figures of one side from its rounds (see the module's docstring)."""
    kernel = [r["kernel"] for r in reps]
    out = {"kernel": {k: spread([x[k] for x in kernel]) for k in ("wall", "cpu")}, "by": {}}
    out["kernel"]["own_ms"] = spread([1e3 * (x["wall"] - sum(x["per_point"])) for x in kernel])
    for s in schedulers:
        one, two = [r[f"{s}/1"] for r in reps], [r[f"{s}/2"] for r in reps]
        kw = [x["wall"] for x in kernel]
        kp = [sum(x["per_point"]) for x in kernel]
        fig = {
            "overhead": spread([o["wall"] / k - 1 for o, k in zip(one, kw)]),
            "overhead_cpu": spread([o["cpu"] / x["cpu"] - 1 for o, x in zip(one, kernel)]),
            "overhead_no_start": spread([(o["wall"] - o["scheduler_start"]) / k - 1
                                         for o, k in zip(one, kw)]),
            "own_ms": spread([1e3 * (o["wall"] - o["kernel_in_workers"]) for o in one]),
            "own": spread([(o["wall"] - o["kernel_in_workers"]) / k for o, k in zip(one, kw)]),
            "points_s": spread([o["kernel_in_workers"] for o in one]),
            "points_in_process_s": spread(kp),
            "points_vs_in_process": spread([o["kernel_in_workers"] / k - 1
                                            for o, k in zip(one, kp)]),
            "speedup": spread([o["compute"] / t["compute"] for o, t in zip(one, two)]),
            "speedup_end_to_end": spread([(o["wall"] - o["scheduler_start"])
                                          / (t["wall"] - t["scheduler_start"])
                                          for o, t in zip(one, two)]),
            "breakdown_ms": breakdown(one),
            "chunk_size": (one[0]["chunk_size"], two[0]["chunk_size"])}
        a, b = fig["points_s"], fig["points_in_process_s"]
        fig["points_differ"] = not (b["p10"] <= a["median"] <= b["p90"]
                                    or a["p10"] <= b["median"] <= a["p90"])
        if all(o["per_point"] for o in one):  # per point: in-sweep median / in-process median
            ins = np.median([o["per_point"] for o in one], axis=0)
            loop = np.median([x["per_point"] for x in kernel], axis=0)
            fig["per_point_vs_in_process"] = spread(ins / loop - 1)
        out["by"][s] = fig
    return out


def breakdown(one: list) -> dict:
    """The 1-worker sweep's own costs by phase [ms], medians: set-up (checks, lock, journal,
    provenance; less a cluster's start), the cluster's start, the warm-up, the stability
    limits solved in the driver, the fan-out (compute phase minus the points' time in the
    workers), the final write (the results file itself, and the Dataset built before it),
    and the rest (teardown)."""
    def parts(o):
        p = {"setup": o["setup"] - o["scheduler_start"], "scheduler_start": o["scheduler_start"],
             "warm_up": o["warm_up"], "limits": o["limits"],
             "fan_out": o["compute"] - o["kernel_in_workers"],
             "write_file": o["write_file"], "write_dataset": o["write"] - o["write_file"]}
        p["rest"] = o["wall"] - o["kernel_in_workers"] - sum(p.values())
        return p
    rows = [parts(o) for o in one]
    return {k: 1e3 * statistics.median(r[k] for r in rows) for k in rows[0]}


def flags_for(fig: dict, n: int, repeats: int, target: float | None,
              ceiling: float | None) -> dict:
    """The figures of one side and run length that cannot be right (``sanity.py``)."""
    out = {"repeats": sanity.too_few_repeats(repeats)}
    for s, f in fig["by"].items():
        out[f"{s}/speedup"] = sanity.first(
            sanity.above_ceiling(f["speedup"]["median"], n / math.ceil(n / 2)),
            sanity.above_ceiling(f["speedup"]["median"], ceiling,
                                 "speed-up over the machine's"))
        for key in ("overhead", "overhead_cpu", "overhead_no_start"):
            out[f"{s}/{key}"] = sanity.first(
                sanity.negative(f[key]["median"], key.replace("_", " ")),
                sanity.too_noisy(f[key]["p10"], f[key]["p90"], target,
                                 key.replace("_", " ")) if key == "overhead" else None)
    return {k: v for k, v in out.items() if v}


def pct(x: dict, key: str = "median") -> str:
    return f"{100 * x[key]:.1f} %"


def report(res: dict) -> list:
    """Markdown lines of one run length."""
    t_end, n = res["t_end_s"], res["points"]
    target = TARGETS.get(t_end)
    lines = [f"### {n} points x {t_end:g} s simulated (81 nodes, dt 1e-4): {res['repeats']} "
             f"interleaved rounds; load average {res['load'][0]:.1f} before, "
             f"{res['load'][1]:.1f} after; two plain processes on this machine: "
             f"{res['ceiling']:.2f}x", ""]
    for side, fig in res["sides"].items():
        flags, k = res["flags"][side], fig["kernel"]
        lines += [f"**{side}** ({res['where'][side]}): kernel (in-process) "
                  f"{1e3 * k['wall']['median']:.1f} ms wall (p10-p90 "
                  f"{1e3 * k['wall']['p10']:.1f}-{1e3 * k['wall']['p90']:.1f}), "
                  f"{1e3 * k['cpu']['median']:.1f} ms CPU; loop's own "
                  f"{k['own_ms']['median']:.2f} ms", "",
                  "| scheduler | own costs ms (of the kernel) | points in sweep vs in-process "
                  "(p10..p90) | per point | end to end, with the write (p10..p90) | CPU | "
                  "speed-up 2 workers: compute / end to end | chunk 1 / 2 |",
                  "|---|---|---|---|---|---|---|---|"]
        for s, f in fig["by"].items():
            def shown(key, text):
                return f"FLAGGED ({flags[key]})" if key in flags else text
            pv, pp = f["points_vs_in_process"], f.get("per_point_vs_in_process")
            lines.append(
                f"| {s} | {f['own_ms']['median']:.1f} ({pct(f['own'])}) | {pct(pv)} "
                f"({pct(pv, 'p10')}..{pct(pv, 'p90')}; "
                f"{'differ' if f['points_differ'] else 'within the spreads'}) | "
                + (f"{pct(pp)} ({pct(pp, 'p10')}..{pct(pp, 'p90')} over points)" if pp else
                   "n/a") + " | "
                + shown(f"{s}/overhead", f"{pct(f['overhead'])} ({pct(f['overhead'], 'p10')}.."
                        f"{pct(f['overhead'], 'p90')})") + " | "
                + shown(f"{s}/overhead_cpu", pct(f["overhead_cpu"])) + " | "
                + shown(f"{s}/speedup", f"{f['speedup']['median']:.3f}x") + " / "
                f"{f['speedup_end_to_end']['median']:.3f}x | {f['chunk_size'][0]:.0f} / "
                f"{f['chunk_size'][1]:.0f} |")
        names = list(next(iter(fig["by"].values()))["breakdown_ms"])
        lines += ["", "Own costs by phase, 1 worker, ms (medians):", "",
                  "| scheduler | " + " | ".join(names) + " |", "|---" * (1 + len(names)) + "|"]
        lines += [f"| {s} | " + " | ".join(f"{v:.1f}" for v in f["breakdown_ms"].values())
                  + " |" for s, f in fig["by"].items()]
        lines += ["", "Step limits: processes and distributed solve the grid's strings' limits "
                  "in the driver before any point starts (phase \"limits\", in own costs, "
                  "outside the points' elapsed times); threads, synchronous and the "
                  "in-process kernel in their first points (inside them)."]
        if "repeats" in flags:
            lines += ["", f"FLAGGED: {flags['repeats']}"]
        lines.append("")
    lines += [(f"Targets: overhead < {100 * target:g} % with the write; " if target else "")
              + f"speed-up >= {TARGET_SPEEDUP} (ceiling {n}/{math.ceil(n / 2)} = "
              f"{n / math.ceil(n / 2):.3f})"]
    return lines


def measure(t_end: float, schedulers: list, repeats: int, sides: dict) -> dict:
    """One run length: the rounds, then each side's figures and flags."""
    load = os.getloadavg()[0]
    reps = rounds(t_end, schedulers, repeats, sides)
    res = {"t_end_s": t_end, "points": bench_sweep(t_end).grid.size, "repeats": repeats,
           "sides": {side: figures(r, schedulers) for side, r in reps.items()},
           "where": {side: getattr(run, "where", "this process") for side, run in
                     sides.items()}, "rounds": reps}
    res["ceiling"] = machine_ceiling(t_end)
    res["load"] = (load, os.getloadavg()[0])
    res["flags"] = {side: flags_for(fig, res["points"], repeats, TARGETS.get(t_end),
                                    res["ceiling"]) for side, fig in res["sides"].items()}
    return res


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true",
                    help="CI: the default scheduler at 2 s, 7 rounds, no parts (under 60 s)")
    ap.add_argument("--repeats", type=int, default=None,
                    help="rounds per run length (default 15 at up to 10 s, else 5)")
    ap.add_argument("--t-end", type=float, action="append",
                    help="simulated seconds per point (repeatable; default 2 and 60)")
    ap.add_argument("--schedulers", default=None,
                    help="comma-separated; default threads,distributed,processes "
                         "(--quick: the default scheduler)")
    ap.add_argument("--against", default=None,
                    help="another checkout's root: its jobs interleaved with this one's")
    ap.add_argument("--json", default=None, help="default benchmarks/results/bench_sweep.json")
    args = ap.parse_args(argv)
    from cpd_sweep.sweep.sweepfile import Compute
    if args.quick:
        args.repeats, args.t_end = args.repeats or 7, args.t_end or [2.0]
    schedulers = (args.schedulers.split(",") if args.schedulers else [Compute.scheduler]
                  if args.quick else ["threads", "distributed", "processes"])
    if args.against:
        sides = {"before": sweep_timing.Remote(args.against, "before"),
                 "after": sweep_timing.Remote(HERE.parent, "after")}
    else:
        sides = {"this checkout": sweep_timing.Local()}
    result = {"machine": f"{platform.node()} {platform.processor() or platform.machine()}, "
                         f"{os.cpu_count()} CPUs", "python": sys.version.split()[0],
              "default_scheduler": Compute.scheduler, "runs": [], "flags": {}}
    lines = [f"Short sweeps (benchmarks/bench_sweep.py{' --quick' if args.quick else ''}), "
             f"default scheduler {Compute.scheduler}", ""]
    try:
        for run in sides.values():
            run({"do": "warm", "schedulers": schedulers})
        for t_end in args.t_end or [2.0, 60.0]:
            repeats = args.repeats or (15 if t_end <= 10 else 5)
            res = measure(t_end, schedulers, repeats, sides)
            for side, flags in res["flags"].items():
                prefix = f"{t_end:g}s/" + ("" if len(sides) == 1 else f"{side}/")
                result["flags"].update({prefix + k: v for k, v in flags.items()})
            result["runs"].append(res)
            lines += report(res) + [""]
    finally:
        for run in sides.values():
            run.close()
    if not args.quick:  # (CI's budget for this script is 90 s)
        parts = sweep_parts.measure(bench_sweep(2.0), 9)
        result["parts"] = parts
        lines += sweep_parts.report(parts)
    print("\n".join(lines))
    path = Path(args.json or HERE / "results" / "bench_sweep.json")
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(result, indent=2, default=str))
    print(f"-> {path}")
    return result


if __name__ == "__main__":
    main()
