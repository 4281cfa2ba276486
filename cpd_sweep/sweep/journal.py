"""The append-only journal of a running sweep: finished points reach disk as they complete.

Why a journal: NetCDF/HDF5 files are not safe to append to from a process that may be killed
(a half-written HDF5 file can be unreadable as a whole), so finished points go first to a plain
append-only file next to the target, ``<out>.journal``. Each record is framed by a magic
number, its length and a CRC32 of its payload: a record cut short by a kill fails the check
and is dropped (and truncated away on ``--resume``); everything before it is intact. A damaged
record in the middle (a flipped byte) is skipped: the reader resynchronises on the next valid
frame and counts the records it skipped, so the intact records after it are kept. The driver
is the only writer; it flushes every record to the OS at once (so a killed *process* loses
nothing written) and fsyncs at least every :data:`SYNC_INTERVAL` seconds (for a lost machine).

Records: ``H`` the header (what must match to resume: the sweep file's sha256, grid and output
sizes), ``E`` a history line, ``P`` one grid point (its bytes: :mod:`cpd_sweep.sweep.records`).
"""
from __future__ import annotations

import json
import os
import struct
import time
import zlib
from pathlib import Path
from typing import NamedTuple

from cpd_sweep.io import is_no_space, no_space
from cpd_sweep.sweep.records import decode_point, encode_point

MAGIC = b"CPJ1"
FRAME = struct.Struct("<4scII")  # magic, kind (H header, E event, P point), length, crc32

SYNC_INTERVAL = 1.0  # s between fsyncs of the journal


def journal_path(out: str | Path) -> Path:
    """The journal beside results file ``out``."""
    out = Path(out)
    return out.with_name(out.name + ".journal")


def _frame(kind: bytes, payload: bytes) -> bytes:
    return FRAME.pack(MAGIC, kind, len(payload), zlib.crc32(payload)) + payload


class JournalContents(NamedTuple):
    """What :func:`read_journal` found: the header (None if damaged or missing), the events
    (dicts with ``time`` and ``text``), the points (grid index -> PointRecord, the first
    record of an index wins), where the intact part ends (``good_bytes``: a torn last record,
    from a kill mid-write, lies beyond it) and how many damaged records were skipped."""

    header: dict | None
    events: list
    points: dict
    good_bytes: int
    skipped: int


def _frame_at(data: bytes, pos: int):
    """``(kind, payload)`` of the intact frame at ``pos``, or None."""
    magic, kind, length, crc = FRAME.unpack_from(data, pos)
    payload = data[pos + FRAME.size:pos + FRAME.size + length]
    if magic != MAGIC or len(payload) != length or zlib.crc32(payload) != crc:
        return None
    return kind, payload


def _next_frame(data: bytes, start: int) -> int | None:
    """Offset of the first intact frame at or after ``start``, or None."""
    pos = data.find(MAGIC, start)
    while pos != -1 and pos + FRAME.size <= len(data):
        if _frame_at(data, pos) is not None:
            return pos
        pos = data.find(MAGIC, pos + 1)
    return None


def read_journal(path: str | Path) -> JournalContents:
    """Every intact record of a journal (see :class:`JournalContents`)."""
    header, events, points = None, [], {}
    pos = good = skipped = 0
    data = Path(path).read_bytes()
    while pos + FRAME.size <= len(data):
        frame = _frame_at(data, pos)
        if frame is None:
            resync = _next_frame(data, pos + 1)
            if resync is None:  # a torn tail: dropped, and truncated away on resume
                break
            skipped += max(1, data.count(MAGIC, pos, resync))  # each magic opened a record
            pos = resync
            continue
        kind, payload = frame
        pos += FRAME.size + len(payload)
        good = pos
        try:  # the CRC covers the payload only: a damaged kind byte shows here
            if kind == b"H":
                header = json.loads(payload)
            elif kind == b"E":
                events.append(json.loads(payload))
            elif kind == b"P":
                rec = decode_point(payload)
                points.setdefault(rec.index, rec)
            else:
                skipped += 1
        except (ValueError, KeyError, TypeError, struct.error):
            skipped += 1
    return JournalContents(header, events, points, good, skipped)


