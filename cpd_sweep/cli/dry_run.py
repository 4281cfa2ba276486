"""``run --dry-run`` / ``sweep --dry-run``: what a sweep would cost, without running it."""
from __future__ import annotations



def dry_run(sweep, args, chunk_size=None) -> int:
    """``--dry-run``: the grid, cost, output size and memory of a sweep; runs nothing;
    ``chunk_size``: ``--chunk-size`` checked (None, "auto" or a whole number)."""
    from cpd_sweep.sweep.schedule import _duration
    from cpd_sweep.sweep.grid import NS_PER_STATE_STEP, point_costs
    from cpd_sweep.sweep.preflight import available_memory, check_sweep, format_bytes, sweep_memory
    from cpd_sweep.sweep.store import header_for
    from cpd_sweep.sweep.sweepfile import Compute, is_address
    grid, out = sweep.grid, sweep.output
    c = sweep.compute
    sched = args.scheduler or c.scheduler
    workers = 1 if sched == "synchronous" else args.workers or c.workers
    from cpd_sweep.sweep.engine import default_output
    target = args.output or default_output(sweep)
    compute = Compute(sched, workers, chunk_size or c.chunk_size)
    stability = out.analysis == "stability"
    costs = None if stability else point_costs(grid, sweep.preset, sweep.solver, exact=True)
    print(f"{sweep.name}: {sweep.description} ({args.file}, sha256 {sweep.sha256[:12]})")
    print(f"grid: {grid.size} points = " + " x ".join(f"{a.name} {len(a)}" for a in grid.axes))
    for a in grid.axes:
        print(f"  {a.name}" + (f" [{a.units}]" if a.units else "") + f": {_listed(a.values)}")
        for key, zipped in a.sets.items():
            if key != a.name:
                print(f"    {key}: {_listed(zipped)}")
    if stability:
        return _dry_run_roots(sweep, target, compute)
    s = sweep.solver
    print(f"solver: dt {s.dt} s, t_end {s.t_end} s, t_transient {s.t_transient} s")
    parallel = grid.size
    if sweep.continuation is not None:
        cont = sweep.continuation
        parallel = grid.size // len(grid.axes[grid.dims.index(cont.axis)])
        print(f"continuation: along {cont.axis}, {cont.direction}: {parallel} lines of "
              f"{grid.size // parallel} points, each point t_end from the end of the one before")
    nodes = sorted({int(n) // 4 for n in costs.n_states})
    print(f"cost: {costs.total_steps:.4g} steps, {costs.state_steps:.4g} state-steps "
          f"(steps x states summed over points; nodes {nodes[0]}"
          + (f"-{nodes[-1]}" if len(nodes) > 1 else "") + ")")
    wall = costs.seconds() / min(workers, parallel) if not is_address(sched) else None
    print(f"time: roughly {_duration(costs.seconds())} of kernel time at {NS_PER_STATE_STEP:g} ns"
          f" per state-step" + (f", {_duration(wall)} on {workers} worker(s)" if wall else ""))
    n_time = header_for(sweep)["n_time"]
    n_vars = len(out.summary) + 9 + (1 if out.reference else 0)  # + grades, status, dt...
    size = grid.size * (8 * n_vars + 4 * len(out.traces) * n_time)
    print(f"output: {target}: "
          f"{len(out.summary)} summaries, {len(out.traces)} traces x {n_time} samples, "
          f"about {size / 1e6:.3g} MB before compression")
    driver, on_workers = sweep_memory(sweep, compute)
    free = available_memory()
    print(f"memory: about {format_bytes(driver + on_workers)} (results {format_bytes(driver)}, "
          f"local workers {format_bytes(on_workers)})"
          + (f", {format_bytes(free)} available" if free is not None else ""))
    alike = "" if costs.count == 1 else f" (and {costs.count - 1} more points alike)"
    for index, msg in list(costs.errors.items())[:20]:
        print(f"will fail: {grid.describe(index)}: {msg}{alike}")
    if len(costs.errors) > 20:
        print(f"will fail: ... and {(len(costs.errors) - 20) * costs.count} more points")
    check_sweep(sweep, target, compute)  # what the run would refuse: after the report
    return 0


def _dry_run_roots(sweep, target, compute) -> int:
    """The rest of the dry run of a stability sweep: no time steps, a time per point."""
    from cpd_sweep.sweep.preflight import check_sweep
    from cpd_sweep.sweep.schedule import ROOT_POINT_S, _duration
    n = sweep.grid.size
    print("analysis: stability (the leading characteristic root of steady drilling per point)")
    print(f"time: roughly {_duration(n * ROOT_POINT_S)} at {ROOT_POINT_S:g} s per point, "
          f"{_duration(n * ROOT_POINT_S / min(compute.workers, n))} on {compute.workers} "
          "worker(s)")
    print(f"output: {target}: growth_rate, frequency, unstable_roots, about "
          f"{n * 25 / 1e6:.3g} MB before compression")
    check_sweep(sweep, target, compute)
    return 0


def _listed(values, head: int = 6, tail: int = 3) -> str:
    """Axis values for the dry run: all of them, or the first and last few of a long axis."""
    def fmt(v):
        return repr(v) if isinstance(v, str) else f"{v:g}"
    if len(values) <= head + tail + 1:
        return ", ".join(map(fmt, values))
    return (", ".join(map(fmt, values[:head])) + f", ... ({len(values) - head - tail} more), "
            + ", ".join(map(fmt, values[-tail:])))
