"""Continuation sweeps: each point along the named axis starts from the previous point's final
state. A line equals the chain of ``run_point`` calls done by hand, bit for bit, on every
scheduler, worker count and chunk size and after an interruption; the saved states start other
runs; bad [continuation] tables are refused naming the key."""
import dataclasses

import numpy as np
import pytest
import xarray as xr
from test_sweep_files import edit
from test_sweep_resume import kill_mid_run

from cpd_sweep.config import merged_params
from cpd_sweep.model.metrics import SUMMARY_NAMES
from cpd_sweep.model.outputs import TRACE_NAMES
from cpd_sweep.model.point import run_point
from cpd_sweep.model.solver import Output, Solver
from cpd_sweep.model.state import read_state
from cpd_sweep.run import simulate
from cpd_sweep.sweep.continuation import lines, run_segment
from cpd_sweep.sweep.engine import execute
from cpd_sweep.sweep.store import Journal, header_for, journal_path
from cpd_sweep.sweep.sweepfile import parse_sweep

# 3 Fa x 2 Ft x up / down = 4 lines of 3 points; 11-node string, 0.3 s per point at dt 2e-4.
# From rest the bit sticks within the first point, so each point's start matters.
CONT = """
[sweep]
name = "cont"
preset = "hard"
[params]
element_length = 200.0
initial_state = "rest"
impact_frequency = 20.0
[axes]
axial_impact_amplitude = [5e3, 0.0, 2.5e3]
torsional_impact_amplitude = [0.0, 1000.0]
[continuation]
axis = "axial_impact_amplitude"
direction = "both"
[solver]
dt = 2e-4
t_end = 0.3
t_transient = 0.1
[compute]
scheduler = "synchronous"
"""
SOLVER = Solver(dt=2e-4, t_end=0.3, t_transient=0.1)
FA = (0.0, 2.5e3, 5e3)


def data_only(ds):
    return ds.drop_attrs(deep=False)


def by_hand(fas, ft, solver=SOLVER):
    """The chain of run_point calls a continuation line stands for: the first point from rest,
    each later one from the previous final state, ``t_end`` and ``t_transient`` counted from
    the point's start."""
    results, state = [], None
    for fa in fas:
        over = {"element_length": 200.0, "impact_frequency": 20.0,
                "axial_impact_amplitude": fa, "torsional_impact_amplitude": ft,
                "initial_state": "rest" if state is None else "file"}
        t0 = 0.0 if state is None else state.time
        s = dataclasses.replace(solver, t_end=t0 + solver.t_end,
                                t_transient=t0 + solver.t_transient)
        r = run_point(merged_params("hard", over), s, Output(stride=0), state)
        results.append(r)
        state = r.final_state
    return results


def assert_point_is(ds, where, r):
    """Every summary and the saved final state of grid point ``where`` equal run ``r``'s."""
    point = ds.sel(where)
    assert int(point.status) == 0
    for k, name in enumerate(SUMMARY_NAMES):
        np.testing.assert_array_equal(point[name].values, r.summary[k], err_msg=name)
    s = read_state(ds, where)
    np.testing.assert_array_equal(s.y, r.final_state.y)
    np.testing.assert_array_equal(s.hist, r.final_state.hist)
    np.testing.assert_array_equal(s.meta, r.final_state.meta)
    assert (s.time, s.step, s.dt) == (r.final_state.time, r.final_state.step,
                                      r.final_state.dt)


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    out = tmp_path_factory.mktemp("cont") / "cont.nc"
    execute(parse_sweep(CONT), out, scheduler="synchronous", chunk_size=1, quiet=True)
    return out, xr.load_dataset(out)


def test_a_line_is_the_chain_of_run_point_calls_bit_for_bit(reference):
    ds = reference[1]
    assert ds.direction.values.tolist() == ["up", "down"]
    assert ds.status.dims == ("axial_impact_amplitude", "torsional_impact_amplitude",
                              "direction")
    for ft in (0.0, 1000.0):
        for direction, fas in (("up", FA), ("down", FA[::-1])):
            for fa, r in zip(fas, by_hand(fas, ft)):
                assert_point_is(ds, {"axial_impact_amplitude": fa, "direction": direction,
                                     "torsional_impact_amplitude": ft}, r)
    # the continued time axis: the third point of a line ends at 3 x 0.3 s
    assert ds.state_step.sel(axial_impact_amplitude=5e3, direction="up").values.tolist() \
        == [4500, 4500]
    # and the start matters: Fa = 5 kN reached from below differs from 5 kN from rest
    up, down = (ds.S1.sel(axial_impact_amplitude=5e3, direction=d) for d in ("up", "down"))
    assert not np.array_equal(up.values, down.values)


