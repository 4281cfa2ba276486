"""The NetCDF results writer of a sweep: the file's skeleton while the points run, their data
at the end.

Most of a results file's write is per variable (definitions, attributes, ~100 variables of
which ~60 are 0-d fixed parameters; benchmarks/README.md, "Short sweeps"), not per point. So
:class:`NetCDFWriter` writes, in a background thread while the points run, the whole file of
the sweep with every point pending (:func:`~cpd_sweep.sweep.store.build_dataset` of no
points, without global attributes) into the temporary file beside the target; at the end
only the variables whose values or attributes changed, and the global attributes, are written
into it, and it is put
in place atomically (``io.publish``). The file is the one ``io.write_netcdf`` writes from the
final Dataset: same variables in the same order, values, attributes and encodings
(``tests/sweep/test_ncfile.py``). If the final Dataset does not fit the skeleton (another
variable set, dtype or shape, a string variable holding something else than strings) or the
skeleton failed, the skeleton is dropped and the whole file
written at the end, as before. Crash safety is the journal's, unchanged: the skeleton is an
ordinary temporary file (``<out>.XXXXXXXX.tmp``, removed on failure, or by the next run's
``io.clear_temporaries`` after a kill).
"""
from __future__ import annotations

import threading
from pathlib import Path

import xarray as xr

from cpd_sweep import io as results_io  # io.publish by module: the kill tests replace it
from cpd_sweep.io import discard, encoding_for, netcdf4_store, new_temporary, write_into


def _drop(tmp, store) -> None:
    """Close ``store`` (which may fail, e.g. on a full disk) and remove ``tmp``."""
    try:
        if store is not None:
            store.close()
    except Exception:  # noqa: BLE001 (the file is removed anyway)
        pass
    finally:
        if tmp is not None:
            Path(tmp).unlink(missing_ok=True)


class _NoGit:
    """Provenance of the skeleton: its attributes are rewritten at the end anyway."""

    @staticmethod
    def result():
        return "unknown", "unknown"


def _strings_only(var) -> bool:
    return var.dtype != object or all(isinstance(x, str) for x in var.values.ravel())


def _same_attrs(a: dict, b: dict) -> bool:
    return list(a) == list(b) and all(repr(a[k]) == repr(b[k]) for k in a)


def fits(skeleton: xr.Dataset, ds: xr.Dataset) -> bool:
    """Whether ``ds`` can be written into the file of ``skeleton``: the same variables in the
    same order with the same dimensions, shapes and dtypes, and strings where strings are.
    (The global attributes are written at the end only.)"""
    if list(skeleton.variables) != list(ds.variables):
        return False
    return all(a.dims == b.dims and a.shape == b.shape and a.dtype == b.dtype
               and _strings_only(a) and _strings_only(b)
               for a, b in ((skeleton.variables[n], ds.variables[n]) for n in ds.variables))


def changed(skeleton: xr.Dataset, ds: xr.Dataset) -> list:
    """The variables of ``ds`` whose values or attributes differ from the skeleton's."""
    return [n for n, v in ds.variables.items()
            if not (v.equals(skeleton.variables[n])
                    and _same_attrs(v.attrs, skeleton.variables[n].attrs))]


class NetCDFWriter:
    """The engine's results writer for a NetCDF output (the protocol of
    ``store.results_writer``): :meth:`begin` starts the skeleton, :meth:`add` does nothing (the
    journal holds the points), :meth:`finish` writes the final Dataset, :meth:`close` drops
    an unfinished skeleton."""

    def __init__(self, out: Path, build, float32: bool = True):
        self.out, self.build, self.float32 = Path(out), build, float32
        self._thread = None
        self._skeleton = None  # (temporary path, open store, skeleton Dataset)

    def begin(self, points: dict, history: str) -> None:
        self._thread = threading.Thread(target=self._prepare, args=(history,),
                                        name="cpd_sweep-netcdf-skeleton", daemon=True)
        self._thread.start()

    def _prepare(self, history: str) -> None:
        tmp = store = None
        try:
            skeleton = self.build({}, history, git=_NoGit)
            # the global attributes at the end only: a rewritten attribute would move to the
            # end of the file's list (libnetcdf recreates one whose value changes size)
            skeleton.attrs = {}
            tmp = new_temporary(self.out)
            store = netcdf4_store(tmp)
            if store is None:  # an xarray without the internals io uses
                tmp.unlink()
                return
            write_into(store, skeleton, encoding_for(skeleton, self.float32))
            self._skeleton = (tmp, store, skeleton)
        except Exception:  # noqa: BLE001 (e.g. a full disk: the whole file at the end)
            _drop(tmp, store)

    def add(self, records) -> None:
        """The journal has the points; nothing to do."""

    def finish(self, ds: xr.Dataset) -> Path:
        self._thread.join()
        found, self._skeleton = self._skeleton, None
        if found is not None and not fits(found[2], ds):
            _drop(*found[:2])
            found = None
        if found is None:
            from cpd_sweep.sweep.store import write_results
            return write_results(ds, self.out)
        tmp, store, skeleton = found
        try:
            names = changed(skeleton, ds)
            part = ds[[n for n in names if n in ds.data_vars]]
            part = part.assign_coords({n: ds.coords[n] for n in names if n in ds.coords})
            part.attrs = dict(ds.attrs)
            encoding = encoding_for(ds, self.float32)
            try:
                write_into(store, part, {n: encoding[n] for n in part.variables})
            finally:
                store.close()
        except BaseException as exc:
            discard(tmp, self.out, exc)
            raise
        return results_io.publish(tmp, self.out)

    def close(self) -> None:
        """The run stopped before :meth:`finish`: the skeleton is removed."""
        if self._thread is not None:
            self._thread.join()
        found, self._skeleton = self._skeleton, None
        if found is not None:
            _drop(*found[:2])


