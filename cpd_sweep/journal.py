"""The append-only journal of a running sweep: finished points reach disk as they complete.

Why a journal: NetCDF/HDF5 files are not safe to append to from a process that may be killed
(a half-written HDF5 file can be unreadable as a whole), so finished points go first to a plain
append-only file next to the target, ``<out>.journal``. Each record is framed by a magic
number, its length and a CRC32 of its payload: a record cut short by a kill fails the check
and is dropped (and truncated away on ``--resume``); everything before it is intact. The driver
is the only writer; it flushes every record to the OS at once (so a killed *process* loses
nothing written) and fsyncs at least every :data:`SYNC_INTERVAL` seconds (for a lost machine).

Records: ``H`` the header (what must match to resume: the sweep file's sha256, grid and output
sizes), ``E`` a history line, ``P`` one grid point (JSON metadata, then the float64 summary,
float64 time row and float32 traces as raw little-endian bytes).
"""
from __future__ import annotations

import enum
import json
import os
import struct
import time
import zlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cpd_sweep.model import Status

MAGIC = b"CPJ1"
FRAME = struct.Struct("<4scII")  # magic, kind (H header, E event, P point), length, crc32

SYNC_INTERVAL = 1.0  # s between fsyncs of the journal


class PointStatus(enum.IntEnum):
    """Outcome of one grid point; 0 and 1 are the kernel's :class:`cpd_sweep.model.Status`."""

    ok = int(Status.ok)  # the kernel's codes, so they can never drift apart
    non_finite = int(Status.non_finite)
    failed = 2    # run_point raised (e.g. dt above this point's stability limit)
    pending = 3   # not computed yet (only in partial files, see read_partial)


STATUS_ATTRS = {
    "long_name": "grid point status",
    "flag_values": np.array([s.value for s in PointStatus], dtype=np.int8),
    "flag_meanings": " ".join(s.name for s in PointStatus),
}


@dataclass
class PointRecord:
    """What a worker returns for one grid point (small: summaries and decimated traces).

    index : flat C-order grid index; status : PointStatus value; message : str ("" when ok)
    summary : float64 (len(SUMMARY_NAMES),); time : float64 (n_time,) [s] or None;
    traces : float32 (n_traces, n_time) or None; dt [s]; n_steps; n_nodes;
    history_out_of_range : count of clamped delay look-ups; elapsed : wall time in run_point [s]
    """

    index: int
    status: int
    message: str
    summary: np.ndarray
    time: np.ndarray | None = None
    traces: np.ndarray | None = None
    dt: float = float("nan")
    n_steps: int = 0
    n_nodes: int = 0
    history_out_of_range: int = 0
    elapsed: float = 0.0


def journal_path(out: str | Path) -> Path:
    """The journal beside results file ``out``."""
    out = Path(out)
    return out.with_name(out.name + ".journal")


def _frame(kind: bytes, payload: bytes) -> bytes:
    return FRAME.pack(MAGIC, kind, len(payload), zlib.crc32(payload)) + payload


def _encode_point(r: PointRecord) -> bytes:
    n_time = 0 if r.time is None else r.time.size
    n_tr = 0 if r.traces is None else r.traces.shape[0]
    meta = json.dumps(dict(index=r.index, status=r.status, message=r.message, dt=r.dt,
                           n_steps=r.n_steps, n_nodes=r.n_nodes, elapsed=r.elapsed,
                           history_out_of_range=r.history_out_of_range,
                           n_summary=r.summary.size, n_time=n_time, n_traces=n_tr)).encode()
    parts = [struct.pack("<I", len(meta)), meta, np.ascontiguousarray(r.summary, "<f8").tobytes()]
    if n_time:
        parts.append(np.ascontiguousarray(r.time, "<f8").tobytes())
        parts.append(np.ascontiguousarray(r.traces, "<f4").tobytes())
    return b"".join(parts)


def _decode_point(payload: bytes) -> PointRecord:
    (n_meta,) = struct.unpack_from("<I", payload)
    meta = json.loads(payload[4:4 + n_meta])
    off = 4 + n_meta
    summary = np.frombuffer(payload, "<f8", meta["n_summary"], off).copy()
    off += 8 * meta["n_summary"]
    t = traces = None
    if meta["n_time"]:
        t = np.frombuffer(payload, "<f8", meta["n_time"], off).copy()
        off += 8 * meta["n_time"]
        traces = np.frombuffer(payload, "<f4", meta["n_time"] * meta["n_traces"], off)
        traces = traces.reshape(meta["n_traces"], meta["n_time"]).copy()
    return PointRecord(meta["index"], meta["status"], meta["message"], summary, t, traces,
                       meta["dt"], meta["n_steps"], meta["n_nodes"],
                       meta["history_out_of_range"], meta["elapsed"])


