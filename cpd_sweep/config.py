"""TOML case files and presets -> validated ``Params``, ``Solver``, ``Output``.

A case file (one run)::

    [case]
    name = "hard_cpd"
    description = "..."
    preset = "hard"            # optional: cpd_sweep/presets/hard.toml

    [params]                   # overrides, SI units (see params.SCHEMA for every key)
    axial_impact_amplitude = 5e3

    [solver]                   # dt (s, "auto" or "stable"), tolerance, t_end, ...
    [output]                   # stride; time_epoch = "2000-01-01" for calendar-form time
    [severity]                 # optional: a grading table shaped like
                               # cpd_sweep/data/severity_table.toml's [severity]
    [initial]                  # optional: start from the final state saved in a result file
    from_file = "results/x.nc" # (relative to the current folder); sets initial_state = "file"
    point = {axial_impact_amplitude = 5e3}  # a result with several states: which one

Merge order: schema defaults <- preset <- ``[params]``. Every unknown key, wrong type or
out-of-range value raises ``ValueError`` naming the key path, before anything is compiled or run.
"""
from __future__ import annotations

import copy
import dataclasses
import functools
import os
import tomllib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from cpd_sweep.calendar_time import parse_epoch
from cpd_sweep.model.grading import SeverityTable, load_table
from cpd_sweep.model.params import Params, check_keys, check_table, make_params, suggest
from cpd_sweep.model.point import check_start
from cpd_sweep.model.solver import Output, Solver, check_output, check_solver, chosen_step
from cpd_sweep.model.state import read_state


@dataclass(frozen=True)
class Case:
    """One run as read from a case file; ``text`` is the file's full text (provenance)."""

    name: str
    description: str
    preset: str | None
    params: Params
    solver: Solver
    output: Output
    text: str
    severity: SeverityTable | None = None  # None: the shipped default table
    initial: str | None = None  # result file whose final state starts the run
    initial_point: dict | None = None  # coordinates of the state in a multi-state result
    time_epoch: str = ""  # [output] time_epoch: the file's time in "s since <epoch>" if set


@functools.lru_cache(maxsize=1)
def presets_folder() -> Path:
    """The folder of the shipped presets (found once: ``importlib.resources`` takes about
    40 us a call, half the cost of a preset look-up when it was asked per point)."""
    return Path(str(resources.files("cpd_sweep") / "presets"))


def list_presets() -> list[str]:
    """Names of the shipped presets."""
    return sorted(p.name[:-5] for p in presets_folder().iterdir() if p.name.endswith(".toml"))


def check_preset(name, key: str = "case.preset") -> None:
    """Raise ValueError naming ``key`` unless ``name`` is a shipped preset (or None)."""
    if name is not None and (not isinstance(name, str) or name not in list_presets()):
        raise ValueError(f"{key} = {name!r}: unknown preset{suggest(str(name), list_presets())}; "
                         f"available: {', '.join(list_presets())}")


def preset_values(name: str, key: str = "case.preset") -> dict:
    """The ``[params]`` table of a shipped preset (a copy: the caller may change it)."""
    if isinstance(name, str):
        try:  # the file's mtime and size in the key: an edited preset is read again
            info = os.stat(presets_folder() / f"{name}.toml")
            version = (info.st_mtime_ns, info.st_size)
        except (OSError, ValueError):  # absent, not a plain file, a NUL: the error below
            version = (0, 0)
        try:
            table = _preset_table(name, version)
            # a copy the caller may change: plain values need no deep copy (about 20x dearer)
            return (dict(table) if all(isinstance(v, (int, float, str)) for v in table.values())
                    else copy.deepcopy(table))
        except ValueError:  # not a shipped preset: the error below
            pass
    raise ValueError(f"{key} = {name!r}: unknown preset{suggest(str(name), list_presets())}; "
                     f"available: {', '.join(list_presets())}")


@functools.lru_cache(maxsize=32)
def _preset_table(name: str, version: tuple) -> dict:
    """The parsed ``[params]`` of preset ``name`` (once per process and file version: a sweep
    merges it into every point, and reading and parsing it took 1-3 ms, 5-15 % of a 2 s
    point's run)."""
    if name not in list_presets():
        raise ValueError(name)
    text = (presets_folder() / f"{name}.toml").read_text()
    return tomllib.loads(text).get("params", {})


def merged_params(preset: str | None, overrides: dict, prefix: str = "params.") -> Params:
    """Defaults <- preset <- overrides, validated."""
    check_table(overrides, prefix, "parameter = value")
    values = dict(preset_values(preset)) if preset else {}
    if "rotary_speed_rpm" in overrides:
        values.pop("rotary_speed", None)
    if "sections" in overrides:
        for key in [k for k in values if k.startswith(("pipe_", "collar_"))]:
            values.pop(key)
    if overrides.get("bit_model") == "massless":  # the preset's bit mass is not the user's
        for key in ("bit_mass", "bit_inertia"):
            values.pop(key, None)
    values.update(overrides)
    return make_params(values, prefix=prefix)



