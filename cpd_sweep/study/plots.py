"""Figures from result files: parameter studies (the paper's Figs. 11-15) and bit traces
(Figs. 5, 7-10). Labels carry the units stored in the NetCDF attributes, converted to the
units a reader expects (rad s-1 -> rpm, rad -> revolutions, Pa -> MPa, and N -> kN, N m -> kN m
for values of 1000 and more).

``matplotlib`` is an optional dependency (``pip install -e '.[plot]'``); it is imported only
here, with the non-interactive Agg backend, so the simulation never needs it.
"""
from __future__ import annotations

import textwrap
from pathlib import Path

import numpy as np
import xarray as xr

from cpd_sweep.model.grading import load_table
from cpd_sweep.numerics.accumulate import RAD_S_TO_RPM

RAD_TO_REV = 1.0 / (2.0 * np.pi)
BAND_COLOURS = {"safe": "#d9f0d3", "moderate": "#fee8c8", "severe": "#f4cccc"}
# (variable, severity index whose bands shade the panel, axis label). Sa is stored with units
# "1" (its long_name says "in units of standard gravity"): the label says [g].
STUDY_PANELS = (("Sa", "Sa", "Sa, RMS bit axial acceleration [g]"),
                ("S1", "S1", "S1, bit rotary speed range / (2 Omega0) [-]"))
# Trace panels, top to bottom, each drawn only if the file holds the variable: the speeds
# (paper Figs. 5, 7, 9), the cumulative displacements (Figs. 8, 10), then the bit-rock forces.
TRACE_PANELS = ("bit_rotary_speed", "bit_axial_velocity", "bit_axial_displacement", "bit_angle",
                "weight_on_bit", "torque_on_bit")
# Panels drawn on one axis spanning the columns, one line per point (as in Figs. 8 and 10):
# the displacements grow smoothly, so overlaid lines compare the penetrations directly.
OVERLAID = ("bit_axial_displacement", "bit_angle")
TRACE_ROW_HEIGHT = 2.1  # inches per panel row


def _pyplot():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def display_units(units: str, values=None) -> tuple[float, str]:
    """``(factor, units)`` to show values stored in ``units``: Pa -> MPa (from 0.1 MPa), and
    N -> kN, N m -> kN m when the largest magnitude is 1000 or more; else unchanged."""
    vals = np.asarray([] if values is None else values)
    vals = vals[np.isfinite(vals)] if vals.dtype.kind in "fiu" else np.asarray([])
    big = float(np.max(np.abs(vals))) if vals.size else np.inf  # no values: convert
    if units == "Pa" and big >= 1e5:
        return 1e-6, "MPa"
    if units in ("N", "N m") and big >= 1e3:
        return 1e-3, "k" + units
    return 1.0, units


def label(var: xr.DataArray, name: str | None = None, units: str | None = None) -> str:
    """``long_name [units]`` of a variable or coordinate (name if it has no long_name);
    ``units`` overrides the stored units (after a conversion)."""
    text = var.attrs.get("long_name", name or var.name)
    units = var.attrs.get("units", "") if units is None else units
    return f"{text} [{units}]" if units not in ("", "1") else str(text)


def _wrap(text: str, width: int) -> str:
    """``text`` on lines of at most ``width`` characters, the trailing ``[units]`` unbroken."""
    head, sep, units = text.rpartition(" [")
    if not sep or not units.endswith("]"):
        head, units = text, None
    lines = textwrap.wrap(head, max(width, 8), break_long_words=False) or [""]
    if units is not None:
        tail = "[" + units
        if len(lines[-1]) + 1 + len(tail) <= width:
            lines[-1] += " " + tail
        else:
            lines.append(tail)
    return "\n".join(lines)


def _fit_labels(fig) -> None:
    """Re-wrap axis labels longer than their axis (and a suptitle wider than the figure), so
    that constrained layout can keep every label inside the figure; lays the figure out."""
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    texts = []
    for ax in fig.axes:
        box = ax.get_window_extent(renderer)
        texts += [(ax.yaxis.label, box.height, "height"), (ax.xaxis.label, box.width, "width")]
    if fig._suptitle is not None:
        texts.append((fig._suptitle, fig.bbox.width * 0.95, "width"))
    changed = False
    for text, room, side in texts:
        raw = text.get_text().replace("\n", " ")
        width = len(raw)
        while raw and getattr(text.get_window_extent(renderer), side) > room and width > 8:
            width = int(width * 0.85)
            text.set_text(_wrap(raw, width))
            changed = True
    if changed:
        fig.canvas.draw()