def read_journal(path: str | Path):
    """Every intact record of a journal: ``(header, events, points, good_bytes)``.

    ``points`` maps grid index -> :class:`PointRecord` (the first record of an index wins);
    ``events`` is a list of dicts with ``time`` and ``text``; ``good_bytes`` is where the
    intact part ends (a torn last record, from a kill mid-write, lies beyond it).
    """
    header, events, points, good = None, [], {}, 0
    data = Path(path).read_bytes()
    while good + FRAME.size <= len(data):
        magic, kind, length, crc = FRAME.unpack_from(data, good)
        payload = data[good + FRAME.size:good + FRAME.size + length]
        if magic != MAGIC or len(payload) != length or zlib.crc32(payload) != crc:
            break
        if kind == b"H":
            header = json.loads(payload)
        elif kind == b"E":
            events.append(json.loads(payload))
        elif kind == b"P":
            rec = _decode_point(payload)
            points.setdefault(rec.index, rec)
        good += FRAME.size + length
    return header, events, points, good


class Journal:
    """Append-only record of a running sweep (see the module docstring).

    Use :meth:`create` for a new sweep or :meth:`resume` to continue one; then :meth:`add`,
    :meth:`event` and finally :meth:`close`.
    """

    def __init__(self, path: Path, header: dict, events: list, points: dict, good: int):
        self.path, self.header, self.events, self.points = path, header, events, points
        self.computed = 0  # point records written by this process (the resume test counts them)
        self._fh = open(path, "r+b" if good else "wb")
        self._fh.truncate(good)  # drop a torn tail before appending after it
        self._fh.seek(good)
        self._synced = time.monotonic()

    @classmethod
    def create(cls, path: str | Path, header: dict) -> "Journal":
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        j = cls(path, header, [], {}, 0)
        j._write(_frame(b"H", json.dumps(header).encode()), sync=True)
        return j

    @classmethod
    def resume(cls, path: str | Path, header: dict) -> "Journal":
        """Continue the journal at ``path``; refuse if it belongs to another sweep file."""
        path = Path(path)
        old, events, points, good = read_journal(path)
        if old is None:  # killed before the header reached the disk: nothing to keep
            return cls.create(path, header)
        if old.get("sweep_sha256") != header["sweep_sha256"]:
            raise ValueError(
                f"--resume: {path} was written for another version of the sweep file "
                f"(sha256 {old.get('sweep_sha256', '?')[:12]}..., the file now has "
                f"{header['sweep_sha256'][:12]}...); restore the file, or start over with "
                "--fresh")
        for key in ("summary_names", "n_points", "n_time"):
            if old.get(key) != header[key]:
                raise ValueError(f"--resume: {path} has {key} = {old.get(key)!r}, this "
                                 f"version of cpd_sweep makes {header[key]!r}; use --fresh")
        return cls(path, old, events, points, good)

    def _write(self, data: bytes, sync: bool = False) -> None:
        self._fh.write(data)
        self._fh.flush()  # in the OS now: a killed process loses nothing written so far
        if sync or time.monotonic() - self._synced >= SYNC_INTERVAL:
            os.fsync(self._fh.fileno())
            self._synced = time.monotonic()

    def add(self, records) -> None:
        """Append finished points (in any order); a point already on disk is skipped."""
        for r in records:
            if r.index in self.points:
                continue
            self._write(_frame(b"P", _encode_point(r)))
            self.points[r.index] = r
            self.computed += 1

    def event(self, text: str) -> None:
        """Append a history line (run, resume, finish)."""
        ev = {"time": time.strftime("%Y-%m-%dT%H:%M:%S%z"), "text": text}
        self._write(_frame(b"E", json.dumps(ev).encode()), sync=True)
        self.events.append(ev)

    def history(self) -> str:
        return "\n".join(f"{e['time']}: {e['text']}" for e in self.events)

    def close(self) -> None:
        if not self._fh.closed:
            self._fh.flush()
            os.fsync(self._fh.fileno())
            self._fh.close()