def make_solver(table: dict, prefix: str = "solver.") -> Solver:
    """Validated :class:`Solver` from a ``[solver]`` table."""
    names = [f.name for f in dataclasses.fields(Solver)]
    check_keys(table, names, prefix)
    for key, val in table.items():
        if (key == "dt" and chosen_step(val)) or key == "accuracy_summaries":
            continue
        if isinstance(val, bool) or not isinstance(val, (int, float)):
            raise ValueError(f"{prefix}{key} = {val!r}: must be a number"
                             + (' or "auto" or "stable"' if key == "dt" else ""))
    solver = Solver(**{k: (v if isinstance(v, str) else tuple(v) if isinstance(v, list)
                           else float(v)) for k, v in table.items()})
    check_solver(solver)
    return solver


def make_output(table: dict, prefix: str = "output.") -> Output:
    """Validated :class:`Output` from an ``[output]`` table."""
    check_keys(table, ["stride", "time_epoch"], prefix)
    output = Output(stride=table.get("stride", Output.stride))
    check_output(output, prefix + "stride")
    return output


def file_epoch(table: dict, prefix: str = "output.") -> str:
    """The ``time_epoch`` of an ``[output]`` table in UDUNITS form, "" if absent
    (:mod:`cpd_sweep.calendar_time`)."""
    return parse_epoch(table["time_epoch"], prefix + "time_epoch") if "time_epoch" in table else ""


def read_text(path: str | Path) -> str:
    """The text of a TOML file; ValueError (not UnicodeDecodeError) if it is not UTF-8."""
    data = Path(path).read_bytes()
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ValueError(f"not a text file: byte 0x{data[exc.start]:02x} at offset "
                         f"{exc.start} is not UTF-8; a TOML file must be UTF-8 text") from None


def parse_toml(text: str) -> dict:
    """The document of a TOML text; ValueError naming the line if it is not valid TOML."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"not valid TOML: {exc}") from None


def parse_initial(table, overrides) -> tuple[str | None, dict | None]:
    """``(from_file, point)`` of an ``[initial]`` table (``(None, None)`` without one), checked
    against the ``[params]`` overrides' ``initial_state``."""
    given = overrides.get("initial_state") if isinstance(overrides, dict) else None
    if table is None:
        if given == "file":
            raise ValueError("params.initial_state = \"file\": name the file in [initial] "
                             "from_file = \"results/x.nc\"")
        return None, None
    check_keys(table, ["from_file", "point"], "initial.")
    from_file = table.get("from_file")
    if not isinstance(from_file, str) or not from_file:
        raise ValueError(f"initial.from_file = {from_file!r}: must be the path of a result "
                         "file (a string)")
    if given not in (None, "file"):
        raise ValueError(f"params.initial_state = {given!r}: [initial] from_file starts the run "
                         "from a saved state; give one start, not both")
    point = table.get("point")
    if point is not None and (not isinstance(point, dict) or not point):
        raise ValueError("initial.point: must be a table of dimension = value, e.g. "
                         "point = {axial_impact_amplitude = 5e3}")
    return from_file, point


def parse_case(text: str) -> Case:
    """Parse a case file's text."""
    doc = parse_toml(text)
    check_keys(doc, ["case", "params", "solver", "output", "severity", "initial"], "")
    head = doc.get("case", {})
    check_keys(head, ["name", "description", "preset"], "case.")
    preset = head.get("preset")
    check_preset(preset)
    for key in ("solver", "output", "severity"):
        check_table(doc.get(key, {}), key + ".")
    overrides = doc.get("params", {})
    from_file, point = parse_initial(doc.get("initial"), overrides)
    if from_file is not None:
        overrides = dict(overrides, initial_state="file")
    case = Case(name=str(head.get("name", "case")), description=str(head.get("description", "")),
                preset=preset, params=merged_params(preset, overrides),
                initial=from_file, initial_point=point,
                solver=make_solver(doc.get("solver", {})),
                output=make_output(doc.get("output", {})), text=text,
                time_epoch=file_epoch(doc.get("output", {})),
                severity=load_table({"severity": doc["severity"]}) if "severity" in doc else None)
    if from_file is not None:  # checked before anything runs (the run reads it again)
        check_start(case.params, case.solver, read_state(from_file, point))
    return case


def load_case(path: str | Path) -> Case:
    """Read and validate a case file."""
    return parse_case(read_text(path))
