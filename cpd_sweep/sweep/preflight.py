"""Checks before computing: what would otherwise fail late, after minutes of work, or crash.

- the output path: not a directory, in a folder this process can write (tried, not guessed
  from permission bits, so it also holds for root and read-only file systems);
- the memory a run needs (traces, result arrays, the stability limit's dense eigenproblem)
  against the memory available now, with the number and the way out in the message;
- the solver settings (finite ``t_end`` and ``dt``, a step count the kernel can hold) and, for
  one run, ``dt`` against the RK4 stability limit.

:func:`check_case` runs before a case is computed (``run.run_case``, the command line),
:func:`check_sweep` before a sweep creates its journal (``sweep.execute``). Each raises
ValueError; :class:`PathError` (a ValueError) for the output path, whose message starts with
the path instead of a key of the input file.
"""
from __future__ import annotations

import math
import os
import tempfile
from pathlib import Path

from cpd_sweep.config import merged_params
from cpd_sweep.io import results_format
from cpd_sweep.model.outputs import N_TRACES
from cpd_sweep.model.plan import plan_point, state_size
from cpd_sweep.model.solver import check_output, check_solver
from cpd_sweep.sweep.grid import cost_groups
from cpd_sweep.sweep.store import header_for
from cpd_sweep.sweep.sweepfile import check_scheduler, is_address

# The stability limit solves, per channel, the eigenvalues of a dense (2n x 2n) float64
# matrix: the matrix, LAPACK's copy and workspace, and the stiffness and damping matrices
# they are built from come to about 32 (2n)^2 bytes at the peak (rounded up).
EIGEN_BYTES_PER_NODE2 = 128
# Driver bytes per grid point besides its traces: its task input, journal record and result
# variables (measured with tracemalloc on 10^5 points without traces: 1.5 kB at the peak).
POINT_BYTES = 2048


class PathError(ValueError):
    """A path given by the user cannot be used; the message starts with the path."""


def available_memory() -> int | None:
    """Bytes of memory available to a new allocation now (Linux MemAvailable), or None."""
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemAvailable:"):
                return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (AttributeError, OSError, ValueError):
        return None


def format_bytes(n: float) -> str:
    """``1.02 TiB``, ``512 MiB``..."""
    for unit in ("B", "KiB", "MiB", "GiB", "TiB", "PiB"):
        if n < 1024 or unit == "PiB":
            return f"{n:.3g} {unit}"
        n /= 1024
    return f"{n:.3g} PiB"  # pragma: no cover (the loop returns)


def check_memory(need: float, subject: str, what: str, way_out: str) -> None:
    """Raise ValueError ``subject: <what> need about N of memory, M available; way_out`` if
    ``need`` bytes exceed the memory available (no check where that is unknown)."""
    free = available_memory()
    if free is not None and need > free:
        raise ValueError(f"{subject}: {what} need about {format_bytes(need)} of memory, "
                         f"{format_bytes(free)} available; {way_out}")


def check_output_path(path: str | Path) -> None:
    """Raise :class:`PathError` unless a results file can be written at ``path``: a known
    suffix (``io.RESULT_SUFFIXES``; else ValueError naming ``-o``), not a directory (but for
    a zarr store), and the folder (or, if it does not exist yet, the nearest existing parent, where
    it will be created) takes a new file, tried with a temporary file that is removed again."""
    path = Path(path)
    zarr = path.suffix.lower() == ".zarr"
    if zarr and path.is_dir():  # a zarr store is a folder: replaced (or resumed) as a whole
        folder = path.absolute().parent
    elif path.is_dir():
        raise PathError(f"{path}: is a directory; the results go to a file: give a file name "
                        f"such as {path / 'results.nc'}")
    elif path.exists() and not path.is_file():
        raise PathError(f"{path}: exists and is not a regular file; give a file name")
    else:
        folder = path.absolute().parent
    results_format(path)  # an unknown suffix: ValueError naming -o and the allowed ones
    while not folder.exists():
        folder = folder.parent
    if not folder.is_dir():
        raise PathError(f"{path}: {folder} is a file, not a folder; give a path in a folder")
    try:
        fd, probe = tempfile.mkstemp(prefix=".cpd_sweep_write_test.", dir=folder)
    except OSError as exc:
        raise PathError(f"{path}: cannot write in the folder {folder} "
                        f"({exc.strerror or exc}); give an output path in a writable folder "
                        "(-o)") from None
    os.close(fd)
    os.unlink(probe)


