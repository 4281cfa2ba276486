"""The Python sweep API (cpd_sweep.run_grid): the same Sweep, the same numbers and the same
errors as the equivalent sweep file, results in memory or in a resumable file."""
import numpy as np
import pytest
import xarray as xr
from test_sweep_files import TINY

import cpd_sweep
from cpd_sweep.model.outputs import TRACE_NAMES
from cpd_sweep.model.solver import Solver
from cpd_sweep.sweep.api import argument_path, make_sweep
from cpd_sweep.sweep.engine import execute
from cpd_sweep.sweep.store import Journal, header_for, journal_path
from cpd_sweep.sweep.sweepfile import parse_sweep
from cpd_sweep.sweep.tasks import run_chunk

# TINY (tests/sweep/test_sweep_files.py) as Python arguments
TINY_ARGS = dict(
    axes={"axial_impact_amplitude": np.array([5e3, 0.0]),
          "mode": {"labels": ["none", "cpd"], "torsional_impact_amplitude": [0.0, 1000.0],
                   "impact_frequency": (20.0, 30.0)}},
    params={"element_length": 200.0, "initial_bit_rotary_speed_perturbation": 0.5},
    preset="hard", solver=Solver(dt=2e-4, t_end=0.3, t_transient=0.1),
    output={"traces": ["bit_rotary_speed", "weight_on_bit"], "stride": 25,
            "reference": {"mode": "none"}},
    scheduler="synchronous", name="tiny", description="tiny sweep for the tests")
# attributes that say which text and which run made the file: they must differ
RUN_ATTRS = {"sweep_toml", "sweep_sha256", "created", "history"}


def points(sweep):
    return [sweep.grid.overrides(i) for i in range(sweep.grid.size)]


def test_a_call_makes_the_same_sweep_as_the_file():
    api, file = make_sweep(**TINY_ARGS), parse_sweep(TINY)
    assert api.grid.dims == file.grid.dims and points(api) == points(file)
    assert (api.solver, api.output, api.compute, api.preset, api.name) == \
        (file.solver, file.output, file.compute, file.preset, file.name)
    # its sweep_toml is a sweep file that stands for the call (it runs again as a file)
    again = parse_sweep(api.text)
    assert points(again) == points(api) and again.sha256 == api.sha256
    assert make_sweep(**TINY_ARGS).sha256 == api.sha256 != file.sha256  # deterministic
    # floats go to the text exactly (repr), whatever their digits
    odd = make_sweep(**dict(TINY_ARGS, axes={"feed_velocity": np.linspace(1e-3, 2e-3, 7)},
                            output={},
                            params={"element_length": 200.0 / 3}))
    assert points(parse_sweep(odd.text)) == points(odd)


def test_run_grid_and_the_file_give_identical_datasets(tmp_path):
    from_file = execute(parse_sweep(TINY), tmp_path / "f.nc", quiet=True).dataset
    from_call = cpd_sweep.run_grid(**TINY_ARGS, quiet=True)  # out=None: in memory
    xr.testing.assert_identical(from_call.drop_attrs(deep=False),
                                from_file.drop_attrs(deep=False))
    same = set(from_file.attrs) - RUN_ATTRS
    assert {k: from_call.attrs[k] for k in same} == {k: from_file.attrs[k] for k in same}
    assert from_call.attrs["sweep_toml"] != from_file.attrs["sweep_toml"]
    assert from_call.attrs["sweep_sha256"] != from_file.attrs["sweep_sha256"]
    assert set(from_call.attrs) == set(from_file.attrs)
    assert list(tmp_path.iterdir()) == [tmp_path / "f.nc"]
    # with out=: the same numbers in the file
    out = tmp_path / "call.nc"
    cpd_sweep.run_grid(**TINY_ARGS, out=out, quiet=True)
    xr.testing.assert_identical(xr.load_dataset(out).drop_attrs(deep=False),
                                xr.load_dataset(tmp_path / "f.nc").drop_attrs(deep=False))


