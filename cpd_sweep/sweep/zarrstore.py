"""A zarr results store that grows while the sweep runs (``-o results/x.zarr``).

At the start the store is allocated whole (:func:`cpd_sweep.io.write_zarr`: a temporary
folder renamed into place) with the grid's coordinates, every variable, and ``status =
pending`` where the journal holds no point yet. As tasks return, their points are written
into the store's region (:func:`write_region`) by one background thread, so the
driver never waits on the disk and a plain ``xr.open_zarr`` shows the finished points while
the sweep runs. Points that arrive while a write is under way are written together by the
next one. ``rop_gain`` is written with them wherever a point and its reference point are
both done (NaN until then; for points done before their reference point, just after the
reference point's status), and the user summaries (Python API) of the batch's points. At the
end the whole final Dataset is written over the store (the counts and history in the
attributes, and the saved final states: their widths are the widest state of the points that
ended with one, known only then, so the ``state_*`` variables appear at the end only).

Crash safety: zarr's local store writes each chunk to a temporary file and renames it over
the old one, so a chunk on disk is always whole; the status is written after every other
variable of a region, so a point that reads ``ok`` has all its values on disk. The journal
(:mod:`cpd_sweep.sweep.journal`) stays the source of truth: it receives a point before the
store does, ``--resume`` continues from it and allocates the store again from its points.
"""
from __future__ import annotations

import threading
import time
import warnings
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import xarray as xr

from cpd_sweep.io import write_zarr
from cpd_sweep.model.metrics import SUMMARY_NAMES


@contextmanager
def _quiet():
    """Hide zarr's warning that v3 has no consolidated metadata in its spec."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="Consolidated metadata")
        yield


class Arrays:
    """The arrays of the store ``out``, opened once, written through zarr's asynchronous API
    (all variables of a region at once: about 6x faster than ``Dataset.to_zarr(region=...)``,
    which opens every array again per call; the bytes are the same, the data variables
    being written as they are, without CF encoding). Use from one thread at a time."""

    def __init__(self, out: Path):
        self.out, self.loop, self.arrays = out, None, {}

    def run(self, coro):
        import asyncio
        if self.loop is None:
            self.loop = asyncio.new_event_loop()
        return self.loop.run_until_complete(coro)

    async def _open(self, names):
        from zarr.api import asynchronous as za
        missing = [n for n in names if n not in self.arrays]
        if missing:
            group = await za.open_group(self.out, mode="r+")
            for n in missing:
                self.arrays[n] = await group.getitem(n)

    def close(self) -> None:
        if self.loop is not None:
            self.loop.close()
            self.loop = None


def put(arrays: Arrays, ds: xr.Dataset, names: list, region: tuple) -> None:
    """Write the variables ``names`` of ``ds`` over the index ``region`` of their arrays."""
    import asyncio

    async def go():
        await arrays._open(names)
        await asyncio.gather(*(arrays.arrays[n].setitem(region, ds[n].values[region])
                               for n in names))
    arrays.run(go())


def over_grid(ds: xr.Dataset, dims: tuple) -> list:
    """The data variables of ``ds`` whose leading dimensions are the grid's ``dims``."""
    return [n for n, v in ds.data_vars.items() if v.dims[:len(dims)] == tuple(dims)]


def write_region(arrays: Arrays, ds: xr.Dataset, region: dict) -> None:
    """Write the grid's data variables of ``ds`` (a Dataset of the whole grid) over
    ``region`` (grid dimension -> slice; empty: all of it) of the store, the status last."""
    dims = ds["status"].dims
    index = tuple(region.get(d, slice(None)) for d in dims)
    put(arrays, ds, [n for n in over_grid(ds, dims) if n != "status"], index)
    put(arrays, ds, ["status"], index)


def _plain(value):
    """An attribute value as zarr's JSON metadata takes it."""
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    return value


