"""Restart from a saved state (issue 11, item 2): a run continued from its own final state is
the one long run, bit for bit (==, not approx), through stick-slip and a wrapped history ring;
a state of another string is refused naming the file and both node counts."""
import numpy as np
import pytest
import xarray as xr

from cpd_sweep.config import load_case, merged_params
from cpd_sweep.io import write_netcdf
from cpd_sweep.model.point import run_point
from cpd_sweep.model.solver import Output, Solver
from cpd_sweep.model.state import read_state
from cpd_sweep.physics.layout import TRACE_NAMES
from cpd_sweep.run import run_case, simulate

pytestmark = pytest.mark.needs_jit  # minutes in pure Python (NUMBA_DISABLE_JIT)
DT, STRIDE = 1e-4, 10
# the paper preset from rest sticks (70 % of the first second, turning backwards, off bottom
# 30 %), so every switch of the law fires; the CPD tool comes on at 0.8 s over a 0.2 s ramp, so
# a wrong time continuation changes the impact phase
PAPER_REST = {"initial_state": "rest", "axial_impact_amplitude": 5e3,
              "torsional_impact_amplitude": 1e3, "impact_start_time": 0.8,
              "impact_ramp_time": 0.2}
SPLITS = (0.5, 1.5, 2.0)  # stuck at 0.5 s; the ring has wrapped many times by 1.5 s


def _params(**extra):
    return merged_params("paper", dict(PAPER_REST, **extra))


def _traces(ds):
    return np.stack([ds["time"].values] + [ds[n].values for n in TRACE_NAMES[1:]])


@pytest.fixture(scope="module")
def long_run():
    return simulate(_params(), Solver(dt=DT, t_end=SPLITS[-1]), Output(stride=STRIDE))


@pytest.fixture(scope="module")
def pieces(tmp_path_factory):
    """The same run in three pieces, each started from the previous piece's result file."""
    folder = tmp_path_factory.mktemp("restart")
    out, previous = [], None
    for i, t_end in enumerate(SPLITS):
        ds = simulate(_params(), Solver(dt=DT, t_end=t_end), Output(stride=STRIDE),
                      initial=previous)
        previous = write_netcdf(ds, folder / f"piece{i}.nc")
        out.append(ds)
    return out


def test_restart_continues_the_long_run_bit_for_bit(long_run, pieces):
    first = pieces[0]
    w = first["bit_rotary_speed"].values
    assert np.mean(np.abs(w) < 0.1) > 0.5 and w.min() < 0  # stuck, and turned backwards
    assert int(pieces[1]["state_history_front_index"]) > 2 * pieces[1].sizes["history_slot"]
    # each piece's samples are the long run's at the same instants; the first sample of a
    # piece repeats the last of the one before (the saved state)
    joined = np.concatenate([_traces(first)] + [_traces(p)[:, 1:] for p in pieces[1:]], axis=1)
    assert joined.shape == _traces(long_run).shape
    assert np.array_equal(joined, _traces(long_run))
    for name in [v for v in long_run.data_vars if v.startswith("state_")]:
        assert np.array_equal(pieces[-1][name].values, long_run[name].values), name
    assert float(pieces[1]["time"][0]) == SPLITS[0]
    assert pieces[1].attrs["initial_state_source"].startswith("file ")


def test_saved_state_round_trips_through_netcdf(tmp_path, long_run):
    path = write_netcdf(long_run, tmp_path / "x.nc")
    back, mine = read_state(path), read_state(long_run)
    for name in ("y", "hist", "meta"):
        assert np.array_equal(getattr(back, name), getattr(mine, name))
    assert (back.time, back.step, back.dt) == (mine.time, mine.step, mine.dt) == \
        (SPLITS[-1], round(SPLITS[-1] / DT), DT)


def test_case_file_starts_from_a_file(tmp_path, pieces, long_run):
    first = write_netcdf(pieces[1], tmp_path / "first.nc")
    case = tmp_path / "next.toml"
    params = "\n".join(f"{k} = {v!r}".replace("'", '"') for k, v in PAPER_REST.items()
                       if k != "initial_state")
    case.write_text(f'[case]\npreset = "paper"\n[params]\n{params}\n[solver]\ndt = {DT}\n'
                    f't_end = {SPLITS[-1]}\n[output]\nstride = {STRIDE}\n'
                    f'[initial]\nfrom_file = "{first}"\n')
    assert load_case(case).params.initial_state == "file"
    ds = run_case(case, tmp_path / "next.nc")
    n = ds.sizes["time"]
    assert np.array_equal(_traces(ds), _traces(long_run)[:, -n:])


def test_another_string_is_refused(tmp_path, pieces):
    path = write_netcdf(pieces[0], tmp_path / "eighty_one.nc")
    p = _params(element_length=50.0, initial_state="file")  # 41 nodes
    with pytest.raises(ValueError, match=r"eighty_one\.nc.*81 nodes.*41 nodes"):
        run_point(p, Solver(dt=DT, t_end=1.0), Output(stride=0), read_state(path))


