"""Results output: NetCDF (default) or a zarr store, chosen by the path's suffix.

A result file is written to a temporary name in the target folder, flushed, and moved over the
target with ``os.replace`` (atomic on POSIX), and the folder is synced so the rename survives a
crash: a run that fails or is killed never leaves a partial file over an existing one. A zarr
store (a folder) is written the same way, to a temporary folder swapped in by renames
(:func:`write_zarr`). A full disk is reported as :class:`OutputError` naming the file.
"""
from __future__ import annotations

import errno
import os
import re
import shutil
import tempfile
from pathlib import Path

import xarray as xr

from cpd_sweep.calendar_time import from_calendar, to_calendar

# Free space [bytes] under which a failed NetCDF write counts as "disk full": HDF5 reports
# ENOSPC only as "NetCDF: HDF error", so the folder's free space tells.
NEARLY_FULL_BYTES = 1 << 20
# the results formats, by the output path's suffix (a path without a suffix: NetCDF)
RESULT_SUFFIXES = {".nc": "netcdf", ".zarr": "zarr"}


class OutputError(OSError):
    """The output cannot be written now (another run writes it, the disk is full, it is the
    input file); the message names the file. An OSError, so callers that catch I/O errors
    also catch it."""

    def __str__(self) -> str:
        return str(self.args[0]) if self.args else ""


def no_space(path: str | Path) -> OutputError:
    exc = OutputError(f"no space left on device while writing {path}")
    exc.errno = errno.ENOSPC
    return exc


def is_no_space(exc: BaseException, folder: str | Path) -> bool:
    """True if ``exc``, raised while writing in ``folder``, comes from a full disk or quota."""
    if isinstance(exc, OSError) and exc.errno in (errno.ENOSPC, errno.EDQUOT):
        return True
    if not isinstance(exc, (OSError, RuntimeError)):  # netCDF4 raises RuntimeError
        return False
    try:
        st = os.statvfs(folder)
    except OSError:
        return False
    return st.f_bavail * st.f_frsize < NEARLY_FULL_BYTES


def refuse_input_as_output(out: str | Path, source: str | Path | None) -> None:
    """Refuse an output path that is the input file (same inode: also a symlink or a hard
    link to it), before anything runs: the run would replace the TOML with NetCDF."""
    if not source:
        return
    try:
        same = os.path.samefile(out, source)
    except OSError:  # the output does not exist yet (or the input is gone): not the same
        return
    if same:
        raise OutputError(f"-o {out}: is the input file {source}; choose another output path "
                          "(e.g. results/<name>.nc)")


def results_format(path: str | Path, key: str = "-o") -> str:
    """``"netcdf"`` or ``"zarr"`` for a results path, by its suffix (none: NetCDF); any other
    suffix is a ValueError naming ``key`` and the allowed suffixes."""
    kind = _by_suffix(path)
    if kind is None:
        raise ValueError(f"{key} = {str(path)!r}: unknown results format "
                         f"{Path(path).suffix.lower()!r}; allowed suffixes: "
                         f"{', '.join(RESULT_SUFFIXES)} (NetCDF, zarr store)")
    return kind


def _by_suffix(path: str | Path) -> str | None:
    """The one rule of both :func:`results_format` and :func:`open_results`: the format of
    ``path``'s suffix in :data:`RESULT_SUFFIXES` (no suffix: NetCDF; None if unknown)."""
    suffix = Path(path).suffix.lower()
    return RESULT_SUFFIXES.get(suffix) if suffix else "netcdf"