def _shade_bands(ax, table, index: str, top: float) -> set:
    thresholds = list(table.thresholds(index)) + [np.inf]
    shown = set()
    for level, band in enumerate(table.bands):
        lo, hi = thresholds[level], min(thresholds[level + 1], top)
        if lo < top and hi > lo:
            ax.axhspan(lo, hi, color=BAND_COLOURS[band], zorder=0, lw=0)
            shown.add(band)
    return shown


def _point_tag(ds: xr.Dataset, dim: str, value) -> str:
    """``dim = value units`` with the coordinate's display units (``mode = cpd``)."""
    coord = ds[dim]
    if coord.dtype.kind not in "fiu":
        return f"{dim} = {value}"
    factor, units = display_units(coord.attrs.get("units", ""), coord.values)
    units = "" if units == "1" else units
    return f"{dim} = {float(value) * factor:g} {units}".strip()


def plot_study(ds: xr.Dataset, x: str | None = None, hue: str | None = None, table=None):
    """Sa and S1 against the first swept axis, one line per value of the second, on the
    severity bands of ``table`` (default: the shipped reconstruction), with a legend of the
    bands under the panels. Swept values are shown in display units (Pa as MPa, N as kN from
    1000 N). Returns the figure."""
    plt = _pyplot()
    from matplotlib.patches import Patch
    table = table or load_table()
    dims = [d for d in ds["Sa"].dims]
    if len(dims) == 0 or len(dims) > 2:
        raise ValueError(f"plot_study needs one or two swept dimensions, got {dims}")
    x = x or dims[0]
    if hue is None and len(dims) == 2:
        hue = dims[1] if dims[0] == x else dims[0]
    xs = ds[x].values
    factor, xunits = (1.0, None) if xs.dtype.kind not in "fiu" else \
        display_units(ds[x].attrs.get("units", ""), xs)
    xplot = xs * factor if xs.dtype.kind in "fiu" else xs
    fig, axes = plt.subplots(1, len(STUDY_PANELS), figsize=(10, 4.4), layout="constrained")
    bands = set()
    for ax, (name, index, ylabel) in zip(axes, STUDY_PANELS):
        var = ds[name]
        groups = [(None, var)] if hue is None else \
            [(h, var.sel({hue: h})) for h in ds[hue].values]
        for h, line in groups:
            tag = None if h is None else _point_tag(ds, hue, h)
            ax.plot(xplot, line.transpose(x).values, "o-", label=tag, zorder=2)
        top = float(np.nanmax(var.values)) * 1.3 if np.isfinite(var.values).any() else 1.0
        bands |= _shade_bands(ax, table, index, max(top, 1e-12))
        ax.set_ylim(0, max(top, 1e-12))
        ax.set_xlabel(label(ds[x], x, xunits))
        ax.set_ylabel(ylabel)
        if hue is not None:
            ax.legend(fontsize="small")
    handles = [Patch(color=BAND_COLOURS[b], label=f"{b} band") for b in BAND_COLOURS if b in bands]
    if handles:
        fig.legend(handles=handles, loc="outside lower center", ncols=len(handles),
                   fontsize="small", frameon=False)
    fig.suptitle(ds.attrs.get("title", ""))
    _fit_labels(fig)
    return fig


def _trace_values(ds: xr.Dataset, name: str, line: xr.DataArray) -> tuple[np.ndarray, str]:
    """(values to draw, axis label) of one trace in display units; the displacements are
    counted from the first sample (the paper's cumulative displacements)."""
    var = ds[name]
    values = np.asarray(line.values, dtype=float)
    long_name = var.attrs.get("long_name", name)
    if name == "bit_rotary_speed":
        return values * RAD_S_TO_RPM, f"{long_name} [rpm]"
    if name in OVERLAID:
        t0 = float(ds["time"].values[0])
        since = f"{long_name}, since t = {t0:g} {ds['time'].attrs.get('units', 's')}"
        values = values - values[..., :1]
        if name == "bit_angle":
            return values * RAD_TO_REV, f"{since} [rev]"
        return values, f"{since} [{var.attrs.get('units', '')}]"
    factor, units = display_units(var.attrs.get("units", ""), var.values)
    return values * factor, label(var, name, units)


