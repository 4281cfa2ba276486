"""Sweep files: TOML -> a validated :class:`Sweep` (the syntax is documented in docs/sweeps.md).

Tables: ``[sweep]`` (name, description, preset), ``[params]`` (overrides of the preset, SI),
``[axes]`` (one entry per output dimension), ``[solver]``, ``[output]`` (summary, traces,
stride, reference), ``[compute]`` (scheduler, workers, chunk_size), an optional
``[severity]`` grading table and an optional ``[initial]`` (``from_file``, ``point``: every
point with ``initial_state = "file"`` starts from that saved state, as a case file does). Every unknown key, empty axis or impossible value raises
``ValueError`` naming its key path, and every grid point's parameters are validated, before
anything is compiled or run.
"""
from __future__ import annotations

import hashlib
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cpd_sweep.config import (
    check_preset,
    make_solver,
    merged_params,
    parse_initial,
    parse_toml,
    read_text,
)
from cpd_sweep.model.grading import SeverityTable, load_table
from cpd_sweep.model.metrics import SUMMARY_NAMES
from cpd_sweep.model.outputs import TRACE_NAMES
from cpd_sweep.model.params import FIELDS, check_keys, check_value, suggest
from cpd_sweep.model.point import check_start
from cpd_sweep.model.solver import Output, Solver
from cpd_sweep.model.state import State, read_state
from cpd_sweep.sweep.grid import Axis, Grid, field_of, same_parameter, validate_points

TABLES = ("sweep", "params", "axes", "solver", "output", "compute", "severity", "initial")
HEAD_KEYS = ("name", "description", "preset")
OUTPUT_KEYS = ("summary", "traces", "stride", "reference")
COMPUTE_KEYS = ("scheduler", "workers", "chunk_size")
SCHEDULERS = ("distributed", "synchronous", "threads", "processes")
RANGE_KEYS = ("start", "stop", "num")
# Grids above this many points are refused (``--max-points`` / ``max_points=`` raise it): a
# point costs the driver about 1 kB of journal and result arrays besides its traces, and every
# point is listed once when the run starts.
MAX_POINTS = 10 ** 6
AXIS_KEYS = ("values", "labels", "tie") + RANGE_KEYS
TRACEABLE = TRACE_NAMES[1:]  # row 0 is time, always the coordinate
# Names a label axis may not take: they are variables of the results file.
RESERVED = set(SUMMARY_NAMES) | set(TRACE_NAMES) | set(FIELDS) | {
    "status", "message", "dt", "n_steps", "n_nodes", "history_out_of_range", "rop_gain",
    "axial_level", "torsional_level", "axial_band", "torsional_band", "rotary_speed_rpm"}


@dataclass(frozen=True)
class Compute:
    """Where to run: ``scheduler`` (distributed, synchronous, threads, processes, or the
    address of a running dask scheduler), ``workers`` (local worker processes or threads) and
    ``chunk_size`` (points per task, or "auto")."""

    scheduler: str = "distributed"
    workers: int = 2
    chunk_size: int | str = "auto"


@dataclass(frozen=True)
class SweepOutput:
    """What goes into the results file: summary names, trace names, trace stride (steps),
    and the reference point of ``rop_gain`` (axis name -> coordinate value) or None."""

    summary: tuple = SUMMARY_NAMES
    traces: tuple = ()
    stride: int = 10
    reference: dict | None = None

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



def is_address(s: str) -> bool:
    """True for a dask scheduler address: ``tcp://host:port`` or ``host:port``."""
    return "://" in s or re.fullmatch(r"[\w.\-]+:\d+", s) is not None


def check_scheduler(value, key: str = "compute.scheduler") -> None:
    """Raise ValueError naming ``key`` unless ``value`` is a known scheduler or an address."""
    if not isinstance(value, str) or not (value in SCHEDULERS or is_address(value)):
        raise ValueError(f"{key} = {value!r}: must be one of {', '.join(SCHEDULERS)} or a "
                         "scheduler address tcp://host:port")


