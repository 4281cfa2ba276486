"""NetCDF output: compression, float32 traces where asked, and atomic replacement.

A result file is written to a temporary name in the target folder, flushed, and moved over the
target with ``os.replace`` (atomic on POSIX), and the folder is synced so the rename survives a
crash: a run that fails or is killed never leaves a partial file over an existing one.
"""
from __future__ import annotations

import os
import tempfile
from pathlib import Path

import xarray as xr


def encoding_for(ds: xr.Dataset, float32: bool = False) -> dict:
    """zlib compression for every variable; float32 for time-dependent floats if asked."""
    enc = {}
    for name, var in ds.variables.items():
        e = {"zlib": True, "complevel": 4} if var.ndim > 0 else {}
        if float32 and "time" in var.dims and name != "time" and var.dtype.kind == "f":
            e["dtype"] = "float32"
        if var.dtype.kind in "iu":
            e["_FillValue"] = None  # or xarray reads flags back as float
        enc[name] = e
    return enc


def fsync_dir(path: Path) -> None:
    """Make a rename in ``path`` durable (POSIX); a no-op where directories cannot be opened."""
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_netcdf(ds: xr.Dataset, path: str | Path, *, float32: bool = False) -> Path:
    """Write ``ds`` to ``path`` atomically (temporary file, fsync, ``os.replace``, fsync dir)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=path.name + ".", suffix=".tmp", dir=path.parent)
    os.close(fd)
    try:
        ds.to_netcdf(tmp, engine="netcdf4", format="NETCDF4",
                     encoding=encoding_for(ds, float32))
        with open(tmp, "rb+") as fh:
            os.fsync(fh.fileno())
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; a result file is a plain file
        os.replace(tmp, path)
        fsync_dir(path.parent)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path