def _check_eigen_memory(p, n_nodes: int) -> None:
    check_memory(EIGEN_BYTES_PER_NODE2 * n_nodes ** 2,
                 "params.lumped" if p.lumped is not None
                 else f"params.element_length = {p.element_length!r} m",
                 f"a string of {n_nodes} nodes: the stability limit's dense eigenproblems",
                 "use longer elements (fewer nodes)")


def check_run(p, solver, output) -> float:
    """Check one run before it is computed (solver, stride, memory, ``dt`` against the
    stability limit); return its step [s]."""
    check_solver(solver)
    check_output(output)
    _check_eigen_memory(p, plan_point(p).n_nodes)
    plan = plan_point(p, solver)
    if plan.error:
        raise ValueError(plan.error)
    dt, n_steps = plan.dt, plan.n_steps
    n_out = n_steps // output.stride + 1 if output.stride > 0 else 0
    check_memory(8.0 * N_TRACES * n_out, f"solver.t_end = {solver.t_end!r} s",
                 f"the traces ({N_TRACES} x {n_out} samples at dt = {dt:.3g} s, "
                 f"stride {output.stride})",
                 "keep fewer samples (a larger output.stride, or output.stride = 0 for the "
                 "summaries only) or shorten solver.t_end")
    return dt


def check_case(case, out: str | Path) -> float:
    """Check a case (``config.Case``) and its output path before it runs; return the step."""
    check_output_path(out)
    return check_run(case.params, case.solver, case.output)


def sweep_memory(sweep, compute) -> tuple[int, int]:
    """Bytes a sweep needs ``(driver, local workers)``: the driver holds every point's journal
    record and result arrays, each local worker one run's float64 traces, its chunk's records
    and the stability eigenproblem of the largest string. A scheduler address means the workers'
    memory is elsewhere (0). Raises ValueError if one string's eigenproblem cannot fit."""
    grid, output = sweep.grid, sweep.output
    n_nodes = 0
    for index in cost_groups(grid, sweep.solver)[0].tolist():  # one point per string
        p = merged_params(sweep.preset, grid.overrides(index), prefix="")
        n_nodes = max(n_nodes, plan_point(p).n_nodes)
        _check_eigen_memory(p, n_nodes)
    n_time = header_for(sweep)["n_time"]
    k = len(output.traces)
    driver = grid.size * (n_time * (8 + 8 * k) + POINT_BYTES + _state_bytes(sweep))
    if is_address(compute.scheduler):
        return driver, 0
    n_workers = 1 if compute.scheduler == "synchronous" else compute.workers
    chunk = (compute.chunk_size if compute.chunk_size != "auto"
             else math.ceil(grid.size / n_workers))
    per_worker = (8 * N_TRACES * n_time + min(chunk, grid.size) * n_time * (8 + 4 * k)
                  + EIGEN_BYTES_PER_NODE2 * n_nodes ** 2)
    return driver, min(n_workers, grid.size) * per_worker


def _state_bytes(sweep) -> int:
    """Bytes of the largest final state a point saves (0 without ``output.save_state``): the
    driver holds one per point, in its record and in the results' state_* variables."""
    if not sweep.output.save_state:
        return 0
    most = 0
    for index in cost_groups(sweep.grid, sweep.solver)[0].tolist():  # one per string and dt
        p = merged_params(sweep.preset, sweep.grid.overrides(index), prefix="")
        plan = plan_point(p, sweep.solver)
        if not plan.error:
            most = max(most, state_size(p, sweep.solver, plan.dt))
    return 2 * 8 * most


def check_sweep(sweep, out: str | Path, compute) -> None:
    """Check a sweep before it starts (before its journal exists): the output path, and that
    :func:`sweep_memory` fits in the memory available. ``compute`` is the
    ``sweepfile.Compute`` the sweep runs with (scheduler, workers, chunk size)."""
    check_scheduler(compute.scheduler, "scheduler")  # a Python argument; the CLI checked its own
    check_output_path(out)
    driver, workers = sweep_memory(sweep, compute)
    check_memory(driver + workers, f"solver.t_end = {sweep.solver.t_end!r} s",
                 f"{sweep.grid.size} points x {len(sweep.output.traces)} traces x "
                 f"{header_for(sweep)['n_time']} samples (results {format_bytes(driver)}, local workers "
                 f"{format_bytes(workers)})",
                 "keep fewer samples (a larger output.stride, fewer output.traces), shorten "
                 "solver.t_end or run fewer points")