def _values(spec, where: str, max_points: int = MAX_POINTS) -> list:
    """An axis's values: a list, or a ``{start, stop, num}`` table (inclusive linspace) of at
    most ``max_points`` values (checked before anything is allocated)."""
    if isinstance(spec, dict):
        check_keys(spec, RANGE_KEYS, where + ".")
        missing = [k for k in RANGE_KEYS if k not in spec]
        if missing:
            raise ValueError(f"{where}: a range needs start, stop and num; missing "
                             f"{', '.join(missing)}")
        num = spec["num"]
        if isinstance(num, bool) or not isinstance(num, int) or num < 1:
            raise ValueError(f"{where}.num = {num!r}: must be a whole number >= 1")
        if num > max_points:
            raise ValueError(f"{where}.num = {num!r}: more values than the grid may have points "
                             f"({max_points}, --max-points; max_points= in Python)")
        for k in ("start", "stop"):
            if isinstance(spec[k], bool) or not isinstance(spec[k], (int, float)) \
                    or not np.isfinite(spec[k]):
                raise ValueError(f"{where}.{k} = {spec[k]!r}: must be a finite number")
        return [float(v) for v in np.linspace(spec["start"], spec["stop"], num)]
    if not isinstance(spec, list):
        raise ValueError(f"{where}: must be a list of values or a {{start, stop, num}} table")
    if not spec:
        raise ValueError(f"{where}: empty axis; give at least one value")
    return list(spec)


def _checked(name: str, values: list, where: str) -> list:
    f = field_of(name)
    return [check_value(f"{where}[{i}]", f, v) for i, v in enumerate(values)]


def _parse_axis(name: str, spec, where: str, max_points: int) -> Axis:
    shorthand = not isinstance(spec, dict)  # `name = [...]`: errors name `axes.<name>`
    if shorthand:
        spec = {"values": spec}
    labelled = "labels" in spec
    if labelled:
        if field_of(name) is not None:
            raise ValueError(f"{where}: {name!r} is a parameter; a parameter axis takes "
                             "values = [...] or {start, stop, num}, not labels")
        if not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", name) or name in RESERVED:
            raise ValueError(f"{where}: a label axis needs a plain name that is not a "
                             "parameter or output variable (e.g. mode)")
        for k in ("values", "tie") + RANGE_KEYS:
            if k in spec:
                raise ValueError(f"{where}.{k}: a label axis takes labels and zipped "
                                 "parameters only")
        coord = _values(spec["labels"], where + ".labels", max_points)
        if not all(isinstance(v, str) and v for v in coord):
            raise ValueError(f"{where}.labels: must be non-empty strings")
    else:
        if field_of(name) is None:
            raise ValueError(f"{where}: unknown parameter{suggest(name, list(FIELDS))}; "
                             "(for a label axis give labels = [...] and zipped parameters)")
        if name in ("sections", "lumped"):
            raise ValueError(f"{where}: {name} cannot be swept; sweep pipe_length etc.")
        ranged = [k for k in RANGE_KEYS if k in spec]
        if "values" in spec and ranged:
            raise ValueError(f"{where}: give values or {{start, stop, num}}, not both")
        if "values" in spec:
            raw = _values(spec["values"], where if shorthand else where + ".values", max_points)
        elif ranged:
            raw = _values({k: spec[k] for k in RANGE_KEYS if k in spec}, where, max_points)
        else:
            raise ValueError(f"{where}: needs values = [...], {{start, stop, num}} or labels")
        coord = _checked(name, raw, where)
    sets = {} if labelled else {name: coord}
    for key, val in spec.items():
        if key in AXIS_KEYS:
            continue
        if field_of(key) is None or key in ("sections", "lumped"):
            raise ValueError(f"{where}.{key}: unknown key{suggest(key, list(FIELDS))}; an axis "
                             f"takes {', '.join(AXIS_KEYS)} and zipped parameter lists")
        zipped = _checked(key, _values(val, f"{where}.{key}", max_points), f"{where}.{key}")
        if len(zipped) != len(coord):
            raise ValueError(f"{where}.{key}: has {len(zipped)} values, the axis has "
                             f"{len(coord)}; zipped lists go along the axis one to one")
        sets[key] = zipped
    tie = spec.get("tie", {})
    if not isinstance(tie, dict):
        raise ValueError(f"{where}.tie: must be a table, e.g. tie = {{contact_stress = "
                         f"{name!r}}}")
    for key, rule in tie.items():
        f = field_of(key)
        if f is None or f.choices is not None or field_of(name).choices is not None:
            raise ValueError(f"{where}.tie.{key}: can only tie a numeric parameter to a "
                             f"numeric axis{suggest(key, list(FIELDS))}")
        if rule == name:
            factor = 1.0
        elif isinstance(rule, (int, float)) and not isinstance(rule, bool):
            factor = float(rule)
        else:
            raise ValueError(f"{where}.tie.{key} = {rule!r}: must be {name!r} (equal to the "
                             "axis value) or a number (a factor on the axis value)")
        # factor 1 copies the value exactly (x * 1.0 == x in IEEE arithmetic)
        sets[key] = _checked(key, [v * factor for v in coord], f"{where}.tie.{key}")
    if not sets:
        raise ValueError(f"{where}: a label axis must set at least one parameter")
    if len(set(coord)) != len(coord):
        raise ValueError(f"{where}: repeated value; coordinates must be unique")
    order = list(range(len(coord)))
    if not labelled and field_of(name).choices is None:
        order = sorted(order, key=lambda i: coord[i])  # numeric axes ascending
    return Axis(name, tuple(coord[i] for i in order),
                {k: tuple(v[i] for i in order) for k, v in sets.items()},
                "label" if labelled else "parameter")


