"""Stability maps of steady drilling: the leading characteristic root over a grid of two
parameters (``cpd_sweep.stability_roots`` at every point, in this process), and its figure
(colour = growth rate, the zero contour drawn, frequency contours optional), as in the
axial-torsional stability maps of Richard, Germay and Detournay.

``matplotlib`` is imported only by :func:`plot_stability_map` (Agg backend).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import xarray as xr

from cpd_sweep.config import merged_params
from cpd_sweep.model.params import FIELDS
from cpd_sweep.model.root_dataset import stability_roots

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


def _label(da) -> str:
    return f"{da.attrs.get('long_name', da.name)} [{da.attrs.get('units', '')}]"


def plot_stability_map(ds: xr.Dataset, path: str | Path, frequency_contours: bool = False,
                       title: str | None = None) -> Path:
    """Draw ``ds`` (from :func:`stability_map`) to ``path`` (PNG, PDF, ...): growth rate in a
    diverging colour scale centred on 0 (blue stable, red unstable, each side on its own
    scale), the stability boundary (growth rate 0) as a black line, optionally the leading
    root's frequency contours [Hz] (crowded where the leading root changes mode)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import TwoSlopeNorm
    growth = ds["growth_rate"]
    yk, xk = growth.dims
    xv, yv, g = ds[xk].values, ds[yk].values, growth.values
    # each side of 0 on its own scale: stable decay rates are often 100x smaller than growth
    span = float(np.nanmax(np.abs(g))) or 1.0
    low = min(float(np.nanmin(g)), -1e-3 * span)
    high = max(float(np.nanmax(g)), 1e-3 * span)
    fig, ax = plt.subplots(figsize=(6.4, 4.8), constrained_layout=True)
    mesh = ax.pcolormesh(xv, yv, g, cmap="RdBu_r", shading="auto",
                         norm=TwoSlopeNorm(0.0, low, high))
    fig.colorbar(mesh, ax=ax, label="growth rate of the leading root [1/s]")
    if g.min() < 0.0 < g.max() and min(g.shape) > 1:
        ax.contour(xv, yv, g, levels=[0.0], colors="k", linewidths=2.0)
    if frequency_contours and min(g.shape) > 1:
        lines = ax.contour(xv, yv, ds["frequency"].values, colors="0.3", linewidths=0.7,
                           linestyles="--", levels=6)
        ax.clabel(lines, fmt="%.3g Hz", fontsize=7)
    ax.set_xlabel(_label(ds[xk]))
    ax.set_ylabel(_label(ds[yk]))
    ax.set_title(title or f"steady drilling {ds.attrs.get('preset', '')}: black line = "
                          "stability boundary", fontsize=10)
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