def set_attrs(out: Path, attrs: dict) -> None:
    """Replace the store's global attributes and consolidate its metadata again."""
    import zarr
    with _quiet():
        group = zarr.open_group(out, mode="r+")
        group.attrs.put({k: _plain(v) for k, v in attrs.items()})
        zarr.consolidate_metadata(out)


LIVE_SKIP = ("rop_gain",)  # not from a batch alone: from every point done (LiveStore._gain)
ROP = SUMMARY_NAMES.index("rop")


def _shapes(ds: xr.Dataset) -> dict:
    return {name: (v.dims, v.shape) for name, v in ds.data_vars.items()}


class LiveStore:
    """The zarr store of one run: :meth:`begin`, :meth:`add` (from the driver, as tasks
    return), then :meth:`finish` with the final Dataset, or :meth:`close` on failure.

    ``build(points, history)`` makes the Dataset of the whole grid from the finished points
    (``store.build_dataset`` bound to the sweep); ``summarise(ds)`` adds the user summaries
    (``summaries.add_summaries`` bound to it; None without any); ``reference``: the
    ``output.reference`` point of ``rop_gain`` (None without it). The writer keeps the
    allocated Dataset in memory and copies each batch's points into it (built and summarised
    from the batch alone, so a write costs O(grid) in numpy, not a Python loop over every
    finished point), then writes the batch's bounding box with ``rop_gain`` (from every
    point done), and after the status ``rop_gain`` whole when it changed outside the box (the
    batch brought the reference point of points done before). A user
    summary that raises is left NaN for that batch (the final write raises it, naming the
    summary and the point, as for NetCDF). Not written while running: variables whose shape is
    not the allocation's (the saved states' sizes grow with the points); the final write
    brings them."""

    def __init__(self, out: str | Path, build, dims: tuple, shape: tuple, *,
                 reference: dict | None = None, summarise=None):
        self.out, self.build, self.dims, self.shape = Path(out), build, dims, shape
        self.reference, self.summarise = reference, summarise
        self._rop = np.full(int(np.prod(shape)), np.nan)  # m/s: of every point done
        self.full, self.queue, self.error = None, [], None
        # per live write (points, seconds, perf_counter at its end), and when the first
        # points were queued: for benchmarks/bench_store.py
        self.writes, self.first_queued = [], None
        self._arrays = Arrays(self.out)
        self._cond = threading.Condition()
        self._stop = False
        self._thread = None
        self._allocated = {}
        # the user summaries (their names) and the points whose values are in ``full``
        self._user, self._summed = [], np.zeros(int(np.prod(shape)), bool)

    def begin(self, points: dict, history: str) -> None:
        """Allocate the store from the points already on disk (the journal's) and start the
        writer thread."""
        built = self.build(dict(points), history)
        before = set(built.data_vars)  # add_summaries adds to the Dataset it is given
        self.full, fine = self._summarised(built)
        if fine:
            self._user = [n for n in self.full.data_vars if n not in before]
            self._summed[list(points)] = True
        self._keep_rop(points.values())
        write_zarr(self.full, self.out)
        self._allocated = _shapes(self.full)
        self._thread = threading.Thread(target=self._run, name="zarr-writer", daemon=True)
        self._thread.start()

    def add(self, records) -> None:
        """Queue finished points for the writer thread (returns at once); re-raises a write
        error of the thread (e.g. disk full)."""
        with self._cond:
            if self.error is not None:
                raise self.error
            self.queue.extend(records)
            self.first_queued = self.first_queued or time.perf_counter()
            self._cond.notify()

    def _run(self) -> None:
        while True:
            with self._cond:
                while not self.queue and not self._stop:
                    self._cond.wait()
                if self._stop:
                    return
                batch, self.queue = self.queue, []
            t0 = time.perf_counter()
            try:
                self._write(batch)
            except BaseException as exc:  # noqa: BLE001 (reported by the next add / finish)
                with self._cond:
                    self.error = exc
                return
            t1 = time.perf_counter()
            self.writes.append((len(batch), t1 - t0, t1))

    def _summarised(self, ds: xr.Dataset) -> tuple[xr.Dataset, bool]:
        """``(ds with the user summaries of its ok points, whether they are all in it)``; if
        one raises, none is in it (not written live: left to the final write, which raises)."""
        if self.summarise is not None:
            try:
                return self.summarise(ds), True
            except ValueError:  # add_summaries names the summary and the point
                return ds, False
        return ds, True

    def summarised(self, ds: xr.Dataset) -> xr.Dataset:
        """The final Dataset ``ds`` with its user summaries: those of the points written live
        taken from them, the others computed now (so each point's once per run). Stops the
        writer thread: the final write brings the points still queued."""
        self._join()
        if self.summarise is None:
            return ds
        if not self._user:  # none written live (one raised at the start): all computed now
            return self.summarise(ds)
        return self.summarise(ds, done=self._summed, known={
            n: self.full[n].values.reshape(-1) for n in self._user})

    def _keep_rop(self, records) -> None:
        for r in records:
            if r.summary.size > ROP:
                self._rop[r.index] = r.summary[ROP]

    def _gain(self, region: tuple) -> bool | None:
        """Update ``rop_gain`` of the allocated Dataset from every point done so far (as
        ``store.rop_gain`` computes it at the end): None if the sweep has none, else whether
        it changed outside the index ``region`` (a reference point arrived after points that
        refer to it)."""
        if self.reference is None or "rop_gain" not in self.full:
            return None
        from cpd_sweep.sweep.store import rop_gain
        new = rop_gain(self._rop.reshape(self.shape), self.full, self.dims, self.reference)[1]
        old = self.full["rop_gain"].values
        changed = ~((new == old) | (np.isnan(new) & np.isnan(old)))
        changed[region] = False
        old[...] = new
        return bool(changed.any())

    def _write(self, batch) -> None:
        part, fine = self._summarised(self.build({r.index: r for r in batch}, ""))
        self._keep_rop(batch)
        flat = np.array([r.index for r in batch])
        size = int(np.prod(self.shape))
        shapes = _shapes(part)
        keep = [n for n in over_grid(part, self.dims)
                if self._allocated.get(n) == shapes[n] and n not in LIVE_SKIP]
        for n in keep:  # the batch's points into the full grid (a view: C-contiguous)
            mine = self.full[n].values.reshape(size, -1)
            mine[flat] = part[n].values.reshape(size, -1)[flat]
        if fine and self._user:  # their user summaries are in ``full`` now: final reuses them
            self._summed[flat] = True
        idx = np.unravel_index(flat, self.shape)
        region = {d: slice(int(i.min()), int(i.max()) + 1) for d, i in zip(self.dims, idx)}
        elsewhere = self._gain(tuple(region[d] for d in self.dims))
        if elsewhere is not None:  # with the region's data, before its status
            keep.append("rop_gain")
        write_region(self._arrays, self.full[keep], region)
        if elsewhere:  # earlier points whose reference point is in this batch
            put(self._arrays, self.full, ["rop_gain"], ...)

    def _join(self) -> None:
        with self._cond:
            self._stop = True
            self._cond.notify()
        if self._thread is not None:
            self._thread.join()

    def finish(self, ds: xr.Dataset) -> Path:
        """Write the final Dataset over the store: in place when its variables have the
        allocated shapes, else (saved states) as a new store swapped in whole."""
        self._join()
        if self.error is not None:
            raise self.error
        try:
            if _shapes(ds) != self._allocated:
                return write_zarr(ds, self.out)
            grid = over_grid(ds, self.dims)  # the fixed parameters (0-d) first, as allocated
            put(self._arrays, ds, [n for n in ds.data_vars if n not in grid], ...)
            write_region(self._arrays, ds, {})
            set_attrs(self.out, ds.attrs)
        finally:
            self._arrays.close()
        return self.out

    def close(self) -> None:
        """Stop the writer thread (after the write under way); the journal keeps the rest."""
        self._join()
        self._arrays.close()
