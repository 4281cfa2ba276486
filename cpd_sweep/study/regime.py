"""Regimes of sweep points, the fraction of starts that stick, and how long a stick-slip takes
to go after the CPD tool switches on (issue 11, items 4-5; docs/validation.md, "Does CPD
remove a developed stick-slip?").

The classification is one small function, :func:`classify`. Today it reads the summary
``stick_fraction`` (share of the window with ``|bit rotary speed| < 0.1 rad s-1``): a point
whose bit sticks at all in the window is stick-slip (:func:`classify_by_stick`). A results
file that carries a ``regime`` summary with CF flags (``flag_values``, ``flag_meanings``) is
classified by it instead (:func:`classify_by_flags`), so the plots and tables of this module
take the richer regimes without change once the kernel writes them.

Also what a result says about its own protocol: the dimension over starts
(:func:`start_dim`), the CPD tool's switch-on time (:func:`switch_on_time`) and the
summaries' window (:func:`window_text`). Pure post-processing of xarray Datasets: no
simulation, no plotting.
"""
from __future__ import annotations

import tomllib

import numpy as np
import xarray as xr

from cpd_sweep.io import open_results
from cpd_sweep.study import ensembles

STICK_THRESHOLD = 0.1  # rad s-1, the kernel's stick threshold (model/metrics.py)
NO_STICK, STICK_SLIP = "no stick-slip", "stick-slip"
UNKNOWN = "unknown"  # the point failed, went non-finite or is pending
STICK_CLASSES = (NO_STICK, STICK_SLIP)
# Class names that count as "the start sticks" in :func:`fraction_sticking`; a regime summary
# whose meanings contain "stick" counts there too.
STICKING = (STICK_SLIP,)
# CF flag meanings (model/regime.py) read as these class names; others: "_" -> " "
ALIASES = {"stick_slip": STICK_SLIP, "unknown": UNKNOWN}


def start_dim(ds: xr.Dataset) -> str | None:
    """The dimension that runs over starts (:func:`cpd_sweep.study.ensembles.start_dim`:
    ``initial_state``, or the label axis it is zipped along); None if there is none."""
    try:
        return ensembles.start_dim(ds)
    except ValueError:
        return None


def switch_on_time(ds: xr.Dataset) -> float | None:
    """``impact_start_time`` [s] of a result (a coordinate, or the file's ``[params]``); None
    if the impacts start at 0 (the paper's runs) or the file does not say."""
    if "impact_start_time" in ds.coords:
        values = np.unique(ds["impact_start_time"].values)
        return float(values.max()) if values.max() > 0 else None
    for key in ("sweep_toml", "case_toml"):
        if key in ds.attrs:
            t_on = tomllib.loads(ds.attrs[key]).get("params", {}).get("impact_start_time", 0.0)
            return float(t_on) if t_on > 0 else None
    return None


def window_text(ds: xr.Dataset) -> str:
    """``window 570-600 s``: the summaries' window, from the S1 attribute and the run's end."""
    start = ds["S1"].attrs.get("window", "").removeprefix("t >= ").removesuffix(" s")
    solver = {}
    for key in ("sweep_toml", "case_toml"):
        if key in ds.attrs:
            solver = tomllib.loads(ds.attrs[key]).get("solver", {})
    try:
        return f"window {float(start):g}-{float(solver['t_end']):g} s"
    except (KeyError, ValueError):
        return ds["S1"].attrs.get("window", "")


def _ok(ds: xr.Dataset) -> xr.DataArray:
    """True where the point ended ok (every point of a file without ``status``)."""
    if "status" not in ds:
        return xr.full_like(ds["stick_fraction"], True, dtype=bool)
    return ds["status"] == 0


def classify_by_stick(ds: xr.Dataset) -> xr.DataArray:
    """Class name per point from ``stick_fraction``: ``stick-slip`` where it is > 0 (the bit
    stuck at some sample of the window), ``no stick-slip`` where it is 0, ``unknown`` where
    the point is not ok or the value is NaN."""
    if "stick_fraction" not in ds:
        raise KeyError("classify: the Dataset has neither 'regime' nor 'stick_fraction'; "
                       "run the sweep with stick_fraction among output.summary")
    sf = ds["stick_fraction"]
    names = xr.where(sf > 0, STICK_SLIP, NO_STICK).astype(object)
    return names.where(_ok(ds) & np.isfinite(sf), UNKNOWN).rename("regime")


