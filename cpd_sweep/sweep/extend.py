"""Extend a result (``--extend``): a sweep file that adds values to axes of an existing result
computes only the new points and writes one file holding both.

:func:`prior_points` reads the result at the output path, checks that the new sweep file
asks for the same thing at every old point (the same axes in the same order, every old value
still on its axis, the same parameters at each old point, the same preset, solver and
output), and returns the old points as journal records at their grid indices in the new
grid, with the provenance of the earlier runs for the journal header. The engine writes
those records into the new journal first (not counted as computed), so the rest of the run
(including ``--resume`` after a kill, and the zarr store) is an ordinary run of the new file.
The result's ``history`` starts with the old file's; ``extended_from`` lists every earlier
run (``sweep_sha256``, ``sweep_toml``, ``n_points``) as JSON.

The same reading serves ``--resume`` of a zarr store whose journal is gone
(:func:`stored_points`): the points the store shows as done are taken, the rest computed.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from cpd_sweep.io import open_results, results_format
from cpd_sweep.model.metrics import SUMMARY_NAMES
from cpd_sweep.sweep.records import PointRecord, PointStatus

KEY = "--extend"


def _same(what: str, old, new) -> None:
    if old != new:
        raise ValueError(f"{KEY}: the results were made with {what} = {old!r}, the sweep file "
                         f"has {new!r}; only axis values may be added")


def _index_map(old, sweep) -> np.ndarray:
    """For each flat index of the old grid, the flat index of the same point in the new."""
    if old.grid.dims != sweep.grid.dims:
        raise ValueError(f"{KEY}: the sweep file's axes {', '.join(sweep.grid.dims)} are not "
                         f"those of the results ({', '.join(old.grid.dims)}, in that order); "
                         "only values may be added to an axis")
    per_axis = []
    for a, b in zip(old.grid.axes, sweep.grid.axes):
        missing = [v for v in a.values if v not in b.values]
        if missing:
            raise ValueError(f"{KEY}: axes.{a.name} no longer has the value(s) "
                             f"{', '.join(map(repr, missing))} of the results; an extension "
                             "keeps every old value")
        per_axis.append([b.values.index(v) for v in a.values])
    mesh = np.meshgrid(*per_axis, indexing="ij")
    return np.ravel_multi_index([m.ravel() for m in mesh], sweep.grid.shape)


def _records(ds, where: np.ndarray, traces: tuple) -> dict:
    """The points of the results ``ds`` that are not pending, as journal records at their
    new grid indices ``where`` (per old flat index): the values as stored, bit for bit."""
    flat = {n: ds[n].values.reshape(where.size, *ds[n].shape[ds["status"].ndim:])
            for n in (*SUMMARY_NAMES, *traces, "status", "message", "dt", "n_steps",
                      "n_nodes", "history_out_of_range")}
    summary = np.stack([flat[n].astype(np.float64) for n in SUMMARY_NAMES])
    dt_error = (ds["dt_error_estimate"].values.reshape(where.size) if "dt_error_estimate" in ds
                else np.full(where.size, np.nan))  # dt = "auto" sweeps only
    t = np.asarray(ds["time"].values, np.float64) if traces else None
    points = {}
    for i, j in enumerate(where.tolist()):
        if flat["status"][i] == PointStatus.pending:
            continue
        tr = np.stack([flat[n][i].astype(np.float32) for n in traces]) if traces else None
        points[j] = PointRecord(j, int(flat["status"][i]), str(flat["message"][i]),
                                summary[:, i].copy(), t, tr, float(flat["dt"][i]),
                                int(flat["n_steps"][i]), int(flat["n_nodes"][i]),
                                int(flat["history_out_of_range"][i]),
                                dt_error=float(dt_error[i]))
    return points


def prior_points(out: str | Path, sweep) -> tuple[dict, dict]:
    """``(new grid index -> PointRecord, journal header additions)`` from the results at
    ``out`` (see the module docstring); ValueError naming ``--extend`` if they cannot be
    extended by ``sweep``."""
    from cpd_sweep.sweep.sweepfile import parse_sweep
    out = Path(out)
    if not out.exists():
        raise ValueError(f"{KEY}: {out} does not exist; run the sweep without {KEY} first")
    try:
        ds = open_results(out)
        old = parse_sweep(ds.attrs["sweep_toml"], ds.attrs.get("sweep_file", ""))
    except (OSError, ValueError, KeyError) as exc:
        raise ValueError(f"{KEY}: {out} cannot be read as the results of a sweep "
                         f"({exc})") from None
    for what, a, b in (("continuation", old.continuation, sweep.continuation),
                       ("[initial] from_file", old.start, sweep.start)):
        if a is not None or b is not None:
            raise ValueError(f"{KEY}: a sweep with {what} cannot be extended (yet)")
    if sweep.output.save_state:
        raise ValueError(f"{KEY}: output.save_state = true cannot be extended (yet)")
    if sweep.output.analysis != "simulation" or set(sweep.output.summary) != set(SUMMARY_NAMES):
        raise ValueError(f"{KEY}: needs every summary in the results (output.summary left at "
                         "its default, output.analysis = \"simulation\")")
    _same("preset", old.preset, sweep.preset)
    _same("[solver]", old.solver, sweep.solver)
    for key in ("summary", "traces", "stride", "reference", "save_state", "analysis"):
        _same(f"output.{key}", getattr(old.output, key), getattr(sweep.output, key))
    _same("[severity]", old.severity, sweep.severity)
    where = _index_map(old, sweep)
    for i, j in enumerate(where.tolist()):
        before, now = old.grid.overrides(i), sweep.grid.overrides(j)
        if before != now:
            diff = sorted(k for k in before.keys() | now.keys() if before.get(k) != now.get(k))
            raise ValueError(f"{KEY}: the point {old.grid.describe(i)} has other parameters "
                             f"in the sweep file ({', '.join(diff)}); only axis values may "
                             "be added")
    points = _records(ds, where, sweep.output.traces)
    earlier = json.loads(ds.attrs.get("extended_from", "[]"))
    earlier.append({"sweep_sha256": ds.attrs["sweep_sha256"], "sweep_toml": old.text,
                    "n_points": int(ds.attrs["n_points"])})
    return points, {"extended_from": earlier, "previous_history": ds.attrs.get("history", "")}


def stored_points(out: str | Path, sweep) -> tuple[dict, dict] | None:
    """``(grid index -> PointRecord, journal header additions)`` of the points a zarr store
    of this very sweep file (same sha256) holds as not pending, for ``--resume`` when the
    journal is gone; None if ``out`` is no such store (or the sweep needs the journal: saved
    states, continuation lines, a summary list that leaves names out)."""
    out = Path(out)
    if (results_format(out) != "zarr" or not out.is_dir() or sweep.output.save_state
            or sweep.continuation is not None or sweep.output.analysis != "simulation"
            or set(sweep.output.summary) != set(SUMMARY_NAMES)):
        return None
    try:
        ds = open_results(out)
    except Exception:  # noqa: BLE001 (not a readable store: nothing to resume from)
        return None
    if ds.attrs.get("sweep_sha256") != sweep.sha256 or ds["status"].size != sweep.grid.size:
        return None
    points = _records(ds, np.arange(sweep.grid.size), sweep.output.traces)
    return points, {"previous_history": ds.attrs.get("history", "")}


def provenance(header: dict, history: str) -> tuple[str, dict]:
    """``(history, attributes)`` of the results of a run whose journal has ``header``: the
    earlier runs' history before this run's, and ``extended_from`` (JSON) if it extends."""
    before = header.get("previous_history", "")
    history = (before + "\n" if before else "") + history
    if "extended_from" not in header:
        return history, {}
    return history, {"extended_from": json.dumps(header["extended_from"])}
