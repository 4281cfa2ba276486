"""Sweep files: TOML -> a validated :class:`Sweep` (the syntax is documented in docs/sweeps.md).

Tables: ``[sweep]`` (name, description, preset), ``[params]`` (overrides of the preset, SI),
``[axes]`` (one entry per output dimension), ``[solver]``, ``[output]`` (summary, traces,
stride, reference, save_state, audit_points, analysis: "simulation" or "stability"), ``[compute]``
(scheduler, workers, chunk_size), an optional ``[severity]`` grading table, an optional ``[initial]`` (``from_file``, ``point``: every
point with ``initial_state = "file"`` starts from that saved state, as a case file does) and an
optional ``[continuation]`` (:mod:`cpd_sweep.sweep.continuation`). The
axes are parsed by :mod:`cpd_sweep.sweep.axes`. Every unknown key, empty axis or impossible
value raises ``ValueError`` naming its key path, and every grid point's parameters are
validated, before anything is compiled or run.
"""
from __future__ import annotations

import hashlib
import re
from dataclasses import dataclass, replace
from pathlib import Path

from cpd_sweep.config import (
    check_preset,
    file_epoch,
    make_solver,
    merged_params,
    parse_initial,
    parse_toml,
    read_text,
)
from cpd_sweep.io import results_format
from cpd_sweep.model.grading import SeverityTable, load_table
from cpd_sweep.model.linear import STEADY_KEYS, check_steady
from cpd_sweep.model.metrics import SUMMARY_NAMES
from cpd_sweep.model.outputs import TRACE_NAMES
from cpd_sweep.model.params import check_keys, check_table, suggest
from cpd_sweep.model.point import check_start
from cpd_sweep.model.root_dataset import ROOT_NAMES
from cpd_sweep.model.solver import Output, Solver, chosen_step
from cpd_sweep.model.state import State, read_state
from cpd_sweep.sweep.audit import audit_count
from cpd_sweep.sweep.axes import MAX_POINTS, parse_axes
from cpd_sweep.sweep.continuation import Continuation, parse_continuation, point_solver
from cpd_sweep.sweep.grid import Grid, validate_points, validate_steady

TABLES = ("sweep", "params", "axes", "solver", "output", "compute", "severity", "initial",
          "continuation")
HEAD_KEYS = ("name", "description", "preset")
OUTPUT_KEYS = ("summary", "traces", "stride", "reference", "save_state", "analysis", "path",
               "audit_points", "time_epoch")
ANALYSES = ("simulation", "stability")
# tables that mean nothing to the linear analysis: refused with output.analysis = "stability"
NOT_FOR_STABILITY = ("solver", "continuation", "initial", "severity")
COMPUTE_KEYS = ("scheduler", "workers", "chunk_size")
SCHEDULERS = ("distributed", "synchronous", "threads", "processes")
TRACEABLE = TRACE_NAMES[1:]  # row 0 is time, always the coordinate


@dataclass(frozen=True)
class Compute:
    """Where to run: ``scheduler`` (distributed, synchronous, threads, processes, or the
    address of a running dask scheduler), ``workers`` (local worker processes or threads) and
    ``chunk_size`` (points per task, or "auto")."""

    scheduler: str = "threads"  # the kernels release the GIL (benchmarks/README.md, "Short sweeps")
    workers: int = 2
    chunk_size: int | str = "auto"


@dataclass(frozen=True)
class SweepOutput:
    """What goes into the results file: summary names, trace names, trace stride (steps),
    the reference point of ``rop_gain`` (axis name -> coordinate value) or None, and whether
    the points' final states are saved (``sweep.states``); ``analysis``: "simulation" (each
    point runs ``run_point``) or "stability" (each point's leading characteristic root,
    ``model.root_dataset.leading_root``; ``summary`` is then :data:`ROOT_NAMES`); ``path``:
    the results path when the command line gives none (``.nc`` or ``.zarr``; "" for
    results/<name>.nc); ``audit_points``: ok points rerun at dt/2 after the sweep, the
    largest relative change of each summary stored as attributes (``sweep.audit``);
    ``time_epoch``: "" (time in s), or the UDUNITS epoch of the file's calendar-form time
    axis (:mod:`cpd_sweep.calendar_time`)."""

    summary: tuple = SUMMARY_NAMES
    traces: tuple = ()
    stride: int = 10
    reference: dict | None = None
    save_state: bool = False
    analysis: str = "simulation"
    path: str = ""
    audit_points: int = 0
    time_epoch: str = ""

    @property
    def kernel_output(self) -> Output:
        # stride 0 makes the kernel keep no trace at all: summaries only, no memory per step
        return Output(stride=self.stride if self.traces else 0)


@dataclass(frozen=True)
class Sweep:
    """A parsed, validated sweep file; ``text`` and ``sha256`` identify it for ``--resume``."""

    name: str
    description: str
    preset: str | None
    grid: Grid
    solver: Solver
    output: SweepOutput
    compute: Compute
    severity: SeverityTable | None
    text: str
    sha256: str
    path: str = ""
    start: State | None = None  # the saved state of [initial] from_file
    continuation: Continuation | None = None  # the [continuation] table
    summaries: tuple = ()  # user summaries of the Python API (sweep.summaries.UserSummary)


