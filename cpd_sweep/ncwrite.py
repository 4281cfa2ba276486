"""A direct netCDF4-python writer for the plain Datasets a sweep writes: the same file as
``ds.to_netcdf(path, engine="netcdf4", format="NETCDF4", encoding=encoding)``, without
xarray's per-variable data store machinery.

xarray's write of a sweep's results (about 100 variables, most of them 0-d fixed parameters)
spends more time in its own Python layers (CF coders, a file manager acquired for every
operation, a lazily indexed array wrapper per variable) than in libnetcdf; benchmarks/README.md,
"Short sweeps, round 2". This module writes the kinds of variables a results Dataset holds
(numbers, strings) exactly as xarray would encode them (dimension order, dtypes, ``_FillValue``,
the ``coordinates`` attributes, compression and chunking left to the same library defaults)
and says ``False`` for anything else, which the caller then writes through xarray
(:func:`cpd_sweep.io.to_netcdf4`). Same file: tested variable by variable and header by header
against xarray's (tests/test_netcdf_write.py).
"""
from __future__ import annotations

from numbers import Number
from pathlib import Path

import numpy as np

# the encoding keys this writer understands (any other: xarray writes the file)
_ENCODING_KEYS = {"zlib", "complevel", "dtype", "_FillValue"}
_ATTR_TYPES = (str, Number, np.ndarray, np.number, list, tuple, bytes)
# keys of a variable's own encoding by which xarray changes the attributes it writes
# ("coordinates" and ``xarray.conventions.CF_RELATED_DATA``): then xarray writes the file
try:
    from xarray.conventions import CF_RELATED_DATA as _CF_RELATED
except ImportError:  # (a private name; its value in xarray 2026.9)
    _CF_RELATED = ("bounds", "grid_mapping", "climatology", "geometry", "node_coordinates",
                   "node_count", "part_node_count", "interior_ring", "cell_measures",
                   "formula_terms")
_CF_ENCODING_KEYS = {"coordinates", *_CF_RELATED}


def _kind(var) -> str | None:
    """``"num"`` (a signed integer or a 32/64-bit float), ``"str"`` (unicode or an object
    array of str only), or None (anything else: booleans, unsigned, non-native byte order,
    dates, complex, bytes, objects that are not all str)."""
    kind = var.dtype.kind
    if var.dtype.isnative and var.dtype.str[1:] in ("f4", "f8", "i1", "i2", "i4", "i8"):
        return "num"
    if kind == "U":
        return "str"
    if kind == "O" and all(isinstance(x, str) for x in np.asarray(var.values).ravel()):
        return "str"
    return None


def _plain_attrs(attrs: dict) -> bool:
    return all(isinstance(k, str) and k and isinstance(v, _ATTR_TYPES)
               and not isinstance(v, bool) and k not in ("_FillValue", "coordinates")
               for k, v in attrs.items())


def _is_list_of_strings(value) -> bool:
    """xarray's rule for a global attribute written as NC_STRING
    (``xarray.backends.netCDF4_._is_list_of_strings``): more than one string; a one-element
    list or tuple is NC_CHAR, like a str."""
    arr = np.asarray(value)
    return arr.dtype.kind in "US" and arr.size > 1


def _coordinates(ds) -> tuple:
    """The ``coordinates`` attribute of each variable and the global one, as xarray writes
    them (``conventions._encode_coordinates``): the non-dimension coordinates whose dimensions
    are all the variable's, sorted; the rest in the global attribute."""
    coords = [n for n in ds.coords if n not in ds.dims]
    per_var, written = {}, set()
    for name, var in ds.variables.items():
        if name in coords or name in var.dims:
            continue
        mine = sorted(c for c in coords if set(ds.variables[c].dims) <= set(var.dims))
        if mine:
            per_var[name] = " ".join(mine)
            written.update(mine)
    rest = sorted(set(coords) - written)
    return per_var, " ".join(rest)


def writable(ds, encoding: dict) -> bool:
    """True if :func:`write` makes the same file as xarray for ``ds`` and ``encoding``."""
    if ds.chunks or ds.encoding.get("unlimited_dims") or not _plain_attrs(ds.attrs):
        return False
    if "coordinates" in ds.attrs or any(" " in str(n) or "/" in str(n) for n in ds.variables):
        return False
    for name, var in ds.variables.items():
        enc, kind = encoding.get(name, {}), _kind(var)
        if _CF_ENCODING_KEYS & set(var.encoding):
            return False
        if not set(enc) <= _ENCODING_KEYS or not _plain_attrs(var.attrs) or kind is None:
            return False
        if kind == "str" and set(enc) - {"_FillValue"}:
            return False  # (compression of strings: HDF5 cannot; xarray's handling differs)
        if "dtype" in enc and not (np.dtype(enc["dtype"]).kind == "f" == var.dtype.kind):
            return False
        if enc.get("_FillValue", None) is not None:
            return False
    return True


def write(ds, path: str | Path, encoding: dict) -> None:
    """Write ``ds`` to a new NETCDF4 file at ``path`` as xarray does (see the module's
    docstring); only for a Dataset :func:`writable` accepts. Every variable is defined before
    any data is written (one pass through libnetcdf's define mode)."""
    import netCDF4

    per_var, global_coords = _coordinates(ds)
    coords = set(ds.coords)
    with netCDF4.Dataset(str(path), mode="w", clobber=True, diskless=False, persist=False,
                         format="NETCDF4") as nc:
        attrs = dict(ds.attrs)
        if global_coords:
            attrs["coordinates"] = global_coords
        for key, value in attrs.items():
            if _is_list_of_strings(value):
                nc.setncattr_string(key, value)
            else:
                nc.setncattr(key, value)
        sizes = {}
        for var in ds.variables.values():
            sizes.update(zip(var.dims, var.shape))
        for dim, length in sizes.items():
            nc.createDimension(dim, length)
        pending = []
        for name, var in ds.variables.items():
            enc = encoding.get(name, {})
            data = var.values
            if _kind(var) == "str":
                datatype, fill = str, None
                data = data.astype(object) if data.dtype.kind == "U" else data
            else:
                dtype = np.dtype(enc.get("dtype", data.dtype))
                data = data.astype(dtype, copy=False)
                # xarray's CF mask coder: NaN as the fill value of a float, unless None is
                # asked for ("_FillValue": None in the encoding)
                fill = (dtype.type(np.nan) if dtype.kind == "f" and
                        not ("_FillValue" in enc and enc["_FillValue"] is None) else None)
                datatype = dtype
            nc_var = nc.createVariable(
                varname=name, datatype=datatype, dimensions=var.dims,
                zlib=enc.get("zlib", False), complevel=enc.get("complevel", 4), shuffle=True,
                fletcher32=False, contiguous=False, chunksizes=None, endian="native",
                least_significant_digit=None, fill_value=fill)
            var_attrs = dict(var.attrs)
            if name not in coords and name in per_var:
                var_attrs["coordinates"] = per_var[name]
            nc_var.setncatts(var_attrs)
            pending.append((nc_var, data))
        for nc_var, data in pending:
            nc_var.set_auto_maskandscale(False)
            nc_var.set_auto_chartostring(False)
            nc_var[...] = data