def open_results(path: str | Path, *, lazy: bool = False) -> xr.Dataset:
    """A results file (NetCDF) or zarr store (a ``.zarr`` suffix, or a folder), loaded into
    memory; ``lazy``: opened only, its arrays read when used (close it, e.g. ``with
    open_results(path, lazy=True) as ds``). ``time`` in seconds since the start of the run
    also where the file stores it in calendar form (:mod:`cpd_sweep.calendar_time`); strings
    as fixed-width ``str`` arrays from either. A store still being written shows the points
    done so far (``status = pending`` elsewhere)."""
    path = Path(path)
    opener = xr.open_dataset if lazy else xr.load_dataset
    # by the suffix as for writing; a file of another suffix is read as NetCDF, a folder as zarr
    if _by_suffix(path) != "zarr" and not path.is_dir():
        return from_calendar(opener(path, decode_times=False))
    ds = opener(path, engine="zarr", decode_times=False)
    # zarr gives strings back as numpy's StringDType: as fixed-width str, as NetCDF does
    text = {n: v.astype(object).astype(str) for n, v in ds.variables.items()
            if v.dtype.kind == "T"}
    return from_calendar(ds.assign_coords({n: v for n, v in text.items() if n in ds.coords})
                         .assign({n: v for n, v in text.items() if n not in ds.coords}))


def clear_temporaries(out: str | Path) -> None:
    """Remove the temporary files (and zarr folders) a killed writer of ``out`` left
    (``<out>.XXXXXXXX.tmp``, see :func:`write_netcdf`, :func:`write_zarr`); call only while
    holding the output's lock."""
    out = Path(out)
    pattern = re.compile(re.escape(out.name) + r"\.[a-z0-9_]{8}\.tmp")
    if out.parent.is_dir():
        for stale in out.parent.iterdir():
            if pattern.fullmatch(stale.name):
                if stale.is_dir() and not stale.is_symlink():
                    shutil.rmtree(stale, ignore_errors=True)
                else:
                    stale.unlink(missing_ok=True)


def encoding_for(ds: xr.Dataset, float32: bool = False) -> dict:
    """zlib compression for every numeric array; float32 for time-dependent floats if asked.
    Strings stay uncompressed: HDF5 cannot filter variable-length strings, and netCDF4 < 1.7
    refuses the request ("Filter error") where newer versions drop it silently."""
    enc = {}
    for name, var in ds.variables.items():
        e = {"zlib": True, "complevel": 4} if var.ndim > 0 and var.dtype.kind in "fiub" else {}
        if float32 and "time" in var.dims and name != "time" and var.dtype.kind == "f":
            e["dtype"] = "float32"
        if var.dtype.kind in "iu" or name in ds.coords:
            # integers: or xarray reads flags back as float; coordinates: CF forbids a
            # _FillValue on a coordinate variable (they hold no missing values)
            e["_FillValue"] = None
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


def to_netcdf4(ds: xr.Dataset, path: str | Path, encoding: dict) -> None:
    """``ds.to_netcdf(path, engine="netcdf4", format="NETCDF4", encoding=encoding)``, the same
    file, with every variable defined before any data is written. xarray writes each variable
    as it defines it, so libnetcdf leaves and re-enters define mode (rewriting the file's
    metadata) once per variable: about half of the write of a sweep's ~100 variables (most
    of them 0-d fixed parameters; benchmarks/README.md, "Short sweeps"). Falls back to the
    plain call for dask-backed data or an xarray without these internals. A Dataset of
    plain numbers and strings (every results file) goes through :mod:`cpd_sweep.ncwrite`
    instead: the same file, written directly with netCDF4-python (1.9x less CPU for a sweep's
    ~100 variables; benchmarks/README.md, "Short sweeps, round 2")."""
    from cpd_sweep import ncwrite
    if ncwrite.writable(ds, encoding):
        return ncwrite.write(ds, path, encoding)
    return xarray_define_first(ds, path, encoding)


