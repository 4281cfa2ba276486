"""Bit traces over time (the paper's Figs. 5, 7-10): the slow motion over the whole window as
a min-max envelope with its bin mean (a 30 s window of a 20 Hz impact oscillation drawn raw is
a solid band), and beside it a zoom on the window's last second drawn raw, where the impact
oscillation shows. Units: rpm, m/s, m, rev, kN, kN m (:mod:`cpd_sweep.study.figure_style`).
"""
from __future__ import annotations

import numpy as np
import xarray as xr

from cpd_sweep.study.figure_style import (LINESTYLES, MARKERS, coincide_note, display_units,
                                          figure_title, fit_labels, label, letter_panels,
                                          mark_failed, point_tag, pyplot)

RAD_TO_REV = 1.0 / (2.0 * np.pi)
# Trace panels, top to bottom, each drawn only if the file holds the variable: the speeds
# (paper Figs. 5, 7, 9), the cumulative displacements (Figs. 8, 10), then the bit-rock forces.
TRACE_PANELS = ("bit_rotary_speed", "bit_axial_velocity", "bit_axial_displacement", "bit_angle",
                "weight_on_bit", "torque_on_bit")
# Panels drawn on one axis spanning the columns, one line per point (as in Figs. 8 and 10):
# the displacements grow smoothly, so overlaid lines compare the penetrations directly.
OVERLAID = ("bit_axial_displacement", "bit_angle")
SHORT = {"bit_rotary_speed": "bit speed", "bit_axial_velocity": "bit axial velocity",
         "bit_axial_displacement": "axial displacement", "bit_angle": "bit angle",
         "weight_on_bit": "WOB", "torque_on_bit": "TOB"}
ZOOM = 1.0      # s: the raw zoom at the window's end (20 impact periods at 20 Hz)
N_BINS = 150    # bins of the envelope over the window (0.2 s = 4 periods of 20 Hz in 30 s)
ROW_HEIGHT = 2.0  # inches per panel row


def trace_values(ds: xr.Dataset, name: str, line: xr.DataArray) -> tuple[np.ndarray, str]:
    """(values to draw, one-line axis label) of one trace in display units; the displacements
    are counted from the first sample (the paper's cumulative displacements)."""
    values = np.asarray(line.values, dtype=float)
    if name == "bit_angle":
        return (values - values[..., :1]) * RAD_TO_REV, f"{SHORT[name]} [rev]"
    if name == "bit_axial_displacement":
        return values - values[..., :1], f"{SHORT[name]} [m]"
    factor, units = display_units(ds[name].attrs.get("units", ""), values)
    return values * factor, f"{SHORT.get(name, name)} [{units}]"


def envelope(t: np.ndarray, y: np.ndarray, n_bins: int = N_BINS):
    """``(t_mid, low, high, mean)`` of ``y`` in ``n_bins`` bins of equal sample count (the
    last one takes the remainder); None if a bin would hold fewer than 4 samples."""
    n = y.size // n_bins
    if n < 4:
        return None
    edges = np.arange(n_bins) * n  # the remainder (< n samples) joins the last bin
    count = np.diff(np.append(edges, y.size))
    return (np.add.reduceat(t, edges) / count, np.minimum.reduceat(y, edges),
            np.maximum.reduceat(y, edges), np.add.reduceat(y, edges) / count)


