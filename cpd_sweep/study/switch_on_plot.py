"""The switch-on transient of a cure map (docs/validation.md, "Does CPD remove a developed
stick-slip?"): the bit speed before and after t_on, t_on and the ramp marked, and in the
summaries' window, one row per chosen (Fa, Ft) point.
"""
from __future__ import annotations

import tomllib

import numpy as np
import xarray as xr

from cpd_sweep.numerics.accumulate import RAD_S_TO_RPM
from cpd_sweep.study.figure_style import (figure_title, fit_labels, letter_panels, mark_failed,
                                          point_tag, pyplot)
from cpd_sweep.study.regime import cure_times, switch_on_time, window_text

FA, FT = "axial_impact_amplitude", "torsional_impact_amplitude"


def default_points(ds: xr.Dataset) -> list[dict]:
    """Points to show in the switch-on transient: no impact, the paper's CPD (5 kN, 1 kN m) if
    swept, and the largest Fa at the largest Ft."""
    fa, ft = ds[FA].values, ds[FT].values
    chosen = [{FA: fa.min(), FT: ft.min()}]
    if 5e3 in fa and 1e3 in ft:
        chosen.append({FA: 5e3, FT: 1e3})
    chosen.append({FA: fa.max(), FT: ft.max()})
    out = []
    for c in chosen:
        if c not in out:
            out.append(c)
    return out


def plot_switch_on(ds: xr.Dataset, points: list[dict] | None = None, before: float = 20.0,
                   after: float = 40.0, t_on: float | None = None):
    """The bit rotary speed [rpm], one row per point (``points``: dicts of coordinate values;
    default :func:`default_points`): on the left from ``before`` s before t_on to ``after`` s
    after it, t_on and the ramp marked; on the right the summaries' window, the state the
    summaries describe. The top drive's mean speed without impact and 0 rpm dashed. Returns
    the figure."""
    plt = pyplot()
    t_on = switch_on_time(ds) if t_on is None else t_on
    if t_on is None or "bit_rotary_speed" not in ds:
        raise ValueError("plot_switch_on needs a bit_rotary_speed trace and an "
                         "impact_start_time > 0")
    points = points or default_points(ds)
    ramp = 0.0
    if "sweep_toml" in ds.attrs:
        ramp = tomllib.loads(ds.attrs["sweep_toml"]).get("params", {}).get("impact_ramp_time", 0)
    trace = ds["bit_rotary_speed"]
    t_end = float(trace["time"].values[-1])
    start = float(ds["S1"].attrs.get("window", "t >= nan").split()[-2])
    start = start if np.isfinite(start) else t_end - 30.0
    cure = cure_times(trace, t_on)
    omega0 = float(ds["bit_speed_mean_rpm"].sel({FA: 0.0, FT: 0.0}).median()) \
        if "bit_speed_mean_rpm" in ds and 0.0 in ds[FA] and 0.0 in ds[FT] else None
    fig, axes = plt.subplots(len(points), 2, figsize=(11, 1.9 * len(points) + 1.2), sharey=True,
                             layout="constrained", squeeze=False, width_ratios=(2, 1))
    spans = ((t_on - before, t_on + after), (start, t_end))
    for row, point in zip(axes, points):
        line = trace.sel(point)
        for col, (ax, (a, b)) in enumerate(zip(row, spans)):
            part = line.sel(time=slice(a, b))
            ax.plot(part["time"], part.values * RAD_S_TO_RPM, lw=0.7, color="#0072B2")
            mark_failed(ax, part["time"].values, part.values, first=True)
            ax.axhline(0.0, color="black", lw=0.6, ls=":")
            if omega0 is not None:
                ax.axhline(omega0, color="grey", lw=0.6, ls="--")
            if col == 0:
                ax.axvspan(t_on, t_on + ramp, color="#E69F00", alpha=0.3, lw=0)
                ax.axvline(t_on, color="#D55E00", lw=1.2)
        c = float(cure.sel(point))
        fate = ("still sticks at the end" if np.isinf(c) else "never sticks after t_on"
                if c == 0 else f"last stick at t_on + {c:.1f} s")
        tag = ", ".join(point_tag(ds, k, point[k]) for k in (FA, FT))
        row[0].set_title(f"{tag}: {fate}", fontsize="small", loc="left")
        stuck = (f", stuck {100 * float(ds['stick_fraction'].sel(point)):.0f} %"
                 if "stick_fraction" in ds else "")
        row[1].set_title(f"S1 {float(ds['S1'].sel(point)):.2f}{stuck}", fontsize="small",
                         loc="left")
        row[0].set_ylabel("bit speed [rpm]")
    letter_panels(axes.ravel())
    axes[-1, 0].set_xlabel("time [s], around the switch-on")
    axes[-1, 1].set_xlabel(f"time [s], {window_text(ds)}")
    axes[0, 0].annotate("CPD on", (t_on + ramp, 0.97), xycoords=("data", "axes fraction"),
                        xytext=(4, 0), textcoords="offset points", va="top", color="#D55E00",
                        fontsize="small", bbox=dict(fc="white", ec="none", alpha=0.8, pad=1))
    dashed = "; dashed: mean bit speed without impact" if omega0 is not None else ""
    fig.suptitle(f"{figure_title(ds)}\nCPD switched on at t_on = {t_on:g} s (red; "
                 f"ramp {ramp:g} s, shaded){dashed}", fontsize="medium")
    fit_labels(fig)
    return fig
