"""Figures of the parameter studies (the paper's Figs. 11-15: Sa and S1 over a swept axis, one
curve per value of a second, on the severity bands), and :func:`plot_file`, which draws any
plain result file: its traces (:mod:`cpd_sweep.study.trace_plots`) if it has any, else the
study. Units, symbols and panel letters: :mod:`cpd_sweep.study.figure_style`.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import xarray as xr

from cpd_sweep.io import open_results
from cpd_sweep.model.grading import load_table
from cpd_sweep.study.figure_style import (BAND_NOTE, FAILED_LABEL, FAILED_STYLE, LINESTYLES,
                                          MARKERS,
                                          coincide_note, display_units, figure_title,
                                          fit_labels, label, letter_panels, mark_failed,
                                          output_path, point_tag, pyplot, save)
from cpd_sweep.study.trace_plots import TRACE_PANELS, plot_traces

BAND_COLOURS = {"safe": "#d9f0d3", "moderate": "#fee8c8", "severe": "#f4cccc"}
# (variable, severity index whose bands shade the panel, axis label). Sa is stored in CF's
# units "gravity" (9.80665 m s-2): the label says [g].
STUDY_PANELS = (("Sa", "Sa", "Sa, RMS bit axial acceleration [g]"),
                ("S1", "S1", "S1, bit speed range / (2 Ω0) [-]"))

__all__ = ["plot_study", "plot_traces", "plot_file", "time_window", "STUDY_PANELS"]


def _shade_bands(ax, table, index: str, top: float) -> set:
    thresholds = list(table.thresholds(index)) + [np.inf]
    shown = set()
    for level, band in enumerate(table.bands):
        lo, hi = thresholds[level], min(thresholds[level + 1], top)
        if lo < top and hi > lo:
            ax.axhspan(lo, hi, color=BAND_COLOURS[band], zorder=0, lw=0)
            shown.add(band)
    return shown


def _ok(ds: xr.Dataset, line_sel: dict, x: str):
    """True per x where the point's status is ok (all True without a status variable)."""
    if "status" not in ds:
        return None
    status = ds["status"] if not line_sel else ds["status"].sel(line_sel)
    return status.transpose(x).values == 0


def plot_study(ds: xr.Dataset, x: str | None = None, hue: str | None = None, table=None):
    """Sa (a) and S1 (b) against the first swept axis, one curve per value of the second
    (each with its own marker and line style, the legend in symbols and units: ``Ft = 0.5 kN
    m``), on the severity bands of ``table`` (default: the shipped reconstruction, said so
    under the panels). Curves that coincide are said to; failed or non-finite points get a red
    X on the panel's bottom edge. Swept values in display units (Pa as MPa, N as kN). Returns
    the figure."""
    plt = pyplot()
    from matplotlib.patches import Patch
    table = table or load_table()
    dims = list(ds["Sa"].dims)
    if len(dims) == 0 or len(dims) > 2:
        raise ValueError(f"plot_study needs one or two swept dimensions, got {dims}")
    x = x or dims[0]
    if hue is None and len(dims) == 2:
        hue = dims[1] if dims[0] == x else dims[0]
    xs = ds[x].values
    factor, xunits = (1.0, None) if xs.dtype.kind not in "fiu" else \
        display_units(ds[x].attrs.get("units", ""), xs)
    xplot = xs * factor if xs.dtype.kind in "fiu" else xs
    fig, axes = plt.subplots(1, len(STUDY_PANELS), figsize=(11, 4.8), layout="constrained")
    bands, failed = set(), 0
    for ax, (name, index, ylabel) in zip(axes, STUDY_PANELS):
        var = ds[name]
        groups = [({}, var)] if hue is None else \
            [({hue: h}, var.sel({hue: h})) for h in ds[hue].values]
        curves = {}
        for k, (sel, line) in enumerate(groups):
            tag = point_tag(ds, hue, sel[hue]) if sel else None
            y = line.transpose(x).values
            ax.plot(xplot, y, marker=MARKERS[k % len(MARKERS)], ls=LINESTYLES[k % len(LINESTYLES)],
                    mfc="none" if k % 2 else None, ms=7, label=tag, zorder=2 + k / 10)
            failed += mark_failed(ax, xplot, y, _ok(ds, sel, x), label=None)
            curves[tag] = y
        finite = var.values[np.isfinite(var.values)]
        top = float(finite.max()) * 1.3 if finite.size else 1.0
        bands |= _shade_bands(ax, table, index, max(top, 1e-12))
        ax.set_ylim(0, max(top, 1e-12))
        ax.set_xlabel(label(ds[x], x, xunits))
        ax.set_ylabel(ylabel)
        if hue is not None:
            coincide_note(ax, curves, top / 1.3)
        if hue is not None:
            ax.legend(fontsize="small", loc="upper right")
    letter_panels(axes)
    handles = [Patch(color=BAND_COLOURS[b], label=b) for b in BAND_COLOURS if b in bands]
    if failed:
        handles.append(plt.Line2D([], [], label=FAILED_LABEL, **FAILED_STYLE))
    if handles:
        fig.legend(handles=handles, loc="outside lower center", ncols=len(handles),
                   fontsize="small", frameon=False, title=BAND_NOTE, title_fontsize="small")
    fig.suptitle(figure_title(ds))
    fit_labels(fig)
    return fig


def time_window(ds: xr.Dataset, window="analysis") -> tuple[float, float]:
    """The time span [s] to draw: ``"analysis"`` (the summaries' window, from the file's
    ``t_transient`` attribute to the end; the whole record in files without it), ``"all"``,
    or ``(start, end)``."""
    t = ds["time"].values
    if window == "all":
        return float(t[0]), float(t[-1])
    if window == "analysis":
        return float(ds.attrs.get("t_transient", t[0])), float(t[-1])
    start, end = (float(v) for v in window)
    if not start < end:
        raise ValueError(f"time window {start:g}..{end:g} s: start must be before end")
    if end < t[0] or start > t[-1]:
        raise ValueError(f"time window {start:g}..{end:g} s lies outside the record "
                         f"({t[0]:g}..{t[-1]:g} s)")
    return start, end


def plot_file(path: str | Path, out: str | Path | None = None, window="analysis") -> Path:
    """Plot a result file (traces if it has any, else the parameter study) to PNG. ``out``:
    a file path, or a directory for ``<directory>/<result stem>.png`` (created if needed);
    default: the result file with ``.png``. Traces are drawn over ``window``
    (:func:`time_window`; default the summaries' window, as the paper shows 30 s).
    Returns the path written."""
    path = Path(path)
    out = output_path(path, out)
    with open_results(path, lazy=True) as ds:
        has_traces = any(n in ds and "time" in ds[n].dims for n in TRACE_PANELS)
        if has_traces:
            start, end = time_window(ds, window)
            fig = plot_traces(ds.sel(time=slice(start, end)))
        else:
            fig = plot_study(ds)
    return save(fig, out)