def test_an_interrupted_call_resumes_from_its_journal(tmp_path):
    out = tmp_path / "r.nc"
    sweep = make_sweep(**TINY_ARGS)
    journal = Journal.create(journal_path(out), header_for(sweep))  # two points on disk
    journal.add(run_chunk([(i, sweep.grid.overrides(i)) for i in (0, 3)], sweep.preset,
                          sweep.solver, sweep.output.kernel_output,
                          tuple(TRACE_NAMES.index(n) for n in sweep.output.traces)))
    journal.close()
    with pytest.raises(ValueError, match="--resume"):
        cpd_sweep.run_grid(**TINY_ARGS, out=out, quiet=True)
    resumed = cpd_sweep.run_grid(**TINY_ARGS, out=out, resume=True, quiet=True)
    assert "2 of 4 points on disk, 2 to compute" in resumed.attrs["history"]
    whole = cpd_sweep.run_grid(**TINY_ARGS, quiet=True)
    xr.testing.assert_identical(resumed.drop_attrs(deep=False), whole.drop_attrs(deep=False))


def tiny(**changes):
    args = {k: (dict(v) if isinstance(v, dict) else v) for k, v in TINY_ARGS.items()}
    for key, value in changes.items():
        table, _, sub = key.partition("__")
        if sub:
            args[table][sub] = value
        else:
            args[table] = value
    return args


@pytest.mark.parametrize("changes, start", [
    ({"axes__impact_force_kN": [1.0]}, "axes['impact_force_kN']: unknown parameter"),
    ({"axes__pipe_length": [400.0, 25000.0]},
     "axes['pipe_length'][1] = 25000.0: out of range, allowed (0, 20000] m"),
    ({"axes__mode": {"labels": ["a", "b"], "impact_frequncy": [1.0, 2.0]}},
     "axes['mode']['impact_frequncy']: unknown key (did you mean 'impact_frequency'?)"),
    ({"axes__mode": {"labels": ["a", "b"], "impact_frequency": [1.0]}},
     "axes['mode']['impact_frequency']: has 1 values"),
    ({"axes__feed_velocity": {"start": 0.0, "stop": float("inf"), "num": 3}},
     "axes['feed_velocity']['stop'] = inf: must be a finite number"),
    ({"params__impact_frequency": 5.0},
     "axes['mode']['impact_frequency']: impact_frequency is already set by "
     "params['impact_frequency']"),
    ({"params__bit_radius": "big"}, "params['bit_radius'] = 'big': must be a number"),
    ({"output__strid": 3}, "output['strid']: unknown key (did you mean 'stride'?)"),
    ({"output__reference": {"mode": "off"}},
     "output['reference']['mode'] = 'off': not a value of the axis"),
    ({"solver": {"dt": "auto"}}, "output['traces']: needs a fixed solver['dt']"),
    ({"solver": {"dtt": 1e-4}}, "solver['dtt']: unknown key"),
    ({"preset": "harder"}, "preset = 'harder': unknown preset (did you mean 'hard'?)"),
    ({"scheduler": "gpu"}, "scheduler = 'gpu': must be one of distributed"),
    ({"workers": 0}, "workers = 0: must be a whole number >= 1"),
    ({"name": "a b"}, "name = 'a b': letters, digits"),
    ({"params": 5}, "params = 5: must be a table"),
    ({"output": [1]}, "output = [1]: must be a table"),
])
def test_bad_arguments_name_the_argument(changes, start):
    with pytest.raises(ValueError) as err:
        make_sweep(**tiny(**changes))
    assert str(err.value).startswith(start), str(err.value)


def test_file_key_paths_become_argument_paths():
    assert argument_path("axes.x.y[2] = 1: bad; set by params.z (at grid point q = 1)") == \
        "axes['x']['y'][2] = 1: bad; set by params['z'] (at grid point q = 1)"
    assert argument_path("sweep.preset = 'x': see cpd_sweep/model/params.py and "
                         "cpd_sweep.sweep.axes") == \
        "preset = 'x': see cpd_sweep/model/params.py and cpd_sweep.sweep.axes"
    assert argument_path("compute.chunk_size = 0: ...") == "chunk_size = 0: ..."


def test_resume_without_out_is_refused():
    with pytest.raises(ValueError, match="need out="):
        cpd_sweep.run_grid(**TINY_ARGS, resume=True)