def test_down_runs_the_axis_in_reverse_and_both_holds_up_and_down(reference, tmp_path):
    down = parse_sweep(edit(CONT, 'direction = "both"', 'direction = "down"'))
    assert down.grid.dims == ("axial_impact_amplitude", "torsional_impact_amplitude")
    assert lines(down.grid, down.continuation) == [[4, 2, 0], [5, 3, 1]]  # 5 kN first
    up = parse_sweep(edit(CONT, 'direction = "both"', 'direction = "up"'))
    assert lines(up.grid, up.continuation) == [[0, 2, 4], [1, 3, 5]]
    execute(down, tmp_path / "down.nc", quiet=True)
    alone = xr.load_dataset(tmp_path / "down.nc")
    both = reference[1].sel(direction="down", drop=True)
    for name in ("S1", "stick_fraction", "state_angle", "state_history_time", "status"):
        xr.testing.assert_identical(alone[name], both[name])


@pytest.mark.parametrize("scheduler, workers, chunk", [
    ("synchronous", 1, "auto"), ("threads", 2, 1), ("threads", 1, 2),
    ("distributed", 1, 2), ("distributed", 2, 1)])
def test_every_scheduler_worker_count_and_chunk_size_gives_identical_results(
        reference, tmp_path, scheduler, workers, chunk):
    out = tmp_path / "cont.nc"
    execute(parse_sweep(CONT), out, scheduler=scheduler, workers=workers, chunk_size=chunk,
            quiet=True)
    xr.testing.assert_identical(data_only(xr.load_dataset(out)), data_only(reference[1]))


def interrupt(tmp_path, keep: dict, tamper=None):
    """The sweep file and a journal holding the first ``keep[line]`` points of some lines, as
    a kill mid-run leaves it (records made by the task itself); ``tamper`` edits the last
    kept record of line 0."""
    f, out = tmp_path / "cont.toml", tmp_path / "cont.nc"
    f.write_text(CONT)
    s = parse_sweep(CONT, str(f))
    j = Journal.create(journal_path(out), header_for(s))
    j.event("run: test (killed mid-line)")
    for n, line in enumerate(lines(s.grid, s.continuation)):
        if keep.get(n):
            pts = [(i, s.grid.overrides(i), "") for i in line[:keep[n]]]
            recs = run_segment(pts, None, s.preset, s.solver, s.output.kernel_output, ())
            if tamper and n == 0:
                tamper(recs[-1])
            j.add(recs)
    j.close()
    return f, out


def test_a_resumed_continuation_sweep_equals_an_uninterrupted_one(reference, tmp_path):
    f, out = interrupt(tmp_path, {0: 2, 1: 1, 3: 3})
    run = execute(f, out, resume=True, quiet=True)
    assert (run.n_on_disk_before, run.n_computed) == (6, 6)
    xr.testing.assert_identical(data_only(xr.load_dataset(out)), data_only(reference[1]))


def test_the_resumed_line_continues_from_the_state_in_the_journal(reference, tmp_path):
    def nudge(record):  # a different saved state: the line's rest must change with it
        record.state.y[-1] += 1e-3
    f, out = interrupt(tmp_path, {0: 2}, nudge)
    execute(f, out, resume=True, quiet=True)
    ds, ref = xr.load_dataset(out), reference[1]
    last = {"axial_impact_amplitude": 5e3, "torsional_impact_amplitude": 0.0,
            "direction": "up"}
    assert ds.S1.sel(last) != ref.S1.sel(last)
    others = {"torsional_impact_amplitude": 1000.0}
    xr.testing.assert_identical(ds.S1.sel(others), ref.S1.sel(others))