def is_address(s: str) -> bool:
    """True for a dask scheduler address: ``tcp://host:port`` or ``host:port``."""
    return "://" in s or re.fullmatch(r"[\w.\-]+:\d+", s) is not None


def check_scheduler(value, key: str = "compute.scheduler") -> None:
    """Raise ValueError naming ``key`` unless ``value`` is a known scheduler or an address."""
    if not isinstance(value, str) or not (value in SCHEDULERS or is_address(value)):
        raise ValueError(f"{key} = {value!r}: must be one of {', '.join(SCHEDULERS)} or a "
                         "scheduler address tcp://host:port")


def _parse_output(table, grid: Grid) -> SweepOutput:
    check_keys(table, OUTPUT_KEYS, "output.")
    path = table.get("path", "")
    if not isinstance(path, str):
        raise ValueError(f"output.path = {path!r}: must be a path string, e.g. "
                         "\"results/x.zarr\"")
    if path:
        results_format(path, "output.path")
    analysis = table.get("analysis", "simulation")
    if analysis not in ANALYSES:
        raise ValueError(f"output.analysis = {analysis!r}: must be one of "
                         f"{', '.join(map(repr, ANALYSES))}")
    if analysis == "stability":
        for key in table:
            if key not in ("analysis", "path"):
                raise ValueError(f"output.{key}: means nothing with output.analysis = "
                                 "\"stability\" (every point writes growth_rate, frequency "
                                 "and unstable_roots of its leading root); remove it")
        return SweepOutput(summary=ROOT_NAMES, analysis="stability", path=path)
    out = {}
    for key, allowed in (("summary", SUMMARY_NAMES), ("traces", TRACEABLE)):
        names = table.get(key, list(SweepOutput.summary) if key == "summary" else [])
        if not isinstance(names, list) or not all(isinstance(n, str) for n in names):
            raise ValueError(f"output.{key}: must be a list of names from: {', '.join(allowed)}")
        for n in names:
            if n not in allowed:
                raise ValueError(f"output.{key}: unknown name {n!r}{suggest(n, allowed)}; "
                                 f"allowed: {', '.join(allowed)}")
        if len(set(names)) != len(names):
            raise ValueError(f"output.{key}: repeated name")
        out[key] = tuple(names)
    stride = table.get("stride", SweepOutput.stride)
    if isinstance(stride, bool) or not isinstance(stride, int) or stride < 1:
        raise ValueError(f"output.stride = {stride!r}: must be a whole number of steps >= 1")
    ref = table.get("reference")
    if ref is not None:
        if not isinstance(ref, dict) or not ref:
            raise ValueError("output.reference: must be a table of axis = value, e.g. "
                             "reference = {mode = \"none\"}")
        axes = {a.name: a for a in grid.axes}
        ref = dict(ref)
        for key, val in ref.items():
            if key not in axes:
                raise ValueError(f"output.reference.{key}: not an axis{suggest(key, axes)}; "
                                 f"axes: {', '.join(axes)}")
            match = [] if isinstance(val, bool) else [v for v in axes[key].values if v == val]
            if not match:
                raise ValueError(f"output.reference.{key} = {val!r}: not a value of the axis; "
                                 f"values: {', '.join(map(str, axes[key].values))}")
            ref[key] = match[0]
    save = table.get("save_state", False)
    if not isinstance(save, bool):
        raise ValueError(f"output.save_state = {save!r}: must be true or false")
    return SweepOutput(out["summary"], out["traces"], stride, ref, save, path=path,
                       audit_points=audit_count(table.get("audit_points", 0)),
                       time_epoch=file_epoch(table))


def is_chunk_size(value) -> bool:
    """A valid chunk size (points per task): a whole number >= 1, or "auto"."""
    return value == "auto" or (isinstance(value, int) and not isinstance(value, bool)
                               and value >= 1)


def _parse_compute(table) -> Compute:
    check_keys(table, COMPUTE_KEYS, "compute.")
    c = Compute(**table)
    check_scheduler(c.scheduler)
    if isinstance(c.workers, bool) or not isinstance(c.workers, int) or c.workers < 1:
        raise ValueError(f"compute.workers = {c.workers!r}: must be a whole number >= 1")
    if not is_chunk_size(c.chunk_size):
        raise ValueError(f"compute.chunk_size = {c.chunk_size!r}: must be a whole number >= 1 "
                         "or \"auto\"")
    return c


def _parse_severity(table) -> SeverityTable:
    if not isinstance(table, dict):
        raise ValueError("severity: must be a table shaped like severity_table.toml")
    body = {k: v for k, v in table.items() if k != "description"}
    return load_table({"severity": body,
                       "description": str(table.get("description", "from the sweep file"))})


