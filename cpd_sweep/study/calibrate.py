"""Calibration: find free parameter values that make the model meet targets (docs/calibration.md).

A calibration file names free parameters with ranges and targets (summary metric, value,
tolerance, weight, and the ``case``: parameter overrides of the run the target is measured on).
Each round is one sweep run by the sweep engine (:func:`cpd_sweep.sweep.engine.execute`) over two
label axes: ``candidate`` (zipped free-parameter values, a Latin hypercube) and ``case`` (zipped
overrides, one label per distinct case). Round 1 covers the whole box; each later round covers
a box of half the previous width around the best candidate so far, clipped to the bounds.
Log-scaled parameters are sampled in log space. Loss per candidate:
``sum(weight * ((metric - value) / tolerance) ** 2)``; a NaN metric gives an infinite loss.
"""
from __future__ import annotations

import json
import math
import tempfile
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import xarray as xr

from cpd_sweep.config import list_presets, make_solver, merged_params, preset_values
from cpd_sweep.io import write_netcdf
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


def latin_hypercube(n: int, d: int, rng: np.random.Generator) -> np.ndarray:
    """``n`` points in [0, 1)^d: each dimension has exactly one point per 1/n stratum."""
    u = (rng.random((n, d)) + np.arange(n)[:, None]) / n
    for j in range(d):
        u[:, j] = u[rng.permutation(n), j]
    return u


# --- the sweep text of one round --------------------------------------------------------------