def test_bad_starts_are_refused(tmp_path, pieces):
    path = write_netcdf(pieces[0], tmp_path / "half.nc")
    with pytest.raises(ValueError, match=r"solver.t_end = 0.4 s: must be after .* 0.5 s"):
        simulate(_params(), Solver(dt=DT, t_end=0.4), initial=path)
    with pytest.raises(ValueError, match="initial_state = \"file\""):
        run_point(_params(initial_state="file"), Solver(dt=DT, t_end=1.0))
    bare = tmp_path / "bare.nc"
    pieces[0][["bit_rotary_speed"]].to_netcdf(bare)
    with pytest.raises(ValueError, match="bare.nc: holds no saved final state"):
        read_state(bare)
    with pytest.raises(ValueError, match="nowhere.nc: no such file"):
        read_state(tmp_path / "nowhere.nc")
    case = tmp_path / "c.toml"
    case.write_text('[params]\ninitial_state = "rest"\n[initial]\nfrom_file = "x.nc"\n')
    with pytest.raises(ValueError, match="give one start"):
        load_case(case)
    case.write_text('[params]\ninitial_state = "file"\n')
    with pytest.raises(ValueError, match=r"name the file in \[initial\] from_file"):
        load_case(case)


def test_point_selects_one_state_of_several(pieces):
    states = [p.drop_dims("time") for p in pieces[:2]]
    stacked = xr.concat(states, dim=xr.DataArray([0.0, 1.0], dims="trial", name="trial"))
    state = read_state(stacked, {"trial": 1.0})
    assert state.time == SPLITS[1]
    with pytest.raises(ValueError, match="name the point by trial"):
        read_state(stacked)
    with pytest.raises(ValueError, match="point.trial = 2.0: not a value"):
        read_state(stacked, {"trial": 2.0})


def test_another_step_continues_the_time_axis(pieces):
    """A restart at another dt cannot be the long run bit for bit, but it continues its time."""
    ds = simulate(_params(), Solver(dt=DT / 2, t_end=0.6), Output(stride=STRIDE),
                  initial=pieces[0])
    assert float(ds["time"][0]) == SPLITS[0] and float(ds["state_time"]) == pytest.approx(0.6)
    assert int(ds["status"]) == 0


def test_cli_refuses_another_string(tmp_path, pieces):
    import subprocess
    import sys
    path = write_netcdf(pieces[0], tmp_path / "eighty_one.nc")
    case = tmp_path / "coarse.toml"
    case.write_text(f'[case]\npreset = "paper"\n[params]\nelement_length = 50.0\n'
                    f'[solver]\nt_end = 1.0\n[initial]\nfrom_file = "{path}"\n')
    proc = subprocess.run([sys.executable, "-m", "cpd_sweep", "run", str(case)],
                          capture_output=True, text=True, cwd=tmp_path)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert "error:" in proc.stderr and "81 nodes" in proc.stderr and "41 nodes" in proc.stderr


def test_sweep_points_start_from_a_file(tmp_path, pieces):
    """Every point of a sweep with [initial] starts from the saved state: its summaries are
    those of the same restart run alone, bit for bit; an axis over initial_state mixes file
    and built starts."""
    from cpd_sweep.sweep.engine import execute
    from cpd_sweep.sweep.sweepfile import parse_sweep
    path = write_netcdf(pieces[0], tmp_path / "half.nc")
    params = "\n".join(f"{k} = {v!r}".replace("'", '"') for k, v in PAPER_REST.items()
                       if k not in ("initial_state", "torsional_impact_amplitude"))
    text = (f'[sweep]\nname = "from_file"\npreset = "paper"\n[params]\n{params}\n'
            f'[axes]\ntorsional_impact_amplitude = [0.0, 1000.0]\n'
            f'initial_state = ["file", "rest"]\n[solver]\ndt = {DT}\nt_end = 1.0\n'
            f'[initial]\nfrom_file = "{path}"\n')
    ds = execute(parse_sweep(text), tmp_path / "s.nc", scheduler="synchronous",
                 quiet=True).dataset
    for ft in (0.0, 1000.0):
        alone = simulate(_params(torsional_impact_amplitude=ft), Solver(dt=DT, t_end=1.0),
                         Output(stride=0), initial=path)
        fresh = simulate(_params(torsional_impact_amplitude=ft), Solver(dt=DT, t_end=1.0),
                         Output(stride=0))
        for var in ("S1", "Sa", "bit_speed_max", "penetration"):
            got = ds[var].sel(torsional_impact_amplitude=ft)
            assert got.sel(initial_state="file").values == alone[var].values, var
            assert got.sel(initial_state="rest").values == fresh[var].values, var
    with pytest.raises(ValueError, match=r"name the file in \[initial\] from_file"):
        parse_sweep('[params]\ninitial_state = "file"\n[axes]\nimpact_frequency = [10, 20]\n')
    with pytest.raises(ValueError, match="output.traces: a sweep started from"):
        parse_sweep(text + '[output]\ntraces = ["bit_rotary_speed"]\n')