def test_a_case_started_from_a_point_of_a_sweep_result_continues_it(reference):
    out, ds = reference
    where = {"axial_impact_amplitude": 2.5e3, "torsional_impact_amplitude": 1000.0,
             "direction": "down"}
    mid = by_hand((5e3, 2.5e3), 1000.0)[-1].final_state
    solver = Solver(dt=2e-4, t_end=mid.time + 0.2, t_transient=mid.time + 0.05)
    p = {"element_length": 200.0, "impact_frequency": 20.0, "axial_impact_amplitude": 0.0,
         "torsional_impact_amplitude": 500.0}
    got = simulate(merged_params("hard", p), solver, Output(stride=50), initial=out,
                   initial_point=where)
    want = run_point(merged_params("hard", dict(p, initial_state="file")), solver,
                     Output(stride=50), mid)
    np.testing.assert_array_equal(got.bit_rotary_speed.values, want.traces[TRACE_NAMES.index("bit_rotary_speed")])
    np.testing.assert_array_equal(got.state_angle.values, want.final_state.y[22:33])


def test_states_of_points_of_different_sizes_are_padded_and_read_back(tmp_path):
    text = edit(edit(CONT, """[continuation]
axis = "axial_impact_amplitude"
direction = "both"
""", "[output]\nsave_state = true\n"), "torsional_impact_amplitude = [0.0, 1000.0]",
                "pipe_length = [400.0, 800.0]")
    ds = execute(parse_sweep(text), tmp_path / "pad.nc", quiet=True).dataset
    assert ds.sizes["node"] == ds.n_nodes.values.max() > ds.n_nodes.values.min()
    for fa in FA:
        for length in (400.0, 800.0):
            p = {"element_length": 200.0, "impact_frequency": 20.0, "initial_state": "rest",
                 "axial_impact_amplitude": fa, "pipe_length": length}
            r = run_point(merged_params("hard", p), SOLVER, Output(stride=0))
            s = read_state(tmp_path / "pad.nc", {"axial_impact_amplitude": fa,
                                                 "pipe_length": length})
            np.testing.assert_array_equal(s.y, r.final_state.y)
            np.testing.assert_array_equal(s.hist, r.final_state.hist)


def test_a_failed_point_stops_its_line_with_the_reason(tmp_path):
    # a light bit at 2.5 kN: its step is above the RK4 limit, run_point refuses it
    text = edit(CONT, "axial_impact_amplitude = [5e3, 0.0, 2.5e3]",
                "axial_impact_amplitude = {values = [5e3, 0.0, 2.5e3], "
                "bit_mass = [100.0, 100.0, 0.01]}")
    ds = execute(parse_sweep(text), tmp_path / "f.nc", quiet=True).dataset
    up = ds.sel(direction="up", torsional_impact_amplitude=0.0)
    assert up.status.values.tolist() == [0, 2, 2]
    assert "stability limit" in str(up.message.values[1])
    msg = str(up.message.values[2])
    assert msg.startswith("not run: the point before it on its continuation line") \
        and "axial_impact_amplitude = 2500" in msg and "ended failed" in msg
    down = ds.sel(direction="down", torsional_impact_amplitude=0.0)
    assert down.status.values.tolist() == [2, 2, 0]
    assert "axial_impact_amplitude = 2500" in str(down.message.values[0])
    assert np.isnan(down.state_time.values[0]) and down.state_step.values[0] == -1


TABLE = '[continuation]\naxis = "axial_impact_amplitude"\ndirection = "both"\n'


@pytest.mark.parametrize("new, message", [
    ('[continuation]\naxis = "Fa"\n', "continuation.axis = 'Fa': must name an axis of [axes]"),
    ('[continuation]\naxis = "axial_impact_amplitude"\ndirection = "sideways"\n',
     "continuation.direction = 'sideways': must be one of up, down, both"),
    ('[continuation]\naxis = "axial_impact_amplitude"\nstep = 1\n',
     "continuation.step: unknown key"),
    (TABLE + "[output]\ntraces = [\"bit_rotary_speed\"]\n",
     "output.traces: a continuation sweep keeps summaries only"),
    (TABLE + "[output]\nsave_state = false\n",
     "output.save_state = false: a continuation sweep always saves"),
    ("[output]\nsave_state = 1\n", "output.save_state = 1: must be true or false"),
])
def test_bad_continuation_tables_are_refused_naming_the_key(new, message):
    with pytest.raises(ValueError) as err:
        parse_sweep(edit(CONT, TABLE, new))
    assert message in str(err.value)


