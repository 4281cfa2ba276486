"""Stability maps of steady drilling: the leading characteristic root over a grid of two
parameters (``cpd_sweep.stability_roots`` at every point, in this process), and its figure
(colour = growth rate, the zero contour drawn, frequency contours optional), as in the
axial-torsional stability maps of Richard, Germay and Detournay.

``matplotlib`` is imported only by :func:`plot_stability_map` (Agg backend, through
:func:`cpd_sweep.study.figure_style.pyplot`).
"""
from __future__ import annotations

import tomllib
from pathlib import Path

import numpy as np
import xarray as xr

from cpd_sweep.config import merged_params
from cpd_sweep.model.params import FIELDS
from cpd_sweep.model.root_dataset import stability_roots
from cpd_sweep.study.figure_style import (FAILED_LABEL, FAILED_STYLE, display_units, label,
                                          pyplot, save)

UNITS = {"rotary_speed_rpm": "rpm"}


def stability_map(x: tuple[str, list], y: tuple[str, list], preset: str | None = None,
                  overrides: dict | None = None) -> xr.Dataset:
    """Leading root over the grid ``x = (key, values)`` by ``y = (key, values)`` (parameter
    keys as in a case file's ``[params]``, ``rotary_speed_rpm`` too), on ``preset`` with
    ``overrides``. Returns ``growth_rate`` [1/s], ``frequency`` [Hz] of the rightmost root and
    ``unstable_roots`` over dims ``(y key, x key)``."""
    (xk, xv), (yk, yv) = x, y
    xv, yv = np.asarray(xv, dtype=float), np.asarray(yv, dtype=float)
    growth = np.empty((yv.size, xv.size))
    freq = np.empty_like(growth)
    unstable = np.empty(growth.shape, dtype=np.int64)
    for i, yval in enumerate(yv):
        for j, xval in enumerate(xv):
            values = dict(overrides or {})
            values.update({xk: float(xval), yk: float(yval)})
            ds = stability_roots(merged_params(preset, values), count=1)
            growth[i, j] = float(ds.growth_rate[0])
            freq[i, j] = float(ds.frequency[0])
            unstable[i, j] = int(ds.unstable_roots)
    dims = (yk, xk)
    coords = {k: (k, v, {"units": UNITS.get(k) or FIELDS[k].units,
                         "long_name": FIELDS[k].long_name if k in FIELDS else k})
              for k, v in ((xk, xv), (yk, yv))}
    return xr.Dataset({
        "growth_rate": (dims, growth, {"units": "s-1", "long_name": "growth rate of the "
                                                                      "leading root"}),
        "frequency": (dims, freq, {"units": "Hz", "long_name": "frequency of the leading "
                                                                "root"}),
        "unstable_roots": (dims, unstable, {"units": "1", "long_name": "roots in Re s > 0"}),
    }, coords=coords, attrs={"preset": preset or "", "title": "stability map of steady "
                                                               "drilling"})


def operating_point(ds: xr.Dataset) -> dict:
    """The values of the map's two axis keys at the sweep's base point (its preset and
    ``[params]``, from the ``preset`` and ``sweep_toml`` attributes), in the axes' units; {}
    if the file does not say (a map from :func:`stability_map`, whose overrides are not
    stored)."""
    if "sweep_toml" not in ds.attrs:
        return {}
    try:
        values = tomllib.loads(ds.attrs.get("sweep_toml", "")).get("params", {})
        params = merged_params(ds.attrs.get("preset") or None, values)
    except (ValueError, tomllib.TOMLDecodeError):
        return {}
    out = {}
    for key in ds["growth_rate"].dims:
        if key == "rotary_speed_rpm":
            out[key] = params.rotary_speed * 30.0 / np.pi
        elif hasattr(params, key):
            out[key] = float(getattr(params, key))
    return out


def plot_stability_map(ds: xr.Dataset, path: str | Path, frequency_contours: bool = False,
                       title: str | None = None) -> Path:
    """Draw :func:`stability_figure` of ``ds`` to ``path`` (PNG, PDF, ...); returns it."""
    path = Path(path)
    save(stability_figure(ds, frequency_contours, title), path, dpi=110)
    return path


