"""The saved state of a run: everything the kernel carries from one step to the next, so that a
run can start where another ended (``initial_state = "file"``) and continue it bit for bit.

What the kernel carries between steps (``kernels.integrate``): the state vector ``y`` (every
node's axial displacement and velocity, angle and rotary speed), the delay history ring
``hist`` with its bookkeeping ``meta`` (front angle, front grid index, grid spacing; the fourth
slot, the out-of-range count, is a per-run diagnostic and starts at 0 in every run), and the
time, which enters through the top drive (``V0 t``, ``Omega0 t``) and the impact phase
(``2 pi f t``). The time of step ``k`` is ``t0 + (step0 + k) dt``; a restart at the same ``dt``
continues the integer step count, so every time is the very float of the one long run.

In a run's Dataset (:func:`state_variables`) the state is the ``state_*`` variables over the
dimensions ``node`` (top first, bit last) and ``history_slot`` (the ring); see docs/model.md.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import xarray as xr

from cpd_sweep.numerics.history import H_DT, H_DU, H_T, H_U, M_DPHI, M_FRONT, M_J_FRONT

# name -> (dims, units, long_name); the node blocks in the order of the state vector
NODE_VARS = (
    ("state_axial_displacement", "m", "axial displacement of every node (positive downward)"),
    ("state_axial_velocity", "m s-1", "axial velocity of every node"),
    ("state_angle", "rad", "angle of every node"),
    ("state_rotary_speed", "rad s-1", "rotary speed of every node"),
)
RING_VARS = (  # rows of the history ring, in the order numerics.history.H_*
    ("state_history_axial_displacement", "m", "delay history: bit axial displacement U when "
     "the cutting front passed the slot's grid angle", H_U),
    ("state_history_axial_displacement_slope", "m rad-1", "delay history: dU/dphi", H_DU),
    ("state_history_time", "s", "delay history: time T the front passed the grid angle", H_T),
    ("state_history_time_slope", "s rad-1", "delay history: dT/dphi", H_DT),
)
SCALAR_VARS = (
    ("state_history_front_angle", "rad", "delay history: cutting front (largest bit angle "
     "reached)"),
    ("state_history_front_index", "1", "delay history: grid index of the last recorded angle"),
    ("state_history_angle_step", "rad", "delay history: grid spacing dphi"),
    ("state_time", "s", "time of the saved state"),
    ("state_time_origin", "s", "t0 of the time axis: t = t0 + state_step * state_dt"),
    ("state_step", "1", "steps since state_time_origin"),
    ("state_dt", "s", "step of the run that saved the state"),
)
_STATE_NAMES = tuple(v[0] for v in NODE_VARS + RING_VARS + SCALAR_VARS)


@dataclass(frozen=True)
class State:
    """A saved run state (SI). ``y`` (4 n,), ``hist`` (4, M), ``meta`` (3,): front angle
    [rad], front index, grid spacing [rad]; the time is ``time_origin + step dt`` [s]."""

    y: np.ndarray
    hist: np.ndarray
    meta: np.ndarray
    time: float
    time_origin: float
    step: int
    dt: float
    source: str = "the start state"  # names the file in error messages

    @property
    def n_nodes(self) -> int:
        return self.y.size // 4


def final_state(y, hist, meta, t0: float, step: int, dt: float) -> State:
    """The state a kernel run left in its buffers (copies)."""
    return State(y.copy(), hist.copy(), meta[[M_FRONT, M_J_FRONT, M_DPHI]].copy(),
                 t0 + step * dt, t0, int(step), dt)


def state_variables(state: State) -> dict:
    """The ``state_*`` Dataset variables of a state, with units and long names."""
    n = state.n_nodes
    data = {}
    for i, (name, units, long_name) in enumerate(NODE_VARS):
        data[name] = ("node", state.y[i * n:(i + 1) * n], {"units": units,
                                                           "long_name": long_name})
    for name, units, long_name, row in RING_VARS:
        data[name] = ("history_slot", state.hist[row], {"units": units, "long_name": long_name})
    values = (state.meta[0], np.int64(state.meta[1]), state.meta[2], state.time,
              state.time_origin, np.int64(state.step), state.dt)
    for (name, units, long_name), value in zip(SCALAR_VARS, values):
        data[name] = ((), value, {"units": units, "long_name": long_name})
    return data


def state_coords(state: State) -> dict:
    """The ``node`` and ``history_slot`` index coordinates."""
    return {"node": ("node", np.arange(state.n_nodes), {"long_name": "node index, top first, "
                                                        "bit last"}),
            "history_slot": ("history_slot", np.arange(state.hist.shape[1]),
                             {"long_name": "slot of the delay history ring (grid index mod "
                                           "ring size)"})}


def _select(ds: xr.Dataset, point: dict | None, source: str) -> xr.Dataset:
    """The one point of ``ds`` named by ``point`` (coordinate values of its extra dims)."""
    point = dict(point or {})
    extra = [d for d in ds["state_time"].dims]
    for key in point:
        if key not in extra:
            raise ValueError(f"{source}: point.{key}: not a dimension of the saved states; "
                             f"dimensions: {', '.join(extra) or 'none (a single run)'}")
    missing = [d for d in extra if d not in point]
    if missing:
        raise ValueError(f"{source}: holds {ds['state_time'].size} saved states; name the "
                         f"point by {', '.join(missing)} (e.g. [initial] point = "
                         f"{{{missing[0]} = {ds[missing[0]].values[0]!r}}})")
    for key, val in point.items():
        values = ds[key].values.tolist()
        if val not in values:
            raise ValueError(f"{source}: point.{key} = {val!r}: not a value of the "
                             f"dimension; values: {', '.join(map(str, values))}")
    return ds.sel(point) if point else ds


def read_state(start, point: dict | None = None) -> State:
    """A :class:`State` from a result file path or Dataset (``point`` selects one run of a
    result with more dimensions), or ``start`` itself if it is a State. Raises ValueError
    naming the file for a file without a saved state or from a run that did not end ok."""
    if isinstance(start, State):
        return start
    if isinstance(start, xr.Dataset):
        return _from_dataset(start, point, "the start Dataset")
    source = str(start)
    store = Path(source).suffix.lower() == ".zarr" and Path(source).is_dir()  # a zarr store
    if not (Path(source).is_file() or store):
        raise ValueError(f"{source}: no such file (the start state's file)")
    try:
        with xr.open_dataset(source, engine="zarr" if store else None) as ds:
            keep = [n for n in _STATE_NAMES + ("status",) if n in ds.variables]
            return _from_dataset(ds[keep].load(), point, source)
    except (OSError, ValueError) as exc:
        if str(exc).startswith(source):
            raise
        raise ValueError(f"{source}: cannot read a result file from it ({exc})") from None


def _from_dataset(ds: xr.Dataset, point: dict | None, source: str) -> State:
    absent = [n for n in _STATE_NAMES if n not in ds.variables]
    if absent:
        raise ValueError(f"{source}: holds no saved final state (no {absent[0]}); single-run "
                         "results of this version save one, sweep results with [output] "
                         "save_state = true (and every continuation sweep)")
    ds = _select(ds, point, source)
    if "status" in ds and int(ds["status"]) != 0:
        raise ValueError(f"{source}: its run did not end ok (status "
                         f"{int(ds['status'])}); a diverged state cannot be continued")
    # a sweep result pads the states of its smaller points with NaN (sweep.states)
    y = _unpadded(np.stack([ds[name].values for name, _, _ in NODE_VARS])).ravel()
    hist = _unpadded(np.stack([ds[name].values for name, _, _, _ in RING_VARS]))
    meta = np.array([float(ds["state_history_front_angle"]),
                     float(ds["state_history_front_index"]),
                     float(ds["state_history_angle_step"])])
    m = hist.shape[1]
    if not m or m & (m - 1) or not np.all(np.isfinite(y)):
        raise ValueError(f"{source}: the saved state is damaged (ring size {m} not a power "
                         "of two, or non-finite node values)")
    return State(np.ascontiguousarray(y), np.ascontiguousarray(hist), meta,
                 float(ds["state_time"]), float(ds["state_time_origin"]),
                 int(ds["state_step"]), float(ds["state_dt"]), source)


def _unpadded(block: np.ndarray) -> np.ndarray:
    """``block`` (rows, n) as float64 without its trailing all-NaN columns."""
    block = np.asarray(block, np.float64)
    filled = np.flatnonzero(~np.isnan(block).all(axis=0))
    return block[:, :filled[-1] + 1 if filled.size else 0]


def check_compatible(state: State, n_nodes: int, span: float) -> None:
    """Raise ValueError naming the file if ``state`` cannot start a run of an ``n_nodes``
    string whose delay history must span ``span`` radians."""
    if state.n_nodes != n_nodes:
        raise ValueError(f"{state.source}: the saved state is of a string of {state.n_nodes} "
                         f"nodes, this run's string has {n_nodes} nodes; a start state must "
                         "come from the same string")
    have = state.hist.shape[1] * state.meta[2]
    if have < span:
        raise ValueError(f"{state.source}: the saved delay history spans {have:.4g} rad, this "
                         f"run needs {span:.4g} rad (delay_rule, deepest_cut_passes, "
                         "history_sectors); start from a run with the same history settings")


def continued_time(state: State, dt: float) -> tuple[float, int]:
    """``(t0, step0)`` of a run that starts from ``state`` with step ``dt``: the same step
    continues the integer step count (bit for bit the long run); another starts a new count
    at the saved time."""
    if dt == state.dt:
        return state.time_origin, state.step
    return state.time, 0


def steps_between(t0: float, step0: int, dt: float, t: float) -> int:
    """Steps from step ``step0`` to the first step at or after ``t`` [s] (0 if before)."""
    return max(0, math.ceil((t - t0) / dt - 1e-9) - step0)
