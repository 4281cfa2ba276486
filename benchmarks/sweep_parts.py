"""The parts of a short sweep's fixed cost, each alone (``bench_sweep.py`` prints them).

* the journal: appending one point record (written and flushed to the OS, as the driver does
  for every point), and one ``fsync`` (the journal syncs its header, each history line, at
  most once per ``journal.SYNC_INTERVAL`` while points arrive, and at close);
* the final NetCDF write of the fig11-sized grid's results, through xarray's ``to_netcdf``, its
  store with every variable defined first (``io.xarray_define_first``), and through
  ``io.to_netcdf4`` (for a results file: the direct netCDF4-python writer), with and without
  the 0-d fixed-parameter variables: the difference over their count is the cost per
  variable.

Medians of ``repeats`` (interleaved), wall and CPU time.
"""
from __future__ import annotations

import os
import statistics
import tempfile
import time
from pathlib import Path


def _timed(fn) -> tuple:
    c0, t0 = time.process_time(), time.perf_counter()
    fn()
    return time.perf_counter() - t0, time.process_time() - c0


def measure(sweep, repeats: int) -> dict:
    """The parts' wall and CPU times [s] for ``sweep`` (run once, synchronously, for its
    records and Dataset)."""
    from cpd_sweep import io
    from cpd_sweep.io import encoding_for
    to_netcdf4 = getattr(io, "to_netcdf4", None) or (  # an older checkout: xarray's write
        lambda ds, path, enc: ds.to_netcdf(path, engine="netcdf4", format="NETCDF4",
                                           encoding=enc))
    define_first = getattr(io, "xarray_define_first", to_netcdf4)  # (before ncwrite)
    from cpd_sweep.sweep import store
    from cpd_sweep.sweep.engine import execute
    from cpd_sweep.sweep.journal import Journal
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        ds = execute(sweep, tmp / "r.nc", scheduler="synchronous", quiet=True).dataset.load()
        captured = {}
        real = store.build_dataset

        def capture(sw, pts, history, *more):
            captured.update(pts)
            return real(sw, pts, history, *more)
        store.build_dataset = capture
        try:
            execute(sweep, tmp / "r2.nc", scheduler="synchronous", quiet=True)
        finally:
            store.build_dataset = real
        records = list(captured.values())
        scalars = [n for n, v in ds.data_vars.items() if v.ndim == 0]
        bare = ds.drop_vars(scalars)
        enc, enc_bare = encoding_for(ds, True), encoding_for(bare, True)
        times = {k: [] for k in ("journal_add", "fsync", "xarray", "xarray_bare", "to_netcdf4",
                                 "to_netcdf4_bare", "define_first", "define_first_bare")}
        for r in range(repeats):
            j = Journal.create(tmp / f"j{r}.journal", store.header_for(sweep))
            j._synced = float("inf")  # no interval sync inside the timed appends
            wall, cpu = _timed(lambda: j.add(records))
            times["journal_add"].append((wall / len(records), cpu / len(records)))
            times["fsync"].append(_timed(lambda: os.fsync(j._fh.fileno())))
            j.close()
            for key, data, e in (("xarray", ds, enc), ("xarray_bare", bare, enc_bare)):
                times[key].append(_timed(lambda: data.to_netcdf(
                    tmp / f"{key}{r}.nc", engine="netcdf4", format="NETCDF4", encoding=e)))
            for key, data, e in (("to_netcdf4", ds, enc), ("to_netcdf4_bare", bare, enc_bare)):
                times[key].append(_timed(lambda: to_netcdf4(data, tmp / f"{key}{r}.nc", e)))
            for key, data, e in (("define_first", ds, enc), ("define_first_bare", bare,
                                                              enc_bare)):
                times[key].append(_timed(lambda: define_first(data, tmp / f"{key}{r}.nc", e)))
    med = {k: {"wall": statistics.median(w for w, _ in v), "cpu": statistics.median(c for _, c in v)}
           for k, v in times.items()}
    n_vars, n_scalars = len(ds.variables), len(scalars)
    for key in ("xarray", "to_netcdf4", "define_first"):
        med[f"{key}_per_variable"] = {
            m: (med[key][m] - med[f"{key}_bare"][m]) / n_scalars for m in ("wall", "cpu")}
    return {"n_variables": n_vars, "n_scalar_variables": n_scalars, "points": len(records),
            "repeats": repeats, "medians": med}


def report(parts: dict) -> list:
    """Markdown lines of :func:`measure`."""
    m = parts["medians"]

    def ms(key):
        return f"{m[key]['wall'] * 1e3:.2f} | {m[key]['cpu'] * 1e3:.2f}"
    return [f"Parts (medians of {parts['repeats']}): the journal, and the final write of "
            f"{parts['n_variables']} variables ({parts['n_scalar_variables']} of them 0-d fixed "
            "parameters)", "", "| part | wall ms | CPU ms |", "|---|---|---|",
            f"| journal: one point record appended and flushed | {ms('journal_add')} |",
            f"| journal: one fsync | {ms('fsync')} |",
            f"| final write, xarray to_netcdf | {ms('xarray')} |",
            f"| final write, xarray's store, every variable defined first | "
            f"{ms('define_first')} |",
            f"| final write, io.to_netcdf4 (direct netCDF4-python: ncwrite) | "
            f"{ms('to_netcdf4')} |",
            f"| per 0-d variable, xarray to_netcdf | {ms('xarray_per_variable')} |",
            f"| per 0-d variable, xarray's store, defined first | "
            f"{ms('define_first_per_variable')} |",
            f"| per 0-d variable, io.to_netcdf4 (direct) | {ms('to_netcdf4_per_variable')} |"]