@pytest.mark.parametrize("axis, along, message", [
    ("pipe_length = [400.0, 800.0]", "pipe_length", "its points have strings of 4 and 6 nodes"),
    ("blade_count = [4, 5]", "blade_count", "delay histories spanning"),
    ("initial_bit_rotary_speed_perturbation = [0.0, 0.5]",
     "initial_bit_rotary_speed_perturbation",
     "the axis sets initial_bit_rotary_speed_perturbation, which acts only at a built start"),
    ('[axes.direction]\nlabels = ["a", "b"]\ntorsional_impact_amplitude = [0.0, 1e3]',
     "axial_impact_amplitude", "axes.direction: the name is taken by continuation.direction"),
])
def test_axes_a_state_cannot_be_carried_along_are_refused(axis, along, message):
    text = edit(CONT, "torsional_impact_amplitude = [0.0, 1000.0]", axis)
    text = edit(text, 'axis = "axial_impact_amplitude"', f'axis = "{along}"')
    with pytest.raises(ValueError) as err:
        parse_sweep(text)
    assert message in str(err.value)


# 16 lines (8 Ft x up / down) of 25 points of about 3 ms each (41 nodes, 0.9 s per point): as test_sweep_resume's
# KILL sweep, long enough for the kill to land part-way.
KILL = edit(edit(edit(CONT, "element_length = 200.0", "element_length = 50.0"),
                 "axial_impact_amplitude = [5e3, 0.0, 2.5e3]\n"
                 "torsional_impact_amplitude = [0.0, 1000.0]",
                 "axial_impact_amplitude = {start = 0.0, stop = 5e3, num = 25}\n"
                 "torsional_impact_amplitude = {start = 0.0, stop = 1000.0, num = 8}"),
            "t_end = 0.3", "t_end = 0.9")


def test_a_killed_continuation_sweep_resumes_to_the_uninterrupted_result(tmp_path):
    import subprocess
    import sys

    from cpd_sweep.sweep.store import read_journal
    f, out = tmp_path / "kill.toml", tmp_path / "kill.nc"
    f.write_text(KILL)
    jpath = journal_path(out)
    cmd = [sys.executable, "-m", "cpd_sweep", str(f), "-o", str(out), "-q"]
    kill_mid_run(cmd + ["--scheduler", "synchronous", "--chunk-size", "1"], jpath, tmp_path)
    on_disk = read_journal(jpath)[2]
    assert 20 <= len(on_disk) < 400 and all(r.state is not None for r in on_disk.values())
    proc = subprocess.run(cmd + ["--resume", "--scheduler", "threads", "--chunk-size", "3"],
                          cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    straight = execute(parse_sweep(KILL), tmp_path / "straight.nc", quiet=True)
    xr.testing.assert_identical(data_only(xr.load_dataset(out)),
                                data_only(xr.load_dataset(straight.path)))


def test_the_dry_run_names_the_lines(tmp_path, capsys):
    from cpd_sweep import cli
    f = tmp_path / "cont.toml"
    f.write_text(CONT)
    assert cli.main([str(f), "--dry-run"]) == 0
    out = capsys.readouterr().out
    assert "grid: 12 points = axial_impact_amplitude 3 x torsional_impact_amplitude 2 x " \
           "direction 2" in out
    assert "continuation: along axial_impact_amplitude, both: 4 lines of 3 points" in out


def test_lines_started_from_a_file_run_t_end_from_the_saved_time(reference, tmp_path):
    out, ds = reference
    where = {"axial_impact_amplitude": 5e3, "torsional_impact_amplitude": 0.0,
             "direction": "up"}
    text = edit(edit(CONT, 'initial_state = "rest"\n', ""), "[solver]",
                f'[initial]\nfrom_file = "{out}"\npoint = {{axial_impact_amplitude = 5e3, '
                'torsional_impact_amplitude = 0.0, direction = "up"}\n[solver]')
    got = execute(parse_sweep(text), tmp_path / "f.nc", quiet=True).dataset
    start = read_state(out, where)
    assert start.time == 0.9
    state = start
    for fa in FA[::-1]:  # the down line at Ft = 1000 N m, by hand from the saved state
        s = dataclasses.replace(SOLVER, t_end=state.time + 0.3, t_transient=state.time + 0.1)
        p = {"element_length": 200.0, "impact_frequency": 20.0, "initial_state": "file",
             "axial_impact_amplitude": fa, "torsional_impact_amplitude": 1000.0}
        r = run_point(merged_params("hard", p), s, Output(stride=0), state)
        assert_point_is(got, {"axial_impact_amplitude": fa, "direction": "down",
                              "torsional_impact_amplitude": 1000.0}, r)
        state = r.final_state
    assert state.time == pytest.approx(1.8)
