"""The timed runs of ``bench_sweep.py``: the in-process point loop and one whole sweep, run in
this process (:class:`Local`) or in a server subprocess that imports ``cpd_sweep`` from a
given checkout (:class:`Remote`, ``bench_sweep.py --against PATH``), so that two checkouts are
measured interleaved, job by job, in one run (the machine's speed drifts and jumps between
runs: benchmarks/README.md, "Short sweeps, round 2").

Every job returns wall and CPU time [s] and the per-point elapsed times [s] (grid order): for
the loop, those of the same per-point function the sweep's tasks call
(``sweep.tasks._point_record``: the parameters merged, ``run_point``, the record built); for
a sweep, those its records carry.
"""
from __future__ import annotations

import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

SWEEP = """
[sweep]
name = "bench"
description = "fig11-sized grid of short runs (benchmark)"
preset = "hard"
[params]
impact_frequency = 20.0
initial_bit_rotary_speed_perturbation = 0.5
[axes]
axial_impact_amplitude = [0.0, 2.5e3, 5e3, 7.5e3, 10e3]
torsional_impact_amplitude = [0.0, 500.0, 1000.0]
[solver]
dt = 1e-4
t_end = {t_end}
t_transient = {t_transient}
"""
# the sweep's phases kept from its timings (.get: an older checkout times fewer)
PHASES = ("setup", "scheduler_start", "warm_up", "limits", "cluster_start", "compute",
          "cluster_stop", "write", "write_file", "kernel_in_workers", "chunk_size")


def cpu_seconds() -> float:
    """User + system CPU time of this process and of its finished children [s]."""
    own, kids = (resource.getrusage(w) for w in (resource.RUSAGE_SELF,
                                                  resource.RUSAGE_CHILDREN))
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


def bench_sweep(t_end: float):
    from cpd_sweep.sweep.sweepfile import parse_sweep
    return parse_sweep(SWEEP.format(t_end=t_end, t_transient=t_end / 2))


def forget_memos() -> None:
    """Empty the model's per-process memos, as in a fresh process: the stability limits
    (``stability._CACHE``), the chatter limits (``chatter._CACHE``) and the linear chain's
    poles (``linear._POLE_CACHE``); private to the model, hence ``getattr`` (an older
    checkout has fewer)."""
    import importlib
    for module, name in (("stability", "_CACHE"), ("chatter", "_CACHE"),
                         ("linear", "_POLE_CACHE")):
        try:
            memo = getattr(importlib.import_module(f"cpd_sweep.model.{module}"), name, None)
        except ImportError:
            continue
        if memo is not None:
            memo.clear()


def kernel_run(sweep) -> dict:
    """The grid's points one after the other in this process, no dask, no files: the work a
    sweep cannot avoid. Starts with the model's memos empty (:func:`forget_memos`), as a fresh
    sweep does: the first point of each string solves its step limits, inside its elapsed
    time (as with the threads and synchronous schedulers; processes and distributed solve
    them in the driver: the sweep's "limits" phase, outside the points' elapsed times)."""
    from cpd_sweep.sweep.tasks import _point_record, single_threaded_blas, warm_up
    points = [(i, sweep.grid.overrides(i)) for i in range(sweep.grid.size)]
    with single_threaded_blas:  # as in the workers
        warm_up()
        forget_memos()
        c0, t0 = cpu_seconds(), time.perf_counter()
        records = [_point_record(i, o, sweep.preset, sweep.solver, sweep.output.kernel_output,
                                 ()) for i, o in points]
        wall, cpu = time.perf_counter() - t0, cpu_seconds() - c0
    return {"wall": wall, "cpu": cpu, "per_point": [r.elapsed for r in records]}