def xarray_define_first(ds: xr.Dataset, path: str | Path, encoding: dict) -> None:
    """:func:`to_netcdf4` through xarray's data store (every variable defined first)."""
    def plain():
        ds.to_netcdf(path, engine="netcdf4", format="NETCDF4", encoding=encoding)

    try:
        from xarray.backends import NetCDF4DataStore
        from xarray.backends.common import ArrayWriter
        try:  # xarray >= 2025.x
            from xarray.backends import writers as api
        except ImportError:  # before: the same functions in backends.api
            from xarray.backends import api
    except ImportError:
        return plain()
    if ds.chunks:
        return plain()

    class DefineFirst(ArrayWriter):
        """Keeps the writes (numpy data only) until :meth:`sync`."""

        def add(self, source, target, region=None):
            self.sources.append(source)
            self.targets.append(target)
            self.regions.append(region)

        def sync(self, compute=True, chunkmanager_store_kwargs=None):
            for source, target, region in zip(self.sources, self.targets, self.regions):
                target[region if region else ...] = source

    try:
        api._validate_dataset_names(ds)
        api._validate_attrs(ds, "netcdf4", False)
        store = NetCDF4DataStore.open(str(path), mode="w", format="NETCDF4")
        try:
            writer = DefineFirst()
            api.dump_to_store(ds, store, writer, encoding=encoding)
            writer.sync()
        finally:
            store.close()
    except (TypeError, AttributeError):  # xarray's internals moved or changed their signatures
        plain()


def write_netcdf(ds: xr.Dataset, path: str | Path, *, float32: bool = False) -> Path:
    """Write ``ds`` to ``path`` atomically (temporary file, fsync, ``os.replace``, fsync dir)."""
    path = Path(path)
    ds = to_calendar(ds)  # the time axis in "s since <epoch>" if the output asks for it
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=path.name + ".", suffix=".tmp", dir=path.parent)
    os.close(fd)
    try:
        to_netcdf4(ds, tmp, encoding_for(ds, float32))
        with open(tmp, "rb+") as fh:
            os.fsync(fh.fileno())
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; a result file is a plain file
        os.replace(tmp, path)
        fsync_dir(path.parent)
    except BaseException as exc:
        full = is_no_space(exc, path.parent)  # before the unlink frees the space
        Path(tmp).unlink(missing_ok=True)
        if full:
            raise no_space(path) from exc
        raise
    return path



def write_zarr(ds: xr.Dataset, path: str | Path) -> Path:
    """Write ``ds`` as a zarr store at ``path`` atomically: into a temporary folder beside it,
    then swapped in by renames (the old store, or a file of that name, is moved aside first
    and removed after). A kill leaves ``path`` as it was, absent, or complete, and the
    temporary folders for :func:`clear_temporaries`."""
    import warnings
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=path.name + ".", suffix=".tmp", dir=path.parent))
    # fixed-width strings as variable-length ones: zarr v3 specifies only the latter
    ds = to_calendar(ds).copy().assign({n: v.astype(object) for n, v in ds.data_vars.items()
                           if v.dtype.kind == "U"})
    try:
        with warnings.catch_warnings():  # zarr v3 has no consolidated metadata in its spec
            warnings.filterwarnings("ignore", message="Consolidated metadata")
            ds.to_zarr(tmp, mode="w", consolidated=True, zarr_format=3)
        os.chmod(tmp, 0o777 & ~_umask())  # mkdtemp makes 0700
        if path.exists() or path.is_symlink():
            old = Path(tempfile.mkdtemp(prefix=path.name + ".", suffix=".tmp",
                                        dir=path.parent))
            if path.is_dir() and not path.is_symlink():
                os.rename(path, old)  # onto the empty folder: atomic
            else:
                os.replace(path, old / path.name)
            os.rename(tmp, path)
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.rename(tmp, path)
        fsync_dir(path.parent)
    except BaseException as exc:
        full = is_no_space(exc, path.parent)
        shutil.rmtree(tmp, ignore_errors=True)
        if full:
            raise no_space(path) from exc
        raise
    return path


def write_results_file(ds: xr.Dataset, path: str | Path, *, float32: bool = False) -> Path:
    """Write ``ds`` atomically as NetCDF or as a zarr store, by ``path``'s suffix."""
    if results_format(path) == "zarr":
        return write_zarr(ds, path)
    return write_netcdf(ds, path, float32=float32)
