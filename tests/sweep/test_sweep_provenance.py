"""Every parameter of every point in the results file: a changed preset shows in the file, and
the file alone reruns a point bit for bit (no preset, no sweep file); version, commit, dirty."""
import subprocess
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from test_grid_api import TINY_ARGS

import cpd_sweep.config
from cpd_sweep.model.metrics import SUMMARY_NAMES
from cpd_sweep.model.outputs import TRACE_NAMES
from cpd_sweep.model.params import FIELDS
from cpd_sweep.model.point import run_point
from cpd_sweep.sweep.api import make_sweep, run_grid
from cpd_sweep.sweep.provenance import parameter_variables, point_inputs

ROOT = Path(__file__).resolve().parents[2]
HARD = cpd_sweep.config.preset_values("hard")


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    out = tmp_path_factory.mktemp("prov") / "tiny.nc"
    run_grid(**TINY_ARGS, out=out, quiet=True)
    return xr.load_dataset(out)


def test_fixed_parameters_are_variables_with_units_and_swept_ones_coordinates(written):
    ds = written
    fixed = ds.attrs["fixed_parameters"].split()
    swept = {"axial_impact_amplitude", "torsional_impact_amplitude", "impact_frequency"}
    assert set(fixed) == set(FIELDS) - swept
    assert swept <= set(ds.coords)
    assert ds.bit_radius.ndim == 0 and ds.bit_radius.attrs["units"] == "m"
    assert float(ds.bit_radius) == HARD.get("bit_radius", FIELDS["bit_radius"].default)
    assert float(ds.element_length) == 200.0  # from [params]
    assert str(ds.impact_waveform.values) == FIELDS["impact_waveform"].default
    assert ds.blade_count.dtype.kind == "i"


def test_a_changed_preset_value_shows_in_the_file(written, monkeypatch, tmp_path):
    changed = dict(HARD, intrinsic_specific_energy=1.25 * HARD["intrinsic_specific_energy"])
    real = cpd_sweep.config.preset_values
    monkeypatch.setattr(cpd_sweep.config, "preset_values",
                        lambda name, key="case.preset": changed if name == "hard"
                        else real(name, key))
    ds = run_grid(**TINY_ARGS, quiet=True)  # the same call, the same sweep_toml ...
    assert ds.attrs["sweep_toml"] == written.attrs["sweep_toml"]
    # ... but the file says what the points ran with
    assert float(ds.intrinsic_specific_energy) == changed["intrinsic_specific_energy"]
    assert float(written.intrinsic_specific_energy) == HARD["intrinsic_specific_energy"]
    assert not np.array_equal(ds.wob_mean.values, written.wob_mean.values)


def test_the_file_alone_reruns_a_point_bit_for_bit(written, monkeypatch):
    monkeypatch.setattr(cpd_sweep.config, "preset_values", None)  # no preset may be read
    for coords in ({"axial_impact_amplitude": 5e3, "mode": "cpd"},
                   {"axial_impact_amplitude": 0.0, "mode": "none"}):
        p, solver, output = point_inputs(written, **coords)
        r = run_point(p, solver, output)
        point = written.sel(coords)
        for k, name in enumerate(SUMMARY_NAMES):
            if name in written:
                np.testing.assert_array_equal(r.summary[k], point[name].values, err_msg=name)
        for name in ("bit_rotary_speed", "weight_on_bit"):
            np.testing.assert_array_equal(r.traces[TRACE_NAMES.index(name)].astype("float32"),
                                          point[name].values, err_msg=name)
        assert r.dt == float(point.dt) and r.n_steps == int(point.n_steps)
    with pytest.raises(ValueError, match="missing: mode"):
        point_inputs(written, axial_impact_amplitude=5e3)


def test_version_commit_and_dirty_flag(written):
    a = written.attrs
    assert a["cpd_sweep_version"] == cpd_sweep.__version__
    head = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "HEAD"], capture_output=True,
                          text=True)
    if head.returncode != 0:  # a copy outside a checkout (e.g. the mutation runs' copies)
        assert (a["git_commit"], a["git_dirty"]) == ("unknown", "unknown")
        return
    assert a["git_commit"] == head.stdout.strip()
    clean = subprocess.run(["git", "-C", str(ROOT), "diff", "--quiet", "HEAD"]).returncode == 0
    assert a["git_dirty"] == ("false" if clean else "true")


def test_sections_are_kept_as_json_without_the_geometry_shortcuts():
    sections = [{"length": 900.0, "outer_diameter": 0.127, "inner_diameter": 0.1},
                {"length": 100.0, "outer_diameter": 0.2, "inner_diameter": 0.07}]
    args = dict(TINY_ARGS, params={"sections": sections, "element_length": 200.0},
                preset=None)
    got = parameter_variables(make_sweep(**args))
    assert "pipe_length" not in got and "collar_outer_diameter" not in got
    assert got["sections"][1] == '[{"length": 900.0, "outer_diameter": 0.127, ' \
        '"inner_diameter": 0.1}, {"length": 100.0, "outer_diameter": 0.2, ' \
        '"inner_diameter": 0.07}]'


OID = "9014bef9e96d49caf33b13b796470162802f516c"
ENTRY = f"1 .M N... 100644 100644 100644 {OID[:40]} {OID[:40]} src/a.py"


@pytest.mark.parametrize("text, expected", [
    ("# branch.oid (initial)\n# branch.head master\n", ("unknown", "false")),
    ("# branch.oid (initial)\n# branch.head master\n1 A. N... 000000 100644 100644 "
     f"{'0' * 40} {OID} a.py\n", ("unknown", "true")),
    (f"# branch.oid {OID}\n# branch.head (detached)\n", (OID, "false")),
    (f"# branch.oid {OID}\n# branch.head main\n# branch.upstream origin/main\n"
     "# branch.ab +1 -0\n", (OID, "false")),  # clean
    (f"# branch.oid {OID}\n# branch.head main\n{ENTRY}\n", (OID, "true")),  # modified
    (f"# branch.oid {OID}\n# branch.head main\n2 R. N... 100644 100644 100644 {OID} {OID} "
     "R100 b.py\ta.py\n", (OID, "true")),  # renamed
    (f"# branch.oid {OID}\n# branch.head main\n? notes.txt\n! build/\n", (OID, "false")),
    ("", ("unknown", "false")),
])
def test_git_status_parse(text, expected):
    """The commit and dirty flag read from ``git status --porcelain=v2 --branch`` texts (as
    git 2.x prints them): before the first commit, detached HEAD, clean, a modified or
    renamed tracked file, untracked or ignored files only (not changes of the source)."""
    from cpd_sweep.model.dataset import parse_status
    assert parse_status(text) == expected