def _parse_axes(table, base: dict, max_points: int = MAX_POINTS) -> tuple:
    if not isinstance(table, dict) or not table:
        raise ValueError("axes: needs at least one axis (a case file runs a single point)")
    owner = {same_parameter(k): f"params.{k}" for k in base}
    axes = []
    for name, spec in table.items():
        axis = _parse_axis(name, spec, f"axes.{name}", max_points)
        for key in axis.sets:
            where = f"axes.{name}" + ("" if key == name else f".{key}")
            if same_parameter(key) in owner:
                raise ValueError(f"{where}: {key} is already set by {owner[same_parameter(key)]}"
                                 "; set each parameter in one place")
            owner[same_parameter(key)] = where
        axes.append(axis)
        size = int(np.prod([len(a) for a in axes], dtype=object))
        if size > max_points:  # before the next axis is even read
            shape = " x ".join(f"{a.name} {len(a)}" for a in axes)
            more = " x ..." if len(axes) < len(table) else ""
            raise ValueError(f"axes: the grid has {size} points ({shape}{more}), more than the "
                             f"limit of {max_points} (--max-points N on the command line, "
                             "max_points=N in Python)")
    return tuple(axes)


def _parse_output(table, grid: Grid) -> SweepOutput:
    check_keys(table, OUTPUT_KEYS, "output.")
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
    return SweepOutput(out["summary"], out["traces"], stride, ref)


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
    check_keys(doc, TABLES, "")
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
    axes = _parse_axes(doc.get("axes"), base, max_points)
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
    if output.traces and solver.dt == "auto":
        raise ValueError("output.traces: needs a fixed solver.dt, so that every point has the "
                         "same time samples")
    severity = _parse_severity(doc["severity"]) if "severity" in doc else None
    compute = _parse_compute(doc.get("compute", {}))
    validate_points(grid, preset)
    digest = hashlib.sha256(text.encode())
    start = None
    if from_file is not None and output.traces:
        raise ValueError("output.traces: a sweep started from [initial] from_file keeps "
                         "summaries only for now (the results' time axis starts at 0)")
    if from_file is not None:  # its content is part of the sweep's identity (--resume)
        start = read_state(from_file, point)
        digest.update(Path(from_file).read_bytes())
        first = merged_params(preset, grid.overrides(0), prefix="")
        if first.initial_state == "file":
            check_start(first, solver, start)
    return Sweep(name, str(head.get("description", "")), preset, grid, solver, output, compute,
                 severity, text, digest.hexdigest(), str(path), start)


def load_sweep(path: str | Path, max_points: int = MAX_POINTS) -> Sweep:
    """Read and validate a sweep file (see :func:`parse_sweep`)."""
    path = Path(path)
    return parse_sweep(read_text(path), str(path), max_points)
