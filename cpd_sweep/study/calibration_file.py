"""The calibration file (docs/calibration.md): free parameters with their ranges and scales,
targets (metric, value, tolerance, weight, and the case they are measured on), and the search
settings; every key and value checked, errors naming the key.
"""
from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cpd_sweep.config import list_presets, make_solver, merged_params
from cpd_sweep.model.metrics import SUMMARY_NAMES
from cpd_sweep.model.params import FIELDS, check_keys, check_value, suggest

TABLES = ("calibration", "params", "free", "target", "solver")


HEAD_KEYS = ("name", "description", "preset", "rounds", "points_per_round", "seed")


FREE_KEYS = ("low", "high", "scale")


TARGET_KEYS = ("metric", "value", "tolerance", "weight", "case")


SCALES = ("linear", "log")


@dataclass(frozen=True)
class Free:
    """A free parameter: searched in [low, high], uniformly in ``scale`` (linear or log)."""

    name: str
    low: float
    high: float
    scale: str = "linear"

    def to_unit(self, x):
        x = np.asarray(x, dtype=float)
        if self.scale == "log":
            return (np.log(x) - math.log(self.low)) / (math.log(self.high) - math.log(self.low))
        return (x - self.low) / (self.high - self.low)

    def from_unit(self, u):
        u = np.asarray(u, dtype=float)
        if self.scale == "log":
            v = np.exp(math.log(self.low) + u * (math.log(self.high) - math.log(self.low)))
        else:
            v = self.low + u * (self.high - self.low)
        return np.clip(v, self.low, self.high)


@dataclass(frozen=True)
class Target:
    """Summary ``metric`` wanted at ``value`` +- ``tolerance`` on the run with ``case``."""

    metric: str
    value: float
    tolerance: float
    weight: float = 1.0
    case: tuple = ()  # sorted (key, value) pairs

    def label(self) -> str:
        where = ", ".join(f"{k}={v:g}" if not isinstance(v, str) else f"{k}={v}"
                          for k, v in self.case)
        return f"{self.metric}" + (f" [{where}]" if where else "")


@dataclass(frozen=True)
class Calibration:
    name: str
    description: str
    preset: str | None
    rounds: int
    points_per_round: int
    seed: int
    params: dict
    free: tuple
    targets: tuple
    solver_table: dict
    text: str = ""

    @property
    def cases(self) -> list:
        """Distinct cases (sorted key/value tuples), in order of first appearance."""
        out = []
        for t in self.targets:
            if t.case not in out:
                out.append(t.case)
        return out


def _number(val, where: str) -> float:
    if isinstance(val, bool) or not isinstance(val, (int, float)) or not math.isfinite(val):
        raise ValueError(f"{where} = {val!r}: must be a finite number")
    return float(val)


def _whole(val, where: str, minimum: int) -> int:
    if isinstance(val, bool) or not isinstance(val, int) or val < minimum:
        raise ValueError(f"{where} = {val!r}: must be a whole number >= {minimum}")
    return val


def parse_calibration(text: str, default_name: str = "calibration") -> Calibration:
    """Parse and validate a calibration file's text; ValueError names the key path."""
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"not valid TOML: {exc}") from None
    check_keys(doc, TABLES, "")
    head = doc.get("calibration", {})
    check_keys(head, HEAD_KEYS, "calibration.")
    name = str(head.get("name", default_name))
    preset = head.get("preset")
    if preset is not None and preset not in list_presets():
        raise ValueError(f"calibration.preset = {preset!r}: unknown preset"
                         f"{suggest(str(preset), list_presets())}; available: "
                         f"{', '.join(list_presets())}")
    rounds = _whole(head.get("rounds", 3), "calibration.rounds", 1)
    npts = _whole(head.get("points_per_round", 16), "calibration.points_per_round", 2)
    seed = _whole(head.get("seed", 0), "calibration.seed", 0)

    fixed = doc.get("params", {})
    check_keys(fixed, list(FIELDS) + ["rotary_speed_rpm"], "params.")
    merged_params(preset, fixed)  # validates the fixed overrides

    free_doc = doc.get("free", {})
    if not isinstance(free_doc, dict) or not free_doc:
        raise ValueError("free: give at least one [free.NAME] table with low and high")
    free = []
    for pname, spec in free_doc.items():
        where = f"free.{pname}"
        if pname not in FIELDS:
            raise ValueError(f"{where}: unknown parameter{suggest(pname, FIELDS)}")
        f = FIELDS[pname]
        if f.choices is not None or f.integer:
            raise ValueError(f"{where}: only continuous parameters can be free "
                             f"({pname} is {'an option' if f.choices else 'a whole number'})")
        if pname in fixed:
            raise ValueError(f"{where}: {pname} is also fixed in params.{pname}")
        check_keys(spec, FREE_KEYS, where + ".")
        for k in ("low", "high"):
            if k not in spec:
                raise ValueError(f"{where}.{k}: missing")
        low = check_value(f"{where}.low", f, _number(spec["low"], f"{where}.low"))
        high = check_value(f"{where}.high", f, _number(spec["high"], f"{where}.high"))
        if not low < high:
            raise ValueError(f"{where}.low = {low!r}: must be smaller than high = {high!r}")
        scale = spec.get("scale", "linear")
        if scale not in SCALES:
            raise ValueError(f"{where}.scale = {scale!r}: must be one of {', '.join(SCALES)}")
        if scale == "log" and low <= 0:
            raise ValueError(f"{where}.low = {low!r}: must be > 0 for scale = \"log\"")
        free.append(Free(pname, low, high, scale))

    targets_doc = doc.get("target", [])
    if not isinstance(targets_doc, list) or not targets_doc:
        raise ValueError("target: give at least one [[target]] table")
    targets = []
    for i, spec in enumerate(targets_doc):
        where = f"target[{i}]"
        check_keys(spec, TARGET_KEYS, where + ".")
        for k in ("metric", "value", "tolerance"):
            if k not in spec:
                raise ValueError(f"{where}.{k}: missing")
        metric = spec["metric"]
        if metric not in SUMMARY_NAMES:
            raise ValueError(f"{where}.metric = {metric!r}: unknown metric"
                             f"{suggest(str(metric), SUMMARY_NAMES)}; allowed: "
                             f"{', '.join(SUMMARY_NAMES)}")
        value = _number(spec["value"], f"{where}.value")
        tol = _number(spec["tolerance"], f"{where}.tolerance")
        if tol <= 0:
            raise ValueError(f"{where}.tolerance = {tol!r}: must be > 0")
        weight = _number(spec.get("weight", 1.0), f"{where}.weight")
        if weight < 0:
            raise ValueError(f"{where}.weight = {weight!r}: must be >= 0")
        case = spec.get("case", {})
        check_keys(case, list(FIELDS), f"{where}.case.")
        checked = {}
        for k, v in case.items():
            if any(fr.name == k for fr in free):
                raise ValueError(f"{where}.case.{k}: {k} is a free parameter")
            checked[k] = check_value(f"{where}.case.{k}", FIELDS[k], v)
        merged_params(preset, {**fixed, **checked}, prefix=f"{where}.case.")
        targets.append(Target(metric, value, tol, weight, tuple(sorted(checked.items()))))

    solver_table = doc.get("solver", {})
    make_solver(solver_table)  # validates
    return Calibration(name, str(head.get("description", "")), preset, rounds, npts, seed,
                       dict(fixed), tuple(free), tuple(targets), dict(solver_table), text)


def load_calibration(path: str | Path) -> Calibration:
    path = Path(path)
    return parse_calibration(path.read_text(), path.stem)
