"""The final states of sweep points (``[output] save_state = true``, always on in continuation
sweeps): their bytes in a journal record, and the ``state_*`` variables of the results file.

In the results file every ``state_*`` variable of a single run (``model.state``) gets the grid
dimensions in front: node variables ``(*grid, node)``, ring variables ``(*grid,
history_slot)``, the scalars ``(*grid)``. Points of different sizes (an axis over
``pipe_length`` changes the node count; ``dt``, ``rotary_speed``, ``blade_count`` and the
history settings change the ring size) share the largest size, the missing tail padded with
NaN, which ``state.read_state`` strips again; a point without a state (failed, diverged,
pending) has NaN everywhere and ``-1`` in the integer scalars. ``[initial] from_file`` with
``point = {...}`` naming every grid coordinate starts a case or sweep from one of them.
"""
from __future__ import annotations

import numpy as np

from cpd_sweep.model.state import (
    NODE_VARS,
    RING_VARS,
    SCALAR_VARS,
    State,
    state_coords,
    state_variables,
)

INTEGER_SCALARS = ("state_history_front_index", "state_step")


def encode_state(state: State | None) -> tuple[dict | None, bytes]:
    """``(metadata, bytes)`` of a state for a journal record: the node vector ``y``, the ring
    ``hist`` (row-major), ``meta`` and the time, time origin and step as little-endian float64;
    the step count (an integer) in the metadata."""
    if state is None:
        return None, b""
    arrays = (state.y, state.hist, state.meta,
              np.array([state.time, state.time_origin, state.dt]))
    return ({"n_y": int(state.y.size), "n_ring": int(state.hist.shape[1]),
             "step": int(state.step)},
            b"".join(np.ascontiguousarray(a, "<f8").tobytes() for a in arrays))


def decode_state(info: dict | None, payload: bytes, offset: int) -> State | None:
    """The state :func:`encode_state` wrote at ``offset`` of ``payload`` (None if none)."""
    if info is None:
        return None
    n_y, m = info["n_y"], info["n_ring"]
    flat = np.frombuffer(payload, "<f8", n_y + 4 * m + 6, offset).astype(np.float64)
    y, hist = flat[:n_y].copy(), flat[n_y:n_y + 4 * m].reshape(4, m).copy()
    meta = flat[n_y + 4 * m:n_y + 4 * m + 3].copy()
    t, t0, dt = (float(v) for v in flat[-3:])
    return State(y, hist, meta, t, t0, int(info["step"]), dt, "the journal")


def state_data(dims: tuple, shape: tuple, points: dict) -> tuple[dict, dict]:
    """``(data variables, coordinates)`` of the points' final states (grid index -> record)
    over the grid ``dims`` / ``shape``, padded as the module docstring says."""
    states = {i: r.state for i, r in points.items() if r.state is not None}
    n = int(np.prod(shape))
    n_nodes = max((s.n_nodes for s in states.values()), default=0)
    n_ring = max((s.hist.shape[1] for s in states.values()), default=0)
    sizes = {"node": n_nodes, "history_slot": n_ring, (): 1}
    data, attrs, along = {}, {}, {}
    for name, units, long_name, *_ in NODE_VARS + RING_VARS + SCALAR_VARS:
        attrs[name] = {"units": units, "long_name": long_name}
    for i, s in states.items():
        for name, (dim, values, _) in state_variables(s).items():
            along[name] = dim
            if name not in data:
                fill = -1 if name in INTEGER_SCALARS else np.nan
                dtype = np.int64 if name in INTEGER_SCALARS else np.float64
                data[name] = np.full((n, sizes[dim]), fill, dtype)
            data[name][i, :np.size(values)] = np.ravel(values)
    out = {}
    for name, block in data.items():
        dim = along[name]
        extra = () if dim == () else (dim,)
        block = block.reshape(shape + (() if dim == () else (sizes[dim],)))
        out[name] = (tuple(dims) + extra, block, attrs[name])
    coords = {}
    if states:
        widest = State(np.zeros(4 * n_nodes), np.zeros((4, n_ring)), np.zeros(3), 0.0, 0.0,
                       0, 0.0)
        coords = state_coords(widest)
    return out, coords
