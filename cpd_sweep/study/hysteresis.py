"""Hysteresis curves of a continuation sweep (issue 11, item 6): a summary along the continued
axis, going up and coming down, in one panel, so that an amplitude where stick-slip goes on
the way up and comes back at another on the way down shows as two branches.

``python -m cpd_sweep plot results/fig11_continuation.nc`` comes here (through
:func:`cpd_sweep.study.regime_plots.plot_any`) for any result with a ``direction`` dimension.
"""
from __future__ import annotations

import numpy as np
import xarray as xr

from cpd_sweep.study.figure_style import (FAILED_LABEL, FAILED_STYLE, coincide, display_units,
                                          fit_labels, label, letter_panels, mark_failed,
                                          point_tag, pyplot, symbol)

# (variable, label, scale to display units): S1 is the paper's index, the stuck share says
# whether the bit still sticks at all, the peak speed how violent the slip is
PANELS = (("S1", "S1 [-]", 1.0), ("stick_fraction", "time stuck [%]", 100.0),
          ("bit_speed_max_rpm", "peak bit speed [rpm]", 1.0))
STYLES = {"up": dict(ls="-", marker="^", label="going up"),
          "down": dict(ls="--", marker="v", mfc="none", label="coming down")}


def continued_axis(ds: xr.Dataset) -> str:
    """The axis a continuation sweep ran along, from its ``continuation`` attribute
    (``"axis=NAME, direction=..."``); raises ValueError for a file that is not one."""
    text = str(ds.attrs.get("continuation", ""))
    for part in text.split(","):
        key, _, value = part.strip().partition("=")
        if key == "axis" and value in ds.dims:
            return value
    raise ValueError("not a continuation sweep's result (no continuation attribute naming "
                     "one of its dimensions); hysteresis curves need [continuation] axis")


def _axis_label(ds: xr.Dataset, axis: str) -> tuple[str, float]:
    """Label with display units, and the factor from SI."""
    factor, units = display_units(ds[axis].attrs.get("units", ""), ds[axis].values)
    return label(ds[axis], axis, units), factor


def _curves_coincide(up: np.ndarray, down: np.ndarray) -> bool:
    """Branches closer than 1 % of the panel's largest value (the markers of one then hide
    the other's)."""
    both = np.concatenate([up, down])
    both = both[np.isfinite(both)]
    return bool(both.size) and coincide(up, down, float(np.abs(both).max()))


def plot_hysteresis(ds: xr.Dataset, panels=PANELS):
    """Figure with one panel per summary in ``panels`` (those in ``ds``), each with the up and
    down branches along the continued axis; further dimensions (e.g. a second amplitude) get
    one colour per value. Returns the matplotlib Figure."""
    plt = pyplot()

    axis = continued_axis(ds)
    if "direction" not in ds.dims:
        raise ValueError("the continuation ran in one direction only; hysteresis curves need "
                         "direction = \"both\"")
    panels = [p for p in panels if p[0] in ds]
    others = [d for d in ds[panels[0][0]].dims if d not in (axis, "direction")]
    stacked = ds.stack(_line=others) if others else ds.expand_dims(_line=[0])
    xlabel, xscale = _axis_label(ds, axis)
    x = ds[axis].values * xscale
    fig, axes = plt.subplots(1, len(panels), figsize=(4.2 * len(panels), 3.6),
                             squeeze=False, constrained_layout=True)
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    failed = 0
    for ax, (name, ylabel, scale) in zip(axes[0], panels):
        notes = []
        for k in range(stacked.sizes["_line"]):
            line = stacked[name].isel(_line=k)
            suffix = ""
            if others:
                suffix = ", " + ", ".join(point_tag(ds, d, stacked[d].values[k])
                                          for d in others)
            values = {}
            for direction in ("up", "down"):
                y = line.sel(direction=direction).transpose(axis).values * scale
                values[direction] = y
                style = dict(STYLES[direction], label=STYLES[direction]["label"] + suffix)
                ax.plot(x, y, color=colours[k % len(colours)], ms=6, **style)
                failed += mark_failed(ax, x, y, label=None)
            if _curves_coincide(values["up"], values["down"]):
                notes.append("branches coincide" + suffix)
        # every panel's quantity is >= 0: from 0, as a zoom would inflate small differences
        ax.set_ylim(0.0, 1.12 * max(ax.get_ylim()[1], 1e-12))
        ax.set_xlabel(xlabel)
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
        if notes:
            ax.text(0.02, 0.02, "\n".join(notes), transform=ax.transAxes, fontsize=8,
                    va="bottom", color="0.3")
    handles = axes[0][0].get_legend_handles_labels()[0]
    if failed:
        handles.append(plt.Line2D([], [], label=FAILED_LABEL, **FAILED_STYLE))
    axes[0][0].legend(handles=handles, fontsize=8, loc="lower right")
    letter_panels(axes[0])
    fig.suptitle(f"{ds.attrs.get('sweep_name', 'continuation')}: up and down along "
                 f"{symbol(ds, axis)} (each point starts from the previous point's final "
                 "state)", fontsize=10)
    fit_labels(fig)
    return fig


__all__ = ["plot_hysteresis", "continued_axis", "PANELS"]
