"""The sweep's convergence audit (``[output] audit_points = n``): after the points are on disk,
``n`` ok points spread evenly over the grid are rerun in the driver at half their step, and the
largest relative change of each summary the sweep's step is judged by (its
``solver.accuracy_summaries``, default all of ``model.accuracy.ACCURACY_SUMMARIES``) over them
is stored as attributes of the results and said on stderr. A change near the tolerance, or far above the
error the step was meant to have, says the sweep's step is not converged there.

Attributes: ``convergence_audit`` (a sentence: points, steps, the largest change and where),
``convergence_audit_max_change`` (relative, 1) and ``convergence_audit_<summary>`` (relative,
1) for each judged summary. Costs about twice the run time of the audited points.
"""
from __future__ import annotations

import dataclasses
import sys

import numpy as np

from cpd_sweep.model.accuracy import floors, judged, relative_error
from cpd_sweep.model.solver import Output
from cpd_sweep.sweep.records import PointStatus
from cpd_sweep.sweep.tasks import _point_record

AUDIT_MAX = 100  # output.audit_points allowed [0, AUDIT_MAX]


def audit_count(value) -> int:
    """``output.audit_points`` checked: a whole number in [0, AUDIT_MAX], else ValueError."""
    if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value <= AUDIT_MAX:
        raise ValueError(f"output.audit_points = {value!r}: must be a whole number of points "
                         f"to rerun at dt/2, allowed [0, {AUDIT_MAX}]")
    return value


def audit_indices(records: dict, n: int) -> list:
    """Up to ``n`` grid indices of ok points, evenly spread over their sorted indices."""
    ok = sorted(i for i, r in records.items() if r.status == PointStatus.ok)
    if not ok or n <= 0:
        return []
    picks = np.unique(np.linspace(0, len(ok) - 1, min(n, len(ok))).round().astype(int))
    return [ok[k] for k in picks]


def rerun_change(sweep, index: int, record) -> np.ndarray:
    """Relative change of each summary the sweep judges (``solver.accuracy_summaries``) of
    point ``index`` rerun at ``record.dt / 2``."""
    names = sweep.solver.accuracy_summaries
    solver = dataclasses.replace(sweep.solver, dt=record.dt / 2)
    # the sweep's own point runner: a rerun that raises is a failed record, not an exception
    # that would lose the finished results
    rerun = _point_record(index, sweep.grid.overrides(index), sweep.preset, solver,
                          Output(stride=0), (), sweep.start)
    if rerun.status != PointStatus.ok:
        return np.full(len(names), np.inf)
    return relative_error(judged(rerun.summary, names), judged(record.summary, names),
                          floors(names))


def audit(sweep, records: dict, quiet: bool = False) -> dict:
    """The audit's attributes for the results of ``sweep`` (records: index -> PointRecord);
    empty without ``audit_points``."""
    picks = audit_indices(records, sweep.output.audit_points)
    if not picks:
        return {}
    names = sweep.solver.accuracy_summaries
    changes = np.array([rerun_change(sweep, i, records[i]) for i in picks])
    worst = changes.max(axis=0)
    k = int(np.argmax(worst))
    where = picks[int(np.argmax(changes[:, k]))]
    steps = sorted({float(records[i].dt) for i in picks})
    text = (f"{len(picks)} points rerun at dt/2 (dt {', '.join(f'{s:.3g}' for s in steps)} s): "
            f"largest relative summary change {worst[k]:.2g} ({names[k]} at "
            f"{sweep.grid.describe(where)}); points {', '.join(map(str, picks))}")
    if not quiet:
        print(f"{sweep.name}: convergence audit: {text}", file=sys.stderr, flush=True)
    attrs = {"convergence_audit": text, "convergence_audit_max_change": float(worst[k])}
    attrs.update({f"convergence_audit_{name}": float(v)
                  for name, v in zip(names, worst)})
    return attrs