def stability_figure(ds: xr.Dataset, frequency_contours: bool = False,
                     title: str | None = None):
    """The map of ``ds`` (from :func:`stability_map` or a stability sweep): growth rate
    [1/s] on a diverging scale centred on 0 and symmetric (the same colour depth for the same
    rate either side; logarithmic beyond 1 % of the largest rate, so that small rates stay
    pale), a white dot on each stable point, the stability boundary (growth rate 0) as a
    black line, the operating point (:func:`operating_point`) as a star, failed or non-finite
    points as red crosses, optionally the leading root's frequency contours [Hz]. Returns the
    figure."""
    from matplotlib.colors import SymLogNorm
    from matplotlib.lines import Line2D
    plt = pyplot()
    growth = ds["growth_rate"]
    yk, xk = growth.dims
    (fx, ux), (fy, uy) = (display_units(ds[k].attrs.get("units", ""), ds[k].values)
                          for k in (xk, yk))
    xv, yv, g = ds[xk].values * fx, ds[yk].values * fy, growth.values
    finite = np.isfinite(g)
    span = float(np.max(np.abs(g[finite]))) if finite.any() else 1.0
    span = span or 1.0
    fig, ax = plt.subplots(figsize=(7.0, 5.0), layout="constrained")
    mesh = ax.pcolormesh(xv, yv, g, cmap="RdBu_r", shading="auto",
                         norm=SymLogNorm(span / 100.0, vmin=-span, vmax=span, base=10))
    fig.colorbar(mesh, ax=ax, label="growth rate of the leading root [1/s]")
    handles = []
    gx, gy = np.meshgrid(xv, yv)
    stable = finite & (np.where(finite, g, 0.0) < 0.0)
    if stable.any():  # the sign at a glance: small decay rates are pale by design
        look = dict(marker="o", ms=4, mfc="white", mec="black", mew=0.6, ls="none", zorder=4)
        ax.plot(gx[stable], gy[stable], **look)
        handles.append(Line2D([], [], label="stable point (growth rate < 0)", **look))
    if finite.any() and g[finite].min() < 0.0 < g[finite].max() and min(g.shape) > 1:
        ax.contour(xv, yv, g, levels=[0.0], colors="k", linewidths=2.0)
        handles.append(Line2D([], [], color="k", lw=2, label="stability boundary"))
    if frequency_contours and min(g.shape) > 1:
        lines = ax.contour(xv, yv, ds["frequency"].values, colors="0.3", linewidths=0.7,
                           linestyles="--", levels=6)
        ax.clabel(lines, fmt="%.3g Hz", fontsize=7)
    bad = ~finite
    if "status" in ds:
        bad |= ds["status"].transpose(yk, xk).values != 0
    if bad.any():
        ax.plot(gx[bad], gy[bad], **dict(FAILED_STYLE, label=FAILED_LABEL))
        handles.append(Line2D([], [], **dict(FAILED_STYLE, label=FAILED_LABEL)))
    point = operating_point(ds)
    if xk in point and yk in point:
        px, py = point[xk] * fx, point[yk] * fy
        inside = xv.min() <= px <= xv.max() and yv.min() <= py <= yv.max()
        text = (f"operating point ({ds.attrs.get('preset') or 'defaults'}): "
                f"{px:.4g} {ux}, {py:.4g} {uy}" + ("" if inside else ", outside the map"))
        if inside:
            ax.plot(px, py, marker="*", ms=16, color="gold", mec="black", ls="none")
        handles.append(Line2D([], [], marker="*", ms=12, color="gold", mec="black", ls="none",
                              label=text))
    ax.set_xlabel(label(ds[xk], xk, ux))
    ax.set_ylabel(label(ds[yk], yk, uy))
    if handles:
        fig.legend(handles=handles, loc="outside lower center", ncols=2, fontsize="small",
                   frameon=False)
    ax.set_title(title or f"leading root of steady drilling, preset "
                          f"{ds.attrs.get('preset') or 'defaults'}", fontsize=10)
    return fig
