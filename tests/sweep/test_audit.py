"""[output] audit_points (sweep/audit.py): the sampled points rerun at dt/2 and the largest
relative change of each judged summary stored as attributes, checked against reruns made here
with run_point directly."""
from types import SimpleNamespace

import numpy as np
import pytest
from test_sweep_files import TINY, edit

from cpd_sweep.config import merged_params
from cpd_sweep.model.accuracy import (ACCURACY_FLOORS, ACCURACY_SUMMARIES, judged,
                                      relative_error)
from cpd_sweep.model.metrics import SUMMARY_NAMES
from cpd_sweep.model.point import run_point
from cpd_sweep.model.solver import Output, Solver
from cpd_sweep.sweep.audit import audit_indices
from cpd_sweep.sweep.engine import execute
from cpd_sweep.sweep.records import PointStatus
from cpd_sweep.sweep.sweepfile import parse_sweep

AUDITED = edit(edit(TINY, 'traces = ["bit_rotary_speed", "weight_on_bit"]\n', ""),
               "stride = 25", "stride = 25\naudit_points = 2")


def test_the_audit_attributes_are_the_largest_change_at_half_the_step(tmp_path, capsys):
    sweep = parse_sweep(AUDITED)
    run = execute(sweep, tmp_path / "a.nc", scheduler="synchronous")
    attrs = run.dataset.attrs
    assert "2 points rerun at dt/2" in attrs["convergence_audit"]
    assert "convergence audit" in capsys.readouterr().err  # said in the progress output
    picks = [0, sweep.grid.size - 1]  # the two ends of the grid
    assert attrs["convergence_audit"].endswith(f"points {picks[0]}, {picks[1]}")
    changes = []
    for i in picks:
        p = merged_params(sweep.preset, sweep.grid.overrides(i), prefix="")
        base = run_point(p, Solver(dt=2e-4, t_end=0.3, t_transient=0.1), Output(stride=0))
        half = run_point(p, Solver(dt=1e-4, t_end=0.3, t_transient=0.1), Output(stride=0))
        changes.append(relative_error(judged(half.summary), judged(base.summary)))
    worst = np.max(changes, axis=0)
    for name, value in zip(ACCURACY_SUMMARIES, worst):
        assert attrs[f"convergence_audit_{name}"] == pytest.approx(value, rel=1e-12, abs=0)
    assert attrs["convergence_audit_max_change"] == pytest.approx(worst.max(), rel=1e-12)
    assert worst.max() > 0  # a real change, so the comparison above can fail


def test_the_audited_points_are_ok_points_spread_over_the_grid():
    records = {i: SimpleNamespace(status=PointStatus.failed if i in (0, 5) else PointStatus.ok)
               for i in range(9)}
    assert audit_indices(records, 3) == [1, 4, 8]
    assert audit_indices(records, 20) == [1, 2, 3, 4, 6, 7, 8]
    assert audit_indices(records, 0) == []


def test_no_audit_without_the_key(tmp_path):
    run = execute(parse_sweep(edit(AUDITED, "audit_points = 2", "")), tmp_path / "b.nc",
                  scheduler="synchronous", quiet=True)
    assert not any(k.startswith("convergence_audit") for k in run.dataset.attrs)


@pytest.mark.parametrize("bad", ["-1", "101", "2.5", "true", '"3"'])
def test_a_bad_audit_count_is_refused(bad):
    with pytest.raises(ValueError, match=r"output\.audit_points = .*allowed \[0, 100\]"):
        parse_sweep(edit(AUDITED, "audit_points = 2", f"audit_points = {bad}"))


def test_a_rerun_that_raises_loses_no_result(tmp_path, monkeypatch):
    # the audit runs after every point is on disk: a failing rerun is an infinite change in
    # the attributes, never an exception that would leave no results file
    from cpd_sweep.sweep import audit as audit_module
    from cpd_sweep.sweep import tasks
    real = tasks.run_point

    def fails_at_half_step(p, solver, *args):
        if isinstance(solver.dt, float) and solver.dt < 2e-4:  # not the warm-up's "stable"
            raise RuntimeError("rerun failed")
        return real(p, solver, *args)

    monkeypatch.setattr(tasks, "run_point", fails_at_half_step)
    monkeypatch.setattr(audit_module, "run_point", fails_at_half_step, raising=False)
    out = tmp_path / "a.nc"
    run = execute(parse_sweep(AUDITED), out, scheduler="synchronous", quiet=True)
    assert out.exists() and (run.dataset.status == PointStatus.ok).all()
    assert run.dataset.attrs["convergence_audit_max_change"] == np.inf


def test_the_audit_judges_the_sweeps_own_summaries(tmp_path):
    # solver.accuracy_summaries = ["S1", "rop"]: only those are judged, with their own floors
    text = edit(AUDITED, "t_transient = 0.1",
                't_transient = 0.1\naccuracy_summaries = ["S1", "rop"]')
    run = execute(parse_sweep(text), tmp_path / "s.nc", scheduler="synchronous", quiet=True)
    attrs = run.dataset.attrs
    judged_keys = {k for k in attrs if k.startswith("convergence_audit_")} - {
        "convergence_audit_max_change"}
    assert judged_keys == {"convergence_audit_S1", "convergence_audit_rop"}
    assert attrs["convergence_audit_max_change"] == max(attrs["convergence_audit_S1"],
                                                        attrs["convergence_audit_rop"])
    assert "(S1 at" in attrs["convergence_audit"] or "(rop at" in attrs["convergence_audit"]
    # each with its own floor: |rerun - record| / max(|record|, floor), worked out here from
    # runs made here (the picks: the grid's two ends)
    sweep = parse_sweep(text)
    for name in ("S1", "rop"):
        floor, k = ACCURACY_FLOORS[name], SUMMARY_NAMES.index(name)
        changes = []
        for i in (0, sweep.grid.size - 1):
            p = merged_params(sweep.preset, sweep.grid.overrides(i), prefix="")
            record, rerun = (run_point(p, Solver(dt=dt, t_end=0.3, t_transient=0.1),
                                       Output(stride=0)).summary[k] for dt in (2e-4, 1e-4))
            changes.append(abs(rerun - record) / max(abs(record), floor))
        assert attrs[f"convergence_audit_{name}"] == pytest.approx(max(changes), rel=1e-12)
        assert max(changes) > 0