def classify_by_flags(ds: xr.Dataset, var: str = "regime") -> xr.DataArray:
    """Class name per point from an integer summary with CF ``flag_values`` and
    ``flag_meanings``, as ``model.regime`` writes it (``stick_slip`` reads as ``stick-slip``,
    other underscores as spaces: ``torsional oscillation``); values not among the flags, and
    points not ok, are ``unknown``."""
    da = ds[var]
    try:
        values = np.atleast_1d(da.attrs["flag_values"]).tolist()
        meanings = str(da.attrs["flag_meanings"]).split()
    except KeyError as exc:
        raise KeyError(f"classify: {var} has no CF {exc.args[0]} attribute") from None
    if len(values) != len(meanings):
        raise ValueError(f"classify: {var} has {len(values)} flag_values but "
                         f"{len(meanings)} flag_meanings")
    lookup = {int(v): ALIASES.get(m, m.replace("_", " ")) for v, m in zip(values, meanings)}
    raw = np.asarray(da.values)
    names = np.full(raw.shape, UNKNOWN, dtype=object)
    for v, m in lookup.items():
        names[raw == v] = m
    out = xr.DataArray(names, dims=da.dims, coords=da.coords, name="regime")
    return out.where(_ok(ds), UNKNOWN)


def classify(ds: xr.Dataset) -> xr.DataArray:
    """Class name (a string) per point: by the ``regime`` summary when the file has one, else
    by ``stick_fraction`` (:func:`classify_by_stick`)."""
    if "regime" in ds and "flag_meanings" in ds["regime"].attrs:
        return classify_by_flags(ds)
    return classify_by_stick(ds)


def sticks(names: xr.DataArray) -> xr.DataArray:
    """1.0 where a class name is a sticking regime, 0.0 where it is not, NaN where unknown."""
    flag = xr.apply_ufunc(np.vectorize(lambda s: s in STICKING or "stick" in s.split(),
                                       otypes=[bool]), names)
    return flag.astype(float).where(names != UNKNOWN)


def fraction_sticking(ds: xr.Dataset, start_dim: str = "start") -> xr.DataArray:
    """Per point of the other axes, the fraction of the starts along ``start_dim`` that end in
    a sticking regime (0-1; the unknown starts are left out of the count, NaN if all are)."""
    if start_dim not in ds.dims:
        raise KeyError(f"fraction_sticking: no dimension {start_dim!r}; dimensions: "
                       f"{', '.join(map(str, ds.dims))}")
    frac = sticks(classify(ds)).mean(start_dim, skipna=True)
    frac.attrs = {"units": "1", "long_name": "fraction of starts that end in stick-slip"}
    return frac.rename("fraction_sticking")


def majority(names: xr.DataArray, start_dim: str = "start") -> tuple[xr.DataArray, xr.DataArray]:
    """``(class, agree)`` per point of the other axes: the most frequent known class along
    ``start_dim`` (ties go to the sticking one, the worse for a driller) and whether every
    known start gave it."""
    moved = names.transpose(..., start_dim)
    flat = moved.values.reshape(-1, moved.shape[-1])
    best, agree = [], []
    for row in flat:
        known = [s for s in row if s != UNKNOWN]
        if not known:
            best.append(UNKNOWN)
            agree.append(True)
            continue
        counts = {s: known.count(s) for s in dict.fromkeys(known)}
        top = max(counts.values())
        tied = [s for s, c in counts.items() if c == top]
        stuck = [s for s in tied if s in STICKING or "stick" in s.split()]
        best.append(stuck[0] if stuck else tied[0])
        agree.append(len(counts) == 1)
    shape = moved.shape[:-1]
    dims = moved.dims[:-1]
    coords = {k: v for k, v in moved.coords.items() if start_dim not in v.dims}
    return (xr.DataArray(np.array(best, dtype=object).reshape(shape), dims=dims, coords=coords),
            xr.DataArray(np.array(agree).reshape(shape), dims=dims, coords=coords))