def check_resumable(path: str | Path, header: dict) -> JournalContents:
    """Read the journal at ``path`` and check that ``--resume`` may continue it (written for
    the same sweep file and by a cpd_sweep making the same records); changes nothing."""
    found = read_journal(path)
    old = found.header
    if old is None:
        if found.points or found.events:
            raise ValueError(f"--resume: {path}: its header is damaged, so it cannot be "
                             "matched to the sweep file; start over with --fresh")
        return found  # killed before the header reached the disk: nothing to keep
    if old.get("sweep_sha256") != header["sweep_sha256"]:
        raise ValueError(
            f"--resume: {path} was written for another version of the sweep file "
            f"(sha256 {old.get('sweep_sha256', '?')[:12]}..., the file now has "
            f"{header['sweep_sha256'][:12]}...); restore the file, or start over with "
            "--fresh")
    for key in ("summary_names", "n_points", "n_time", "save_state"):
        if old.get(key, False if key == "save_state" else None) != header[key]:
            raise ValueError(f"--resume: {path} has {key} = {old.get(key)!r}, this "
                             f"version of cpd_sweep makes {header[key]!r}; use --fresh")
    return found


class Journal:
    """Append-only record of a running sweep (see the module docstring).

    Use :meth:`create` for a new sweep or :meth:`resume` to continue one; then :meth:`add`,
    :meth:`event` and finally :meth:`close`.
    """

    def __init__(self, path: Path, header: dict, events: list, points: dict, good: int,
                 skipped: int = 0):
        self.path, self.header, self.events, self.points = path, header, events, points
        self.skipped = skipped  # damaged records passed over when it was read
        self.computed = 0  # point records written by this process (the resume test counts them)
        self._failed = False  # a write failed (disk full): close must not raise again
        self._fh = open(path, "r+b" if good else "wb")
        self._fh.truncate(good)  # drop a torn tail before appending after it
        self._fh.seek(good)
        self._synced = time.monotonic()

    @classmethod
    def create(cls, path: str | Path, header: dict) -> "Journal":
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        j = cls(path, header, [], {}, 0)
        try:
            j._write(_frame(b"H", json.dumps(header).encode()), sync=True)
        except BaseException:  # e.g. disk full: no headless journal to block the next run
            j.close()
            path.unlink(missing_ok=True)
            raise
        return j

    @classmethod
    def resume(cls, path: str | Path, header: dict,
               found: JournalContents | None = None) -> "Journal":
        """Continue the journal at ``path`` (``found``: its :func:`check_resumable`)."""
        path = Path(path)
        found = found or check_resumable(path, header)
        if found.header is None:
            return cls.create(path, header)
        return cls(path, found.header, found.events, found.points, found.good_bytes,
                   found.skipped)

    def _write(self, data: bytes, sync: bool = False) -> None:
        try:
            self._fh.write(data)
            self._fh.flush()  # in the OS now: a killed process loses nothing written so far
            if sync or time.monotonic() - self._synced >= SYNC_INTERVAL:
                os.fsync(self._fh.fileno())
                self._synced = time.monotonic()
        except OSError as exc:  # what is on disk stays readable: a torn tail is dropped
            self._failed = True
            if is_no_space(exc, self.path.parent):
                raise no_space(self.path) from exc
            raise

    def add(self, records, computed: bool = True) -> None:
        """Append finished points (in any order); a point already on disk is skipped.
        ``computed=False``: points of an earlier run (``sweep.extend``), not counted."""
        for r in records:
            if r.index in self.points:
                continue
            self._write(_frame(b"P", encode_point(r)))
            self.points[r.index] = r
            self.computed += computed

    def event(self, text: str) -> None:
        """Append a history line (run, resume, finish)."""
        ev = {"time": time.strftime("%Y-%m-%dT%H:%M:%S%z"), "text": text}
        self._write(_frame(b"E", json.dumps(ev).encode()), sync=True)
        self.events.append(ev)

    def history(self) -> str:
        return "\n".join(f"{e['time']}: {e['text']}" for e in self.events)

    def close(self) -> None:
        if self._fh.closed:
            return
        try:
            self._fh.flush()
            os.fsync(self._fh.fileno())
        except OSError:
            if not self._failed:
                raise
        finally:
            try:
                self._fh.close()
            except OSError:  # the unwritten buffer of a failed write: already reported
                if not self._failed:
                    raise