def toml_value(v) -> str:
    """A Python value (number, string, bool, list, table) as TOML text."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        return repr(float(v))
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k} = {toml_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(f"cannot write {v!r} as TOML")


def case_table(cal: Calibration) -> tuple[list[str], dict]:
    """Case labels and the zipped overrides per key (missing keys filled with base values)."""
    cases = cal.cases
    keys = sorted({k for c in cases for k, _ in c})
    base = merged_params(cal.preset, cal.params)
    zipped = {k: [dict(c).get(k, getattr(base, k)) for c in cases] for k in keys}
    return [f"case{i}" for i in range(len(cases))], zipped


def round_sweep_text(cal: Calibration, round_no: int, labels: list[str],
                     values: np.ndarray) -> str:
    """A sweep file: label axes ``candidate`` (free values) x ``case`` (target runs)."""
    case_labels, zipped = case_table(cal)
    lines = ["[sweep]", f"name = {toml_value(f'{cal.name}_round{round_no}')}",
             f"description = {toml_value(f'calibration {cal.name}, round {round_no}')}"]
    if cal.preset:
        lines.append(f"preset = {toml_value(cal.preset)}")
    lines.append("[params]")
    lines += [f"{k} = {toml_value(v)}" for k, v in cal.params.items() if k not in zipped]
    lines += ["[axes.candidate]", f"labels = {toml_value(labels)}"]
    lines += [f"{fr.name} = {toml_value([float(x) for x in values[:, j]])}"
              for j, fr in enumerate(cal.free)]
    if zipped:
        lines += ["[axes.case]", f"labels = {toml_value(case_labels)}"]
        lines += [f"{k} = {toml_value(v)}" for k, v in zipped.items()]
    lines.append("[solver]")
    lines += [f"{k} = {toml_value(v)}" for k, v in cal.solver_table.items()]
    return "\n".join(lines) + "\n"


def losses(cal: Calibration, ds: xr.Dataset) -> tuple[np.ndarray, np.ndarray]:
    """Loss per candidate and the metric per (candidate, target)."""
    case_labels, zipped = case_table(cal)
    cases = cal.cases
    got = np.empty((ds.sizes["candidate"], len(cal.targets)))
    for j, t in enumerate(cal.targets):
        da = ds[t.metric]
        if zipped:
            da = da.sel(case=case_labels[cases.index(t.case)])
        got[:, j] = da.values.astype(float)
    w = np.array([t.weight for t in cal.targets])
    val = np.array([t.value for t in cal.targets])
    tol = np.array([t.tolerance for t in cal.targets])
    with np.errstate(invalid="ignore"):
        loss = np.sum(w * ((got - val) / tol) ** 2, axis=1)
    loss[np.isnan(got).any(axis=1)] = np.inf
    return loss, got


@dataclass
class CalibrationResult:
    dataset: xr.Dataset
    best: dict  # free parameter -> value
    best_loss: float
    best_metrics: np.ndarray  # one per target
    within: np.ndarray  # bool per target
    nc_path: Path
    preset_path: Path
    calibration: Calibration = field(repr=False, default=None)

    def table(self) -> str:
        rows = [("target", "wanted", "got", "within tolerance")]
        for t, g, ok in zip(self.calibration.targets, self.best_metrics, self.within):
            rows.append((t.label(), f"{t.value:.6g} +- {t.tolerance:.3g}", f"{g:.6g}",
                         "yes" if ok else "no"))
        widths = [max(len(r[i]) for r in rows) for i in range(4)]
        return "\n".join("  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip()
                         for r in rows)


def calibrate(cal: Calibration, out_dir: str | Path = "results", *,
              scheduler: str = "distributed", workers: int | None = None,
              quiet: bool = True) -> CalibrationResult:
    """Run the rounds, write ``<name>_calibration.nc`` and the preset ``<name>.toml``.
    ``scheduler`` and ``workers`` as for sweeps (default: a local cluster of 2 workers, one
    per round); the points, and so the result, do not depend on them."""
    from cpd_sweep.sweep.engine import execute
    from cpd_sweep.sweep.sweepfile import parse_sweep

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(cal.seed)
    d, n = len(cal.free), cal.points_per_round
    parts, best_u, best_loss = [], None, math.inf
    with tempfile.TemporaryDirectory(dir=out_dir, prefix=f".{cal.name}_calibration.") as tmp:
        for r in range(1, cal.rounds + 1):
            lo, hi = np.zeros(d), np.ones(d)
            if best_u is not None:
                half = 0.5 ** (r - 1) / 2
                lo, hi = np.clip(best_u - half, 0, 1), np.clip(best_u + half, 0, 1)
            u = lo + latin_hypercube(n, d, rng) * (hi - lo)
            values = np.column_stack([fr.from_unit(u[:, j]) for j, fr in enumerate(cal.free)])
            labels = [f"r{r}_{k:03d}" for k in range(n)]
            sweep = parse_sweep(round_sweep_text(cal, r, labels, values))
            run = execute(sweep, Path(tmp) / f"round{r}.nc", scheduler=scheduler,
                          workers=workers, quiet=quiet)
            ds = run.dataset
            loss, _ = losses(cal, ds)
            k = int(np.argmin(loss))
            if loss[k] < best_loss:
                best_loss = float(loss[k])
                best_u = np.array([fr.to_unit(values[k, j]) for j, fr in enumerate(cal.free)])
            elif best_u is None:  # every candidate failed: refine around the box centre
                best_u = np.full(d, 0.5)
            ds = ds.drop_attrs(deep=False)
            ds = ds.assign(round=("candidate", np.full(n, r, dtype="int32")),
                           loss=("candidate", loss))
            parts.append(ds.load())
    ds = xr.concat(parts, dim="candidate", data_vars="all", coords="different",
                   compat="equals", join="outer")
    ds = ds.reset_coords([fr.name for fr in cal.free])
    loss, got = losses(cal, ds)
    k = int(np.argmin(loss))
    best = {fr.name: float(ds[fr.name].values[k]) for fr in cal.free}
    best_metrics = got[k]
    within = np.array([abs(g - t.value) <= t.tolerance
                       for g, t in zip(best_metrics, cal.targets)])
    ds["round"].attrs["long_name"] = "calibration round"
    ds["loss"].attrs.update(long_name="sum of weight * ((metric - value) / tolerance)^2",
                            units="1")
    ds.attrs = {
        "Conventions": "CF-1.10", "title": f"calibration {cal.name}: {cal.description}",
        "calibration_toml": cal.text, "preset": cal.preset or "",
        "free": json.dumps([{"name": f.name, "low": f.low, "high": f.high, "scale": f.scale}
                            for f in cal.free]),
        "targets": json.dumps([{"metric": t.metric, "value": t.value, "tolerance": t.tolerance,
                                "weight": t.weight, "case": dict(t.case)}
                               for t in cal.targets]),
        "best_candidate": str(ds["candidate"].values[k]), "best_loss": float(loss[k]),
        "best": json.dumps(best), "rounds": cal.rounds, "points_per_round": n,
        "seed": cal.seed}
    nc_path = write_netcdf(ds, out_dir / f"{cal.name}_calibration.nc")
    preset_path = out_dir / f"{cal.name}.toml"
    res = CalibrationResult(ds, best, float(loss[k]), best_metrics, within, nc_path,
                            preset_path, cal)
    preset_path.write_text(preset_text(res))
    return res


def preset_text(res: CalibrationResult) -> str:
    """A preset file (cpd_sweep/presets/*.toml format) of the fixed and the best values."""
    cal = res.calibration
    met = sum(bool(x) for x in res.within)
    lines = [f"# Preset {cal.name!r}: written by `python -m cpd_sweep calibrate` "
             f"({cal.rounds} rounds x {cal.points_per_round} points, seed {cal.seed}).",
             "# Targets: " + "; ".join(f"{t.label()} = {t.value:g} +- {t.tolerance:g} "
                                       f"(got {g:.6g}, {'met' if ok else 'NOT met'})"
                                       for t, g, ok in zip(cal.targets, res.best_metrics,
                                                           res.within)),
             f"description = {toml_value(cal.description or f'calibrated preset {cal.name}')}",
             "", "[params]"]
    if cal.preset:
        for k, v in preset_values(cal.preset).items():
            if k not in cal.params and k not in res.best:
                lines.append(f"{k} = {toml_value(v)}  # from preset {cal.preset!r}")
    for k, v in cal.params.items():
        lines.append(f"{k} = {toml_value(v)}  # fixed in the calibration file")
    for fr in cal.free:
        lines.append(f"{fr.name} = {toml_value(res.best[fr.name])}  # calibrated: searched "
                     f"[{fr.low:g}, {fr.high:g}] {FIELDS[fr.name].units} ({fr.scale}), "
                     f"loss {res.best_loss:.3g}, targets within tolerance: "
                     f"{'yes' if met == len(cal.targets) else 'no'} "
                     f"({met} of {len(cal.targets)})")
    return "\n".join(lines) + "\n"