def _draw(ax, t, y, colour, style: int | None, tag=None, enveloped=True):
    """One trace on ``ax``: the envelope and bin mean if ``enveloped`` (and long enough), else
    raw; ``style``: the index of a line style and marker that tells overlaid curves apart
    (None: a plain line); a red X where the trace stops being finite."""
    env = envelope(t, y) if enveloped else None
    look = dict(color=colour, label=tag)
    if style is not None:
        look.update(ls=LINESTYLES[style % len(LINESTYLES)], marker=MARKERS[style % len(MARKERS)],
                    ms=5, mfc="none" if style % 2 else colour)
    if env is None:
        ax.plot(t, y, lw=0.8, markevery=max(t.size // 8, 1), **look)
    else:
        mid, lo, hi, mean = env
        ax.fill_between(mid, lo, hi, color=colour, alpha=0.3, lw=0)
        ax.plot(mid, mean, lw=1.1, markevery=max(mid.size // 8, 1), **look)
    mark_failed(ax, t, y, first=True)
    return env is not None


def plot_traces(ds: xr.Dataset, along: str | None = None, zoom: float = ZOOM):
    """Bit traces over time, one panel row per trace the file holds (:data:`TRACE_PANELS`):
    bit speed [rpm], axial velocity [m/s], axial displacement [m] and angle [rev] (both from
    the first sample), WOB [kN] and TOB [kN m].

    Each point of ``along`` (the one non-time dimension, if any) gets a column pair: the whole
    window as a min-max envelope with its bin mean, and the raw last ``zoom`` s (for windows
    longer than twice that); speeds and forces share the y axis along a row. The
    displacements of all points share one axis (as the paper's Figs. 8 and 10 overlay
    non-impact drilling and CPD), distinguished by line style and marker, with a note where
    they coincide. Panels lettered (a), (b), ... Returns the figure."""
    plt = pyplot()
    from matplotlib.patches import Patch
    panels = [n for n in TRACE_PANELS if n in ds and "time" in ds[n].dims]
    if not panels:
        raise ValueError(f"plot_traces needs one of {', '.join(TRACE_PANELS)} over time")
    others = [d for d in ds[panels[0]].dims if d != "time"]
    if len(others) > 1:
        raise ValueError(f"plot_traces needs at most one dimension besides time, got {others}")
    along = along or (others[0] if others else None)
    points = [None] if along is None else list(ds[along].values)
    t = np.asarray(ds["time"].values, dtype=float)
    zoomed = t.size > 1 and t[-1] - t[0] > 2 * zoom
    in_zoom = t >= t[-1] - zoom
    per = 2 if zoomed else 1
    ncols = len(points) * per
    fig = plt.figure(figsize=((5.5 if zoomed else 4.5) * len(points) + 1.5,
                              1.3 + ROW_HEIGHT * len(panels)), layout="constrained")
    grid = fig.add_gridspec(len(panels), ncols, width_ratios=[3, 1.2] * len(points)
                            if zoomed else None)
    tags = [None if p is None else point_tag(ds, along, p) for p in points]
    window_axes, zoom_axes, enveloped = [], [], False
    title_row = next((r for r, n in enumerate(panels) if n not in OVERLAID or len(points) == 1),
                     None)
    for row, name in enumerate(panels):
        bottom = row == len(panels) - 1
        lines = [(k, ds[name] if p is None else ds[name].sel({along: p}))
                 for k, p in enumerate(points)]
        if name in OVERLAID or len(points) == 1:
            slots = [(grid[row, :ncols - 1] if zoomed else grid[row, :],
                      grid[row, ncols - 1] if zoomed else None, lines)]
        else:
            slots = [(grid[row, k * per], grid[row, k * per + 1] if zoomed else None, [(k, line)])
                     for k, line in lines]
        row_axes = []
        for col, (wslot, zslot, group) in enumerate(slots):
            ax = fig.add_subplot(wslot, sharex=window_axes[0] if window_axes else None,
                                 sharey=row_axes[0] if row_axes and name not in OVERLAID
                                 else None)
            window_axes.append(ax)
            row_axes.append(ax)
            curves = {}
            for k, line in group:
                values, ylabel = trace_values(ds, name, line)
                enveloped |= _draw(ax, t, values, f"C{k}", k if len(group) > 1 else None,
                                   tags[k])
                curves[tags[k]] = values
            if col == 0:
                ax.set_ylabel(ylabel)
            else:
                ax.tick_params(labelleft=False)
            if len(group) > 1:
                ax.legend(fontsize="x-small", loc="upper left")
                scale = max(float(np.nanmax(np.abs(v))) for v in curves.values()) or 1.0
                coincide_note(ax, curves, scale)
            if zoomed:
                ax.axvspan(t[in_zoom][0], t[-1], color="0.5", alpha=0.15, lw=0)
                zax = fig.add_subplot(zslot, sharex=zoom_axes[0] if zoom_axes else None,
                                      sharey=None if name in OVERLAID else row_axes[0])
                zoom_axes.append(zax)
                for k, line in group:
                    values, _ = trace_values(ds, name, line)
                    part = values[in_zoom] - (values[in_zoom][0] if name in OVERLAID else 0)
                    _draw(zax, t[in_zoom], part, f"C{k}", k if len(group) > 1 else None,
                          enveloped=False)
                if name in OVERLAID:
                    zax.text(0.03, 0.95, f"from t = {t[in_zoom][0]:g} s", va="top",
                             transform=zax.transAxes, fontsize="x-small")
                else:
                    zax.tick_params(labelleft=False)
                row_axes.append(zax)
                if row == title_row:
                    zax.set_title(f"last {zoom:g} s, raw", fontsize="small")
            if row == title_row and len(group) == 1 and tags[group[0][0]] is not None:
                ax.set_title(tags[group[0][0]], fontsize="small")
        for ax in row_axes:
            if bottom:
                ax.set_xlabel(label(ds["time"], "time"))
            elif name not in OVERLAID or len(points) == 1:
                ax.tick_params(labelbottom=False)
    letter_panels([ax for ax in fig.axes])
    handles = [Patch(color="C0", alpha=0.3, label="min-max in bins of "
                     f"{(t[-1] - t[0]) / N_BINS:.2g} s"),
               plt.Line2D([], [], color="C0", label="bin mean")] if enveloped else []
    if zoomed:
        handles.append(Patch(color="0.5", alpha=0.15, label=f"span of the {zoom:g} s zoom"))
    if handles:
        fig.legend(handles=handles, loc="outside lower center", ncols=len(handles),
                   fontsize="small", frameon=False)
    span = f"{t[0]:g}-{t[-1]:g} s" if t.size else ""
    fig.suptitle(f"{figure_title(ds)}, {span}".strip(", "))
    fit_labels(fig)
    return fig
