"""Figures from result files: parameter studies (the paper's Figs. 11-15) and bit traces
(Figs. 5, 7-10). Labels carry the units stored in the NetCDF attributes.

``matplotlib`` is an optional dependency (``pip install -e '.[plot]'``); it is imported only
here, with the non-interactive Agg backend, so the simulation never needs it.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import xarray as xr

from cpd_sweep.grading import load_table

RAD_S_TO_RPM = 60.0 / (2.0 * np.pi)
BAND_COLOURS = {"safe": "#d9f0d3", "moderate": "#fee8c8", "severe": "#f4cccc"}
# (variable, severity index whose bands shade the panel, axis label)
STUDY_PANELS = (("Sa", "Sa", "Sa: RMS bit axial acceleration [g]"),
                ("S1", "S1", "S1: bit speed range / (2 Omega0) [-]"))
TRACE_PANELS = ("bit_axial_velocity", "bit_rotary_speed")


def _pyplot():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def label(var: xr.DataArray, name: str | None = None) -> str:
    """``long_name [units]`` of a variable or coordinate (name if it has no long_name)."""
    text = var.attrs.get("long_name", name or var.name)
    units = var.attrs.get("units", "")
    return f"{text} [{units}]" if units not in ("", "1") else str(text)


def _shade_bands(ax, table, index: str, top: float) -> None:
    thresholds = list(table.thresholds(index)) + [np.inf]
    for level, band in enumerate(table.bands):
        lo, hi = thresholds[level], min(thresholds[level + 1], top)
        if lo < top and hi > lo:
            ax.axhspan(lo, hi, color=BAND_COLOURS[band], zorder=0, lw=0)


def plot_study(ds: xr.Dataset, x: str | None = None, hue: str | None = None, table=None):
    """Sa and S1 against the first swept axis, one line per value of the second, on the
    severity bands of ``table`` (default: the shipped reconstruction). Returns the figure."""
    plt = _pyplot()
    table = table or load_table()
    dims = [d for d in ds["Sa"].dims]
    if len(dims) == 0 or len(dims) > 2:
        raise ValueError(f"plot_study needs one or two swept dimensions, got {dims}")
    x = x or dims[0]
    if hue is None and len(dims) == 2:
        hue = dims[1] if dims[0] == x else dims[0]
    fig, axes = plt.subplots(1, len(STUDY_PANELS), figsize=(10, 4), constrained_layout=True)
    for ax, (name, index, ylabel) in zip(axes, STUDY_PANELS):
        var = ds[name]
        groups = [(None, var)] if hue is None else \
            [(h, var.sel({hue: h})) for h in ds[hue].values]
        for h, line in groups:
            tag = None if h is None else f"{hue} = {h} {ds[hue].attrs.get('units', '')}".strip()
            ax.plot(ds[x].values, line.transpose(x).values, "o-", label=tag, zorder=2)
        top = float(np.nanmax(var.values)) * 1.3 if np.isfinite(var.values).any() else 1.0
        _shade_bands(ax, table, index, max(top, 1e-12))
        ax.set_ylim(0, max(top, 1e-12))
        ax.set_xlabel(label(ds[x], x))
        ax.set_ylabel(ylabel)
        if hue is not None:
            ax.legend(fontsize="small")
    fig.suptitle(ds.attrs.get("title", ""))
    return fig


def plot_traces(ds: xr.Dataset, along: str | None = None):
    """Bit axial velocity and rotary speed (rpm) over time, one column per point of ``along``
    (the one non-time dimension, if any; columns, because the impact oscillation would hide
    one line behind the other). Returns the figure."""
    plt = _pyplot()
    others = [d for d in ds["bit_rotary_speed"].dims if d != "time"]
    if len(others) > 1:
        raise ValueError(f"plot_traces needs at most one dimension besides time, got {others}")
    along = along or (others[0] if others else None)
    points = [None] if along is None else list(ds[along].values)
    fig, axes = plt.subplots(len(TRACE_PANELS), len(points), figsize=(5 + 4 * len(points), 6),
                             sharex=True, sharey="row", squeeze=False, constrained_layout=True)
    for col, point in enumerate(points):
        for row, name in enumerate(TRACE_PANELS):
            ax, var = axes[row, col], ds[name]
            line = var if point is None else var.sel({along: point})
            scale, units = (RAD_S_TO_RPM, "rpm") if name == "bit_rotary_speed" else \
                (1.0, var.attrs.get("units", ""))
            ax.plot(ds["time"].values, line.values * scale, lw=0.6)
            ax.set_ylabel(f"{var.attrs.get('long_name', name)} [{units}]")
            if point is not None and row == 0:
                ax.set_title(f"{along} = {point}")
        axes[-1, col].set_xlabel(label(ds["time"], "time"))
    fig.suptitle(ds.attrs.get("title", ""))
    return fig


def plot_file(path: str | Path, out: str | Path | None = None) -> Path:
    """Plot a result file (traces if it has any, else the parameter study) to PNG."""
    path = Path(path)
    out = Path(out) if out else path.with_suffix(".png")
    with xr.open_dataset(path) as ds:
        fig = plot_traces(ds) if "bit_rotary_speed" in ds and "time" in ds["bit_rotary_speed"].dims \
            else plot_study(ds)
    fig.savefig(out, dpi=120)
    _pyplot().close(fig)
    return out