def cure_times(speed: xr.DataArray, t_on: float, window: float = 30.0,
               threshold: float = STICK_THRESHOLD) -> xr.DataArray:
    """How long a stick-slip takes to go after the CPD tool starts, per point [s].

    ``speed``: bit rotary speed traces [rad s-1] along ``time`` [s]; ``t_on`` [s]: the start of
    the impacts (``impact_start_time``). The time is that of the last stuck sample
    (``|speed| < threshold``) after ``t_on``, minus ``t_on``: 0 if the bit never sticks after
    ``t_on``; ``inf`` if it still sticks in the last ``window`` seconds of the record (not
    cured); NaN for a trace with NaNs (a failed point). The resolution is the trace's sample
    spacing, and a stick shorter than it can be missed."""
    if "time" not in speed.dims:
        raise KeyError("cure_times: the trace has no 'time' dimension")
    t = speed["time"].values
    if not t[0] <= t_on < t[-1]:
        raise ValueError(f"cure_times: t_on = {t_on} s lies outside the record "
                         f"({t[0]}..{t[-1]} s)")
    after = speed.sel(time=slice(t_on, None))
    stuck = np.abs(after) < threshold
    times = after["time"]
    last = times.where(stuck).max("time")  # NaN where it never sticks
    out = xr.where(stuck.any("time"), last - t_on, 0.0)
    out = xr.where(last >= t[-1] - window, np.inf, out)
    out = out.where(np.isfinite(after).all("time"))
    out.attrs = {"units": "s", "long_name": "time from t_on to the last stick"}
    return out.rename("cure_time")


def _rows(ds: xr.Dataset):
    """Each (Fa, Ft) of a result as ``(selection, "Fa kN | Ft kN m")``."""
    fa, ft = "axial_impact_amplitude", "torsional_impact_amplitude"
    for a in ds[fa].values:
        for b in ds[ft].values:
            yield {fa: a, ft: b}, f"{a / 1e3:g} | {b / 1e3:g}"


def report(ds: xr.Dataset, start_dim: str = "start", t_on: float | None = None) -> str:
    """A markdown table per (Fa, Ft): with ``start_dim``, the class of each start and the
    fraction that stick; else S1, the stuck share, the time of the last stick after ``t_on``
    (when given and the file has the bit speed trace), the bounce share and Sa [g]."""
    lines = []
    names = classify(ds)
    if start_dim in ds.dims:
        starts = [str(v) for v in ds[start_dim].values]
        frac = fraction_sticking(ds, start_dim)
        lines += ["| Fa [kN] | Ft [kN m] | " + " | ".join(starts) + " | fraction that stick |",
                  "|---" * (len(starts) + 3) + "|"]
        for sel, tag in _rows(ds):
            cells = [f"{c} (S1 {s1:.2f})" for c, s1 in zip(names.sel(sel).values,
                                                          ds["S1"].sel(sel).values)]
            lines.append(f"| {tag} | " + " | ".join(cells) + f" | {float(frac.sel(sel)):.2f} |")
        return "\n".join(lines)
    cure = (cure_times(ds["bit_rotary_speed"], t_on)
            if t_on is not None and "bit_rotary_speed" in ds else None)
    lines += ["| Fa [kN] | Ft [kN m] | regime | S1 | stuck [%] | last stick after t_on [s] "
              "| off bottom [%] | Sa [g] |", "|---" * 8 + "|"]
    for sel, tag in _rows(ds):
        c = "" if cure is None else float(cure.sel(sel))
        c = c if c == "" else ("still sticks" if np.isinf(c) else f"{c:.1f}")
        lines.append(f"| {tag} | {names.sel(sel).item()} | {float(ds['S1'].sel(sel)):.3f} | "
                     f"{100 * float(ds['stick_fraction'].sel(sel)):.1f} | {c} | "
                     f"{100 * float(ds['bounce_fraction'].sel(sel)):.1f} | "
                     f"{float(ds['Sa'].sel(sel)):.3f} |")
    return "\n".join(lines)


if __name__ == "__main__":  # python -m cpd_sweep.study.regime RESULT.nc [T_ON]
    import sys
    with open_results(sys.argv[1], lazy=True) as result:
        print(report(result.load(), t_on=float(sys.argv[2]) if len(sys.argv) > 2 else None))
