"""Initial-state ensembles: which share of the starts of a sweep ends in each regime.

A sweep with an axis over initial states (``initial_state`` itself, or a label axis such as
``start`` that zips ``initial_state`` with ``initial_bit_rotary_speed_perturbation``; see
``docs/sweeps.md``) runs every start at every other coordinate. :func:`ensemble` reduces that
axis: per remaining coordinates, the fraction of starts that end in each regime
(``model.regime``), how many starts have a known regime, and whether they all agree (where they
do not, steady drilling and stick-slip coexist and the start decides). Starts whose regime is
unknown (failed or pending points) are left out of the fractions.
"""
from __future__ import annotations

import numpy as np
import xarray as xr

from cpd_sweep.model.regime import REGIMES, UNKNOWN, classify, regime_code


def start_dim(ds: xr.Dataset) -> str:
    """The dimension of ``ds`` that runs over initial states: ``initial_state``, or the one
    axis along which an ``initial_state`` coordinate is zipped."""
    if "initial_state" in ds.dims:
        return "initial_state"
    coord = ds.coords.get("initial_state")
    if coord is not None and coord.ndim == 1:
        return coord.dims[0]
    raise ValueError("no axis over initial states: sweep initial_state, or zip it into a "
                     "label axis (e.g. [axes.start] labels, initial_state, "
                     f"initial_bit_rotary_speed_perturbation); dimensions: {', '.join(ds.dims)}")


def regimes(ds: xr.Dataset) -> xr.DataArray:
    """The ``regime`` variable of ``ds``, or, for a file written before it existed, the
    regime classified from its ``stick_fraction``, ``S1_slow``, ``S2`` and
    ``bounce_fraction``."""
    if "regime" in ds:
        return ds["regime"]
    needed = ("stick_fraction", "S1_slow", "S2", "bounce_fraction")
    missing = [k for k in needed if k not in ds]
    if missing:
        raise ValueError(f"no regime variable and no {', '.join(missing)} to classify from; "
                         "keep them in [output] summary")
    ref = ds["stick_fraction"]
    flags = classify({k: ds[k].values for k in needed})
    return xr.DataArray(flags["regime"], coords=ref.coords, dims=ref.dims, name="regime")


def ensemble(ds: xr.Dataset, dim: str | None = None) -> xr.Dataset:
    """Reduce the initial-state axis ``dim`` (default :func:`start_dim`) of a sweep result.

    Returns
    -------
    xarray.Dataset over the remaining coordinates with
        ``stick_slip_fraction`` (and ``<regime>_fraction`` for every regime): the share of
        the starts of known regime that end in it, NaN if none is known; ``n_starts`` (known
        regimes, of ``ds.sizes[dim]``); ``starts_agree``: True where every known start ends in
        the same regime.
    """
    dim = start_dim(ds) if dim is None else dim
    if dim not in ds.dims:
        raise ValueError(f"dim = {dim!r}: not a dimension of the sweep; dimensions: "
                         f"{', '.join(ds.dims)}")
    reg = regimes(ds)
    known = reg != UNKNOWN
    n = known.sum(dim)
    out = xr.Dataset()
    for name in REGIMES:
        share = (reg == regime_code(name)).sum(dim) / n
        out[f"{name}_fraction"] = share.where(n > 0).assign_attrs(
            units="1", long_name=f"share of the starts (along {dim}) of known regime that end "
                                 f"in {name}")
    first = reg.where(known).max(dim)
    agree = ((reg == first) | ~known).all(dim) & (n > 0)
    out["n_starts"] = n.astype(np.int32).assign_attrs(
        units="1", long_name=f"starts of known regime, of {ds.sizes[dim]} along {dim}")
    out["starts_agree"] = agree.assign_attrs(
        long_name="every start of known regime ends in the same regime")
    out.attrs["start_dim"] = dim
    out.attrs["starts"] = ", ".join(str(v) for v in ds[dim].values)
    return out


def stick_slip_fraction(ds: xr.Dataset, dim: str | None = None) -> xr.DataArray:
    """Per remaining coordinates, the share of the starts along ``dim`` that end in
    stick-slip (see :func:`ensemble`)."""
    return ensemble(ds, dim)["stick_slip_fraction"]
