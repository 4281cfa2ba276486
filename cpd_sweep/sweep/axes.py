"""The ``[axes]`` table of a sweep file: each axis's values (a list, or a bounded
``{start, stop, num}`` range priced before anything is allocated), labels and tied parameters,
sampled axes (:mod:`cpd_sweep.sweep.sampled`), checked key by key (docs/sweeps.md). The grid they span is :mod:`cpd_sweep.sweep.grid`.
"""
from __future__ import annotations

import re

import numpy as np

from cpd_sweep.model.metrics import SUMMARY_NAMES
from cpd_sweep.model.outputs import TRACE_NAMES
from cpd_sweep.model.params import FIELDS, check_keys, check_value, suggest
from cpd_sweep.sweep.grid import Axis, field_of, same_parameter
from cpd_sweep.sweep.sampled import parse_sampled

RANGE_KEYS = ("start", "stop", "num")


# Grids above this many points are refused (``--max-points`` / ``max_points=`` raise it): a
# point costs the driver about 1 kB of journal and result arrays besides its traces, and every
# point is listed once when the run starts.
MAX_POINTS = 10 ** 6


AXIS_KEYS = ("values", "labels", "tie") + RANGE_KEYS


# Names a label axis may not take: they are variables of the results file.
RESERVED = set(SUMMARY_NAMES) | set(TRACE_NAMES) | set(FIELDS) | {
    "status", "message", "dt", "n_steps", "n_nodes", "history_out_of_range", "rop_gain",
    "axial_level", "torsional_level", "axial_band", "torsional_band", "rotary_speed_rpm",
    "regime", "backward_rotation", "bit_bounce"}


def is_free_name(name: str) -> bool:
    """A plain name (a Python identifier) that is no variable of the results file: what a
    label or sampled axis, or a user summary, may be called."""
    return bool(re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", name)) and name not in RESERVED


def check_axis_name(name: str, where: str, kind: str, example: str, instead: str) -> None:
    """ValueError at ``where`` unless ``name`` may name a ``kind`` axis (label, sampled):
    not a parameter (``instead`` says what to write then) and :func:`is_free_name`."""
    if field_of(name) is not None:
        raise ValueError(f"{where}: {name!r} is a parameter; {instead}")
    if not is_free_name(name):
        raise ValueError(f"{where}: a {kind} axis needs a plain name that is not a parameter "
                         f"or output variable (e.g. {example})")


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
    if isinstance(spec, dict) and "sample" in spec:  # random or Latin-hypercube draws
        check_axis_name(name, where, "sampled", "draw", "name a sampled axis freely (e.g. draw) "
                        "and give the parameters inside it")
        coord, sets = parse_sampled(name, spec, where, max_points, field_of)
        return Axis(name, coord, sets, "sample")
    shorthand = not isinstance(spec, dict)  # `name = [...]`: errors name `axes.<name>`
    if shorthand:
        spec = {"values": spec}
    labelled = "labels" in spec
    if labelled:
        check_axis_name(name, where, "label", "mode", "a parameter axis takes values = [...] "
                        "or {start, stop, num}, not labels")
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


def parse_axes(table, base: dict, max_points: int = MAX_POINTS) -> tuple:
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