def plot_traces(ds: xr.Dataset, along: str | None = None):
    """Bit traces over time, one panel row per trace the file holds, in the order of
    :data:`TRACE_PANELS`: rotary speed [rpm], axial velocity, axial displacement and angle
    [rev] (both counted from the first sample), weight and torque on bit (in kN and kN m from
    1000 N and 1000 N m).

    Speeds and forces get one column per point of ``along`` (the one non-time dimension, if
    any), with a shared y axis per row: the impact oscillation would hide one line behind the
    other. The displacements grow smoothly, so each gets one axis spanning the columns (with
    its own time ticks, its scale differing from the columns') and a line per point in the
    column's colour, which compares the penetrations directly, as the paper's Figs. 8 and 10
    overlay non-impact drilling and CPD. Returns the figure."""
    plt = _pyplot()
    panels = [n for n in TRACE_PANELS if n in ds and "time" in ds[n].dims]
    if not panels:
        raise ValueError(f"plot_traces needs one of {', '.join(TRACE_PANELS)} over time")
    others = [d for d in ds[panels[0]].dims if d != "time"]
    if len(others) > 1:
        raise ValueError(f"plot_traces needs at most one dimension besides time, got {others}")
    along = along or (others[0] if others else None)
    points = [None] if along is None else list(ds[along].values)
    ncols = len(points)
    fig = plt.figure(figsize=(5 + 4 * ncols, 0.9 + TRACE_ROW_HEIGHT * len(panels)),
                     layout="constrained")
    grid = fig.add_gridspec(len(panels), ncols)
    first = None
    titled = False
    for row, name in enumerate(panels):
        bottom = row == len(panels) - 1
        if name in OVERLAID or ncols == 1:
            ax = fig.add_subplot(grid[row, :], sharex=first)
            first = first or ax
            for col, point in enumerate(points):
                line = ds[name] if point is None else ds[name].sel({along: point})
                values, ylabel = _trace_values(ds, name, line)
                tag = None if point is None else _point_tag(ds, along, point)
                ax.plot(ds["time"].values, values, lw=0.8, color=f"C{col}", label=tag)
            ax.set_ylabel(ylabel)
            if points[0] is not None and name in OVERLAID:
                ax.legend(fontsize="small")
            elif points[0] is not None and not titled:
                ax.set_title(_point_tag(ds, along, points[0]))
                titled = True
            row_axes = [ax]
        else:
            row_axes = []
            for col, point in enumerate(points):
                ax = fig.add_subplot(grid[row, col], sharex=first,
                                     sharey=row_axes[0] if row_axes else None)
                first = first or ax
                row_axes.append(ax)
                values, ylabel = _trace_values(ds, name, ds[name].sel({along: point}))
                ax.plot(ds["time"].values, values, lw=0.6, color=f"C{col}")
                if col == 0:
                    ax.set_ylabel(ylabel)
                else:
                    ax.tick_params(labelleft=False)
                if not titled:
                    ax.set_title(_point_tag(ds, along, point))
            titled = True
        for ax in row_axes:
            if bottom:
                ax.set_xlabel(label(ds["time"], "time"))
            elif len(row_axes) == 1 and ncols > 1:
                ax.set_xlabel(label(ds["time"], "time"), labelpad=1)  # own time scale
            else:
                ax.tick_params(labelbottom=False)
    fig.suptitle(ds.attrs.get("title", ""))
    _fit_labels(fig)
    return fig


def _output_path(path: Path, out: str | Path | None) -> Path:
    """The figure path: ``out`` itself if it names a file (its suffix picks the format), else
    ``out/<result stem>.png`` for a directory (an existing one, or a path without a suffix,
    created); default: the result file with ``.png``."""
    if out is None:
        return path.with_suffix(".png")
    out = Path(out)
    if out.is_dir() or (not out.exists() and out.suffix == ""):
        return out / f"{path.stem}.png"
    return out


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
    out = _output_path(path, out)
    with xr.open_dataset(path) as ds:
        has_traces = any(n in ds and "time" in ds[n].dims for n in TRACE_PANELS)
        if has_traces:
            start, end = time_window(ds, window)
            fig = plot_traces(ds.sel(time=slice(start, end)))
        else:
            fig = plot_study(ds)
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(out, dpi=120)
    finally:
        _pyplot().close(fig)
    return out