def sweep_run(sweep, scheduler: str, workers: int) -> dict:
    """One :func:`execute` into a temporary folder: its phases, wall and CPU time [s]."""
    from cpd_sweep.sweep.engine import execute
    if scheduler in ("distributed", "processes"):
        time.sleep(1.0)  # the previous pool's processes finish exiting: they would compete
    forget_memos()  # as a fresh process
    with tempfile.TemporaryDirectory() as tmp:
        c0, t0 = cpu_seconds(), time.perf_counter()
        t = execute(sweep, Path(tmp) / "bench.nc", scheduler=scheduler, workers=workers,
                    quiet=True).timings
        wall, cpu = time.perf_counter() - t0, cpu_seconds() - c0
    per = t.get("per_point") or {}
    return {**{k: t.get(k, 0.0) for k in PHASES}, "wall": wall, "cpu": cpu,
            "per_point": [per[i] for i in sorted(per)] if per else []}


def warm(schedulers: list) -> dict:
    """First use of netCDF4, dask and each pool (a 0.2 s grid), not timed."""
    from cpd_sweep.sweep.engine import execute
    with tempfile.TemporaryDirectory() as tmp:
        for s in schedulers:
            execute(bench_sweep(0.2), Path(tmp) / f"warm_{s}.nc", scheduler=s, workers=1,
                    quiet=True)
    return {}


def job(cmd: dict) -> dict:
    """One job: ``{"do": "warm", "schedulers": [...]}``, ``{"do": "kernel", "t_end": s}`` or
    ``{"do": "sweep", "t_end": s, "scheduler": name, "workers": n}``."""
    if cmd["do"] == "warm":
        return warm(cmd["schedulers"])
    sweep = bench_sweep(cmd["t_end"])
    if cmd["do"] == "kernel":
        return kernel_run(sweep)
    return sweep_run(sweep, cmd["scheduler"], cmd["workers"])


class Local:
    """Jobs run in this process (the checkout this script imports)."""

    label = "this checkout"

    def __call__(self, cmd: dict) -> dict:
        return job(cmd)

    def close(self) -> None:
        pass


class Remote:
    """Jobs run in a server process importing ``cpd_sweep`` from ``checkout`` (its root)."""

    def __init__(self, checkout: str | Path, label: str):
        self.label = label
        env = {**os.environ, "PYTHONPATH": str(Path(checkout).resolve())}
        self.proc = subprocess.Popen([sys.executable, __file__, "--serve"], env=env,
                                     stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True,
                                     cwd=str(Path(__file__).parent))
        self.where = self({"do": "where"})["cpd_sweep"]

    def __call__(self, cmd: dict) -> dict:
        self.proc.stdin.write(json.dumps(cmd) + "\n")
        self.proc.stdin.flush()
        line = self.proc.stdout.readline()
        if not line:
            raise RuntimeError(f"{self.label}: the server process died ({cmd})")
        out = json.loads(line)
        if "error" in out:
            raise RuntimeError(f"{self.label}: {out['error']}")
        return out

    def close(self) -> None:
        self.proc.stdin.close()
        self.proc.wait(60)


def serve() -> None:
    """The server loop: a JSON job per line on stdin, its JSON result per line on stdout."""
    # anything the jobs print must not mix with the replies, from Python or from a child
    # process (which inherits fd 1): the replies go to a copy of fd 1, fd 1 becomes stderr
    out = os.fdopen(os.dup(1), "w")
    sys.stdout.flush()
    os.dup2(2, 1)
    sys.stdout = sys.stderr
    for line in sys.stdin:
        cmd = json.loads(line)
        try:
            if cmd["do"] == "where":
                import cpd_sweep
                res = {"cpd_sweep": os.path.dirname(cpd_sweep.__file__)}
            else:
                res = job(cmd)
        except Exception as exc:  # noqa: BLE001 (reported to the driver)
            res = {"error": f"{type(exc).__name__}: {exc}"}
        out.write(json.dumps(res) + "\n")
        out.flush()


if __name__ == "__main__" and sys.argv[1:] == ["--serve"]:
    serve()
