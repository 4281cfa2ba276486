"""User-defined summaries (Python API): a function of a point's stored traces, one number per
point, written into the results with its units.

``run_grid(..., output={"traces": ["weight_on_bit"]}, summaries=[UserSummary("wob_peak",
lambda tr: tr["weight_on_bit"].max(), "N", "peak weight on bit")])`` adds a variable
``wob_peak`` over the axes. The function gets a dict of the point's stored traces (name ->
float32 array over ``time``, as in the results file, plus ``"time"`` [s]) and returns a
number; it runs in the driver once the points are on disk (from the journal, so a resumed
sweep gives the same values), for every point whose status is ok (NaN elsewhere). An
exception in it fails the sweep's write with the summary's name and the point, not silently.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from cpd_sweep.sweep.axes import is_free_name


@dataclass(frozen=True)
class UserSummary:
    """``name`` (a variable name), ``function(traces: dict) -> float``, ``units`` (UDUNITS,
    e.g. "N", "rad s-1", "1"), ``long_name`` (default: the name)."""

    name: str
    function: Callable
    units: str
    long_name: str = ""


def check_summaries(summaries, output: dict) -> tuple:
    """The summaries as a tuple of :class:`UserSummary`, checked: a plain name that is no
    variable of the results, callable, a units string, and ``output['traces']`` set (the
    traces they read). ValueError naming ``summaries[i]``."""
    if summaries is None:
        return ()
    if isinstance(summaries, UserSummary) or not isinstance(summaries, (list, tuple)):
        raise ValueError("summaries: must be a list of UserSummary(name, function, units)")
    out, names = [], set()
    for i, s in enumerate(summaries):
        where = f"summaries[{i}]"
        if not isinstance(s, UserSummary):
            raise ValueError(f"{where} = {s!r}: must be a UserSummary(name, function, units)")
        if not is_free_name(s.name) or s.name in names:
            raise ValueError(f"{where}.name = {s.name!r}: needs a plain name that is not a "
                             "variable of the results (summaries, traces, parameters) nor "
                             "repeated")
        if not callable(s.function):
            raise ValueError(f"{where}.function: must be callable, f(traces) -> float")
        if not isinstance(s.units, str):
            raise ValueError(f"{where}.units = {s.units!r}: must be a units string, e.g. "
                             "\"N\" or \"1\"")
        names.add(s.name)
        out.append(s)
    if out and not (isinstance(output, dict) and output.get("traces")):
        raise ValueError("summaries: a user summary is a function of the stored traces; name "
                         "them in output['traces']")
    return tuple(out)


def add_summaries(ds, sweep, done=None, known=None):
    """``ds`` with one variable per user summary of ``sweep`` (over the axes). ``done`` (bool
    per flat grid point) and ``known`` (summary name -> values per flat grid point): points
    whose summaries were computed already (by a live zarr store), taken from ``known``
    instead of computed again."""
    if not sweep.summaries:
        return ds
    dims, n = sweep.grid.dims, sweep.grid.size
    ok = ds["status"].transpose(*dims).values.ravel() == 0
    todo = ok if done is None else ok & ~done
    # variables are (*axes, time) in C order: row k is flat grid point k
    rows = {name: ds[name].transpose(*dims, "time").values.reshape(n, -1)
            for name in sweep.output.traces} if todo.any() else {}
    time = ds["time"].values
    for s in sweep.summaries:
        values = np.full(n, np.nan) if done is None else np.where(done & ok, known[s.name],
                                                                  np.nan)
        for k in np.flatnonzero(todo):
            traces = {name: row[k] for name, row in rows.items()}
            traces["time"] = time
            try:
                values[k] = float(s.function(traces))
            except Exception as exc:
                raise ValueError(f"summaries: {s.name} failed at grid point "
                                 f"{sweep.grid.describe(int(k))}: {type(exc).__name__}: "
                                 f"{exc}") from exc
        ds[s.name] = (dims, values.reshape(sweep.grid.shape),
                      {"units": s.units, "long_name": s.long_name or s.name,
                       "computed_by": "user summary (Python API), from the stored traces"})
    return ds
