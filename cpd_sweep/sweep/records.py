"""One finished grid point as a worker returns it and as the journal stores it: its status
(:class:`PointStatus`), its record (:class:`PointRecord`: summaries, decimated traces, final
state) and the record's bytes (:func:`encode_point`, :func:`decode_point`): JSON metadata, then
the float64 summary, float64 time row and float32 traces, and the final state if kept
(``sweep.states``), as raw little-endian bytes. The file that holds them is
:mod:`cpd_sweep.sweep.journal`.
"""
from __future__ import annotations

import enum
import json
import struct
from dataclasses import dataclass

import numpy as np

from cpd_sweep.model.solver import Status
from cpd_sweep.model.state import State
from cpd_sweep.sweep.states import decode_state, encode_state


class PointStatus(enum.IntEnum):
    """Outcome of one grid point; 0 and 1 are the kernel's :class:`cpd_sweep.model.solver.Status`."""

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
    state : the point's final ``state.State`` (``output.save_state``, points that ended ok)
    dt_error : ``dt = "auto"``: the pilot's estimated largest relative error of the judged
        summaries at ``dt`` [1] (``model.autodt.AutoStep.estimate``); NaN for a fixed or
        "stable" step and for a point that failed before its step was chosen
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
    state: State | None = None
    dt_error: float = float("nan")


def encode_point(r: PointRecord) -> bytes:
    """The bytes of a point record (the payload of a journal frame)."""
    n_time = 0 if r.time is None else r.time.size
    n_tr = 0 if r.traces is None else r.traces.shape[0]
    state_meta, state_bytes = encode_state(r.state)
    meta = json.dumps(dict(index=r.index, status=r.status, message=r.message, dt=r.dt,
                           n_steps=r.n_steps, n_nodes=r.n_nodes, elapsed=r.elapsed,
                           history_out_of_range=r.history_out_of_range, dt_error=r.dt_error,
                           n_summary=r.summary.size, n_time=n_time, n_traces=n_tr,
                           state=state_meta)).encode()
    parts = [struct.pack("<I", len(meta)), meta, np.ascontiguousarray(r.summary, "<f8").tobytes()]
    if n_time:
        parts.append(np.ascontiguousarray(r.time, "<f8").tobytes())
        parts.append(np.ascontiguousarray(r.traces, "<f4").tobytes())
    parts.append(state_bytes)
    return b"".join(parts)


def decode_point(payload: bytes) -> PointRecord:
    """The record :func:`encode_point` wrote."""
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
        off += 4 * meta["n_time"] * meta["n_traces"]
    return PointRecord(meta["index"], meta["status"], meta["message"], summary, t, traces,
                       meta["dt"], meta["n_steps"], meta["n_nodes"],
                       meta["history_out_of_range"], meta["elapsed"],
                       decode_state(meta.get("state"), payload, off),
                       meta.get("dt_error", float("nan")))  # absent in older journals
