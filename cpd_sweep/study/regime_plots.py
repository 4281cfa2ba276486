"""Figures of the switch-on studies (issue 11, item 6; docs/validation.md, "Does CPD remove a
developed stick-slip?"): the regime map over Fa x Ft (categorical colours, hatched where the
starts disagree, each cell with the fraction of starts that stick or its S1 and cure time),
the cost of a cure (Sa and the bit bounce share per cell), and the switch-on transient (bit
speed before and after t_on, t_on and the ramp marked).

``python -m cpd_sweep plot results/cure_map.nc`` and ``... regime_map.nc`` come here through
:func:`plot_any`, which sends every other file on to :func:`cpd_sweep.study.plots.plot_file`.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import xarray as xr

from cpd_sweep.io import open_results
from cpd_sweep.study import plots
from cpd_sweep.study.figure_style import (BAND_NOTE, figure_title, fit_labels, letter_panels,
                                          output_path, pyplot, save)
from cpd_sweep.study.regime import (NO_STICK, STICK_SLIP, UNKNOWN, classify, cure_times,
                                    majority, start_dim, sticks, switch_on_time, window_text)
from cpd_sweep.study.switch_on_plot import plot_switch_on

FA, FT = "axial_impact_amplitude", "torsional_impact_amplitude"
# Categorical colours (colour-blind safe, Okabe-Ito); regimes not listed take the next free
# colour of FALLBACK, so a richer `regime` summary still gets one colour per class.
REGIME_COLOURS = {NO_STICK: "#009E73", "steady": "#009E73", "torsional oscillation": "#F0E442",
                  STICK_SLIP: "#D55E00", UNKNOWN: "#BBBBBB"}
FALLBACK = ("#56B4E9", "#CC79A7", "#E69F00", "#0072B2", "#000000")
HATCH = "///"
UNKNOWN_LABEL = "unknown (failed or non-finite point)"


def _colours(names) -> dict:
    colours, spare = dict(REGIME_COLOURS), iter(FALLBACK)
    for n in names:
        if n not in colours:
            colours[n] = next(spare, "#888888")
    return colours


def _grid_axes(ax, ds: xr.Dataset):
    """Ticks of a Fa x Ft cell grid in kN and kN m; returns the two value arrays."""
    fa, ft = ds[FA].values, ds[FT].values
    ax.set_xticks(range(fa.size), [f"{v / 1e3:g}" for v in fa])
    ax.set_yticks(range(ft.size), [f"{v / 1e3:g}" for v in ft])
    ax.set_xlim(-0.5, fa.size - 0.5)
    ax.set_ylim(-0.5, ft.size - 0.5)
    ax.set_xlabel("axial impact amplitude Fa [kN]")
    ax.set_ylabel("torsional impact amplitude Ft [kN m]")
    return fa, ft


def _cell(ax, i, j, colour, text="", stripes=None):
    """One map cell in ``colour``; ``stripes``: the colour of hatching over it (the regime of
    the starts that disagree), with the text on a pale box to stay legible."""
    from matplotlib.patches import Rectangle
    ax.add_patch(Rectangle((i - 0.5, j - 0.5), 1, 1, facecolor=colour, edgecolor="white",
                           lw=1.5))
    if stripes is not None:
        ax.add_patch(Rectangle((i - 0.5, j - 0.5), 1, 1, facecolor="none", edgecolor=stripes,
                               hatch=HATCH, lw=0))
    ax.text(i, j, text, ha="center", va="center", fontsize=8,
            bbox=dict(boxstyle="round,pad=0.2", fc="white", ec="none", alpha=0.85)
            if stripes is not None else None)


def _other(row, best: str) -> str:
    """The most frequent known class of ``row`` other than ``best``."""
    others = [s for s in row if s not in (best, UNKNOWN)]
    return max(dict.fromkeys(others), key=others.count)


def _traced(ds: xr.Dataset, t_on: float | None) -> bool:
    """True if ``ds`` has a bit speed trace that runs past ``t_on``."""
    if t_on is None or "bit_rotary_speed" not in ds:
        return False
    t = ds["time"].values
    return bool(t[0] <= t_on < t[-1])


def _cell_values(da: xr.DataArray) -> xr.DataArray:
    return da.transpose(FA, FT)


def plot_regime_map(ds: xr.Dataset, starts: str | None = None):
    """The regime per (Fa, Ft) cell. With a dimension over starts (``starts``, default
    :func:`start_dim`): the colour of the most frequent regime, hatched where the starts
    disagree, and the fraction of starts that stick written in the cell. Without one (a
    single start, e.g. the cure map): the regime's colour with S1, and, for a switch-on run
    with the bit speed trace, how long after t_on the last stick came. Returns the figure."""
    plt = pyplot()
    from matplotlib.patches import Patch
    starts = starts or start_dim(ds)
    names = classify(ds)
    t_on = switch_on_time(ds)
    fig, ax = plt.subplots(figsize=(1.3 * ds.sizes[FA] + 2.2, 0.9 * ds.sizes[FT] + 2.2),
                           layout="constrained")
    fa, ft = _grid_axes(ax, ds)
    if starts is not None:
        best, agree = majority(names, starts)
        n_stick = sticks(names).sum(starts)
        n_known = (names != UNKNOWN).sum(starts)
        best, agree = _cell_values(best), _cell_values(agree)
        n_stick, n_known = _cell_values(n_stick), _cell_values(n_known)
        per_start = names.transpose(FA, FT, starts).values
        stuck_starts = sticks(names).transpose(FA, FT, starts).values == 1.0
        labels = np.asarray([str(v) for v in ds[starts].values])
    else:
        best, agree = _cell_values(names), None
        s1 = _cell_values(ds["S1"])
        stuck = _cell_values(ds["stick_fraction"]) if "stick_fraction" in ds else None
        band = _cell_values(ds["torsional_band"]) if "torsional_band" in ds else None
        cure = (_cell_values(cure_times(ds["bit_rotary_speed"], t_on))
                if _traced(ds, t_on) else None)
    shown = set(np.unique(names.values)) if starts is not None else set(np.unique(best.values))
    colours = _colours(sorted(shown))
    for i in range(fa.size):
        for j in range(ft.size):
            cls = str(best.values[i, j])
            if starts is not None:
                mixed = not bool(agree.values[i, j])
                text = f"{int(n_stick.values[i, j])}/{int(n_known.values[i, j])} starts stick"
                which = labels[stuck_starts[i, j]]
                if 0 < which.size <= 3 and mixed:
                    text += ":\n" + "\n".join(which)
                stripes = colours[_other(per_start[i, j], cls)] if mixed else None
                _cell(ax, i, j, colours[cls], text, stripes)
                continue
            if cls == UNKNOWN:
                _cell(ax, i, j, colours[cls], "failed or\nnon-finite")
                continue
            text = f"S1 {float(s1.values[i, j]):.2f}"
            if band is not None:  # a no-stick cell can still oscillate severely
                text += f" ({band.values[i, j]})"
            if stuck is not None:
                text += f"\nstuck {100 * float(stuck.values[i, j]):.0f} %"
            if cure is not None:
                c = float(cure.values[i, j])
                text += ("\nstill sticks" if np.isinf(c) else
                         "\nno stick\nafter t_on" if c == 0 else
                         f"\nlast stick\nt_on+{c:.0f} s" if np.isfinite(c) else "")
            _cell(ax, i, j, colours[cls], text)
    handles = [Patch(facecolor=colours[c], label=UNKNOWN_LABEL if c == UNKNOWN else c)
               for c in colours if c in shown]
    if starts is not None:
        n = ds.sizes[starts]
        handles.append(Patch(facecolor="white", edgecolor="black", hatch=HATCH,
                             label="starts disagree (stripes: the other regime)"))
        what = f"most frequent regime of {n} starts ({', '.join(map(str, ds[starts].values))})"
    else:
        what = "regime in the window" + (f", CPD on at t_on = {t_on:g} s" if t_on else "")
    fig.legend(handles=handles, loc="outside lower center", ncols=min(len(handles), 3),
               fontsize="small", frameon=False)
    note = f"\n({BAND_NOTE})" if starts is None and band is not None else ""
    ax.set_title(f"{figure_title(ds)}\n{what}; {window_text(ds)}{note}".strip(),
                 fontsize="small", wrap=True)
    fit_labels(fig)
    return fig


def plot_cost(ds: xr.Dataset):
    """What a cure costs and what it buys: Sa [g], the bit's off-bottom (bounce) and stuck
    shares [%] per (Fa, Ft) cell, each cell shaded by its value and labelled with it (one
    panel each, those the file has). Returns the figure."""
    plt = pyplot()
    panels = [(n, f, t) for n, f, t in (("Sa", 1.0, "Sa, RMS bit axial acceleration [g]"),
                                        ("bounce_fraction", 100.0, "bit off bottom [% of time]"),
                                        ("stick_fraction", 100.0, "bit stuck [% of time]"))
              if n in ds]
    fig, axes = plt.subplots(1, len(panels), figsize=(4.2 * len(panels), 0.9 * ds.sizes[FT] + 2.4),
                             layout="constrained", squeeze=False)
    for ax, (name, factor, title) in zip(axes[0], panels):
        values = _cell_values(ds[name]).values * factor
        _grid_axes(ax, ds)
        top = np.nanmax(values) if np.isfinite(values).any() else 1.0
        ax.imshow(values.T, origin="lower", cmap="Greys", vmin=0, vmax=max(top, 1e-12) * 1.6,
                  aspect="auto")
        for i in range(values.shape[0]):
            for j in range(values.shape[1]):
                v = values[i, j]
                ax.text(i, j, f"{v:.2g}" if np.isfinite(v) else "failed", ha="center",
                        va="center", fontsize=8, color="black" if np.isfinite(v) else "#CC0000")
        ax.set_title(title, fontsize="medium")
    letter_panels(axes[0])
    fig.suptitle(f"{figure_title(ds)}\nwhat it costs, {window_text(ds)}", fontsize="medium")
    fit_labels(fig)
    return fig


def is_regime_file(ds: xr.Dataset) -> bool:
    """True for a Fa x Ft result with a start dimension or a switch-on time: the figures here."""
    if FA not in ds.dims or FT not in ds.dims or "S1" not in ds:
        return False
    return start_dim(ds) is not None or switch_on_time(ds) is not None


def plot_any(path: str | Path, out: str | Path | None = None, window="analysis") -> list[Path]:
    """Plot a result file. A stability sweep (``analysis = "stability"`` attribute) gives the
    stability map (:func:`cpd_sweep.study.stability_map.plot_stability_map`). A regime or
    switch-on result (:func:`is_regime_file`) gives the
    regime map at ``out`` (as :func:`cpd_sweep.study.plots.plot_file` names it) and, for a
    single start (a cure map), beside it ``<stem>_cost.png`` and, with traces,
    ``<stem>_switch_on.png``; any other file goes to
    ``plots.plot_file``. Returns the paths written."""
    path = Path(path)
    with open_results(path, lazy=True) as ds:
        if ds.attrs.get("analysis") == "stability":  # a stability sweep: the stability map
            from cpd_sweep.study.stability_map import plot_stability_map
            if ds["growth_rate"].ndim != 2:
                raise ValueError(f"a stability map needs two axes, not {ds.growth_rate.ndim}")
            return [plot_stability_map(ds.load(), output_path(path, out))]
        if "direction" in ds.dims and "continuation" in ds.attrs:  # up and down: hysteresis
            from cpd_sweep.study.hysteresis import plot_hysteresis
            return [save(plot_hysteresis(ds.load()), output_path(path, out))]
        if not is_regime_file(ds):
            return [plots.plot_file(path, out, window)]
        ds = ds.load()
    target = output_path(path, out)
    written = [save(plot_regime_map(ds), target)]
    if start_dim(ds) is not None:
        return written
    written.append(save(plot_cost(ds), target.with_name(target.stem + "_cost.png")))
    if _traced(ds, switch_on_time(ds)):
        written.append(save(plot_switch_on(ds),
                             target.with_name(target.stem + "_switch_on.png")))
    return written