def parse_sweep(text: str, path: str = "", max_points: int = MAX_POINTS) -> Sweep:
    """Parse and validate a sweep file's text (``path`` only labels the result); a grid of
    more than ``max_points`` points is refused before its points are listed."""
    doc = parse_toml(text)
    if "case" in doc and "sweep" in doc:
        raise ValueError("case: a file is either a case ([case]) or a sweep ([sweep]), not both")
    if "case" in doc:
        raise ValueError("case: this is a case file (one run), not a sweep file ([sweep] and "
                         "[axes]); run it with `python -m cpd_sweep run FILE`")
    return build_sweep(doc, text, path, max_points)


def build_sweep(doc: dict, text="", path: str = "", max_points: int = MAX_POINTS,
                summaries: tuple = ()) -> Sweep:
    """The one validation path of a sweep: the tables of a sweep file as a dict (``[sweep]``,
    ``[params]``, ``[axes]``, ...) -> a validated :class:`Sweep`. :func:`parse_sweep` (a file)
    and ``sweep.api.make_sweep`` (Python arguments) both come here. ``text`` identifies the
    sweep (``sweep_toml``, sha256 for ``--resume``); a callable is given the doc once it is
    valid and returns the text. ``summaries``: user summaries (``sweep.summaries``)."""
    check_keys(doc, TABLES, "")
    for table in ("sweep", "params", "solver", "output", "compute", "continuation"):
        check_table(doc.get(table, {}), table + ".")
    stability = doc.get("output", {}).get("analysis") == "stability"
    for table in NOT_FOR_STABILITY if stability else ():
        if table in doc:
            raise ValueError(f"{table}: means nothing with output.analysis = \"stability\" "
                             "(the linear analysis about steady drilling runs no time "
                             "integration and starts from no state); remove the table")
    head = doc.get("sweep", {})
    check_keys(head, HEAD_KEYS, "sweep.")
    name = head.get("name", Path(path).stem if path else "sweep")
    if not isinstance(name, str) or not re.fullmatch(r"[A-Za-z0-9_.\-]+", name):
        raise ValueError(f"sweep.name = {name!r}: letters, digits, '_', '-', '.' only "
                         "(it names the results file)")
    preset = head.get("preset")
    check_preset(preset, "sweep.preset")
    base = doc.get("params", {})
    from_file, point = parse_initial(doc.get("initial"), base)
    merged_params(preset, base)  # [params] alone, so its errors name params.<key>
    axes = parse_axes(doc.get("axes"), base, max_points)
    if (from_file is not None and "initial_state" not in base
            and not any("initial_state" in a.sets for a in axes)):
        base = dict(base, initial_state="file")  # [initial] alone: every point from the file
    grid = Grid(axes, dict(base))
    starts = [base.get("initial_state")] + [v for a in grid.axes
                                            for v in a.sets.get("initial_state", ())]
    if "file" in starts and from_file is None:
        raise ValueError("initial_state = \"file\": name the file in [initial] from_file = "
                         "\"results/x.nc\"")
    solver = make_solver(doc.get("solver", {}))
    output = _parse_output(doc.get("output", {}), grid)
    if output.traces and chosen_step(solver.dt):
        raise ValueError("output.traces: needs a fixed solver.dt, so that every point has the "
                         "same time samples")
    severity = _parse_severity(doc["severity"]) if "severity" in doc else None
    compute = _parse_compute(doc.get("compute", {}))
    validate_points(grid, preset)
    if output.analysis == "stability":  # refused here: no point without a steady state runs
        validate_steady(grid, preset, STEADY_KEYS, check_steady)
    continuation = None
    if "continuation" in doc:
        if doc.get("output", {}).get("save_state") is False:
            raise ValueError("output.save_state = false: a continuation sweep always saves its "
                             "points' final states (each point starts from the one before, "
                             "--resume from the journal's); remove the key")
        if output.audit_points:
            raise ValueError("output.audit_points: not with [continuation] (each point starts "
                             "from the one before, so one point alone cannot be rerun)")
        continuation, grid = parse_continuation(doc["continuation"], grid, preset, solver,
                                                output)
        output = replace(output, save_state=True)
    if callable(text):
        text = text(doc)
    digest = hashlib.sha256(text.encode())
    start = None
    if from_file is not None and output.traces:
        raise ValueError("output.traces: a sweep started from [initial] from_file keeps "
                         "summaries only for now (the results' time axis starts at 0)")
    if from_file is not None:  # its content is part of the sweep's identity (--resume)
        start = read_state(from_file, point)
        src = Path(from_file)  # a file, or a zarr store (a folder): every file in it
        for part in sorted(src.rglob("*")) if src.is_dir() else [src]:
            if part.is_file():
                digest.update(part.read_bytes())
        first = merged_params(preset, grid.overrides(0), prefix="")
        if first.initial_state == "file":  # a continuation point runs t_end from its start
            check_start(first, solver if continuation is None
                        else point_solver(solver, start.time), start)
    return Sweep(name, str(head.get("description", "")), preset, grid, solver, output, compute,
                 severity, text, digest.hexdigest(), str(path), start, continuation,
                 tuple(summaries))


def load_sweep(path: str | Path, max_points: int = MAX_POINTS) -> Sweep:
    """Read and validate a sweep file (see :func:`parse_sweep`)."""
    path = Path(path)
    return parse_sweep(read_text(path), str(path), max_points)
