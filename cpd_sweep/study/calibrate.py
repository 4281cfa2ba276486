"""Calibration: find free parameter values that make the model meet targets (docs/calibration.md).

A calibration file (:mod:`cpd_sweep.study.calibration_file`) names free parameters with ranges
and targets (summary metric, value, tolerance, weight, and the ``case``: parameter overrides of
the run the target is measured on). Each round is one sweep run in memory by the Python
sweep API (:func:`cpd_sweep.sweep.api.run_grid`, no sweep text) over two label axes: ``candidate`` (zipped
free-parameter values, a Latin hypercube) and ``case`` (zipped overrides, one label per distinct
case). Round 1 covers the whole box; each later round covers
a box of half the previous width around the best candidate so far, clipped to the bounds.
Log-scaled parameters are sampled in log space. Loss per candidate:
``sum(weight * ((metric - value) / tolerance) ** 2)``; a NaN metric gives an infinite loss.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import xarray as xr

from cpd_sweep.config import merged_params, preset_values
from cpd_sweep.io import write_netcdf
from cpd_sweep.model.params import FIELDS
from cpd_sweep.study.calibration_file import Calibration
from cpd_sweep.sweep.sampled import latin_hypercube
from cpd_sweep.sweep.tomltext import toml_value


# --- the sweep of one round ----------------------------------------------------------------

def case_table(cal: Calibration) -> tuple[list[str], dict]:
    """Case labels and the zipped overrides per key (missing keys filled with base values)."""
    cases = cal.cases
    keys = sorted({k for c in cases for k, _ in c})
    base = merged_params(cal.preset, cal.params)
    zipped = {k: [dict(c).get(k, getattr(base, k)) for c in cases] for k in keys}
    return [f"case{i}" for i in range(len(cases))], zipped


def round_grid(cal: Calibration, round_no: int, labels: list[str],
               values: np.ndarray) -> dict:
    """The arguments of :func:`cpd_sweep.sweep.api.run_grid` of one round: label axes
    ``candidate`` (free values) x ``case`` (target runs)."""
    case_labels, zipped = case_table(cal)
    axes = {"candidate": {"labels": labels, **{fr.name: [float(x) for x in values[:, j]]
                                               for j, fr in enumerate(cal.free)}}}
    if zipped:
        axes["case"] = {"labels": case_labels, **zipped}
    return {"axes": axes, "params": {k: v for k, v in cal.params.items() if k not in zipped},
            "preset": cal.preset, "solver": dict(cal.solver_table),
            "name": f"{cal.name}_round{round_no}",
            "description": f"calibration {cal.name}, round {round_no}"}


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
              scheduler: str | None = None, workers: int | None = None,
              quiet: bool = True) -> CalibrationResult:
    """Run the rounds, write ``<name>_calibration.nc`` and the preset ``<name>.toml``.
    ``scheduler`` and ``workers`` as for sweeps (default, as theirs: 2 threads of this
    process, ``sweep.api.run_grid``; "distributed" starts a local cluster per round); the
    points, and so the result, do not depend on them."""
    from cpd_sweep.sweep.api import run_grid

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(cal.seed)
    d, n = len(cal.free), cal.points_per_round
    parts, best_u, best_loss = [], None, math.inf
    for r in range(1, cal.rounds + 1):
        lo, hi = np.zeros(d), np.ones(d)
        if best_u is not None:
            half = 0.5 ** (r - 1) / 2
            lo, hi = np.clip(best_u - half, 0, 1), np.clip(best_u + half, 0, 1)
        u = lo + latin_hypercube(n, d, rng) * (hi - lo)
        values = np.column_stack([fr.from_unit(u[:, j]) for j, fr in enumerate(cal.free)])
        labels = [f"r{r}_{k:03d}" for k in range(n)]
        ds = run_grid(**round_grid(cal, r, labels, values), scheduler=scheduler,
                      workers=workers, quiet=quiet)  # in memory: no file per round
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
    # "minimal": the fixed parameters (0-d, equal in every round) stay 0-d
    ds = xr.concat(parts, dim="candidate", data_vars="minimal", coords="different",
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
