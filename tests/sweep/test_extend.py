"""Extending a result (--extend): new axis values compute only the new points, the old points
keep their values bit for bit, and the file equals a run of the extended grid from scratch
apart from its provenance, which records both runs."""
import json

import numpy as np
import pytest
import xarray as xr
from test_sweep_files import TINY, edit
from test_sweep_resume import data_only

from cpd_sweep import cli
from cpd_sweep.io import open_results
from cpd_sweep.sweep import engine
from cpd_sweep.sweep.sweepfile import parse_sweep

# the label axis mode gains a third label: 2 x 2 -> 2 x 3, two new points
MORE_MODES = edit(edit(edit(TINY, 'labels = ["none", "cpd"]', 'labels = ["none", "cpd", "fast"]'),
                       "torsional_impact_amplitude = [0.0, 1000.0]",
                       "torsional_impact_amplitude = [0.0, 1000.0, 500.0]"),
                  "impact_frequency = [20.0, 30.0]", "impact_frequency = [20.0, 30.0, 40.0]")
# the numeric axis gains a value in the middle (sorted): 2 x 2 -> 3 x 2
MORE_FA = edit(TINY, "axial_impact_amplitude = [5e3, 0.0]",
               "axial_impact_amplitude = [5e3, 0.0, 2.5e3]")


@pytest.fixture
def counted(monkeypatch):
    """The points the tasks compute (the synchronous scheduler runs them in this process)."""
    seen = []
    real = engine.run_chunk

    def counting(points, *args):
        seen.extend(i for i, _ in points)
        return real(points, *args)

    monkeypatch.setattr(engine, "run_chunk", counting)
    return seen


@pytest.mark.parametrize("suffix", [".nc", ".zarr"])
@pytest.mark.parametrize("text, new", [(MORE_MODES, {"mode": "fast"}),
                                       (MORE_FA, {"axial_impact_amplitude": 2500.0})])
def test_an_extended_result_computes_only_the_new_points(tmp_path, counted, suffix, text, new):
    out = tmp_path / f"tiny{suffix}"
    first = engine.execute(parse_sweep(TINY, "tiny.toml"), out, quiet=True)
    assert sorted(counted) == [0, 1, 2, 3]
    old = open_results(out)
    counted.clear()
    run = engine.execute(parse_sweep(text, "tiny.toml"), out, extend=True, quiet=True)
    assert run.n_computed == 2 and run.n_on_disk_before == 4 and len(counted) == 2
    ext = open_results(out)
    assert ext.status.shape == ((2, 3) if "mode" in new else (3, 2))
    (dim, value), = new.items()
    at = np.unravel_index(counted, ext.status.shape)[ext.status.dims.index(dim)]
    assert {ext[dim].values[k] for k in at} == {value}  # the computed ones are the new ones
    computed = ext.isel({dim: list(ext[dim].values).index(value)})
    assert int((computed.status == 0).sum()) == 2
    kept = ext.sel({dim: old[dim].values})  # the old points: their stored values, bit for bit
    xr.testing.assert_identical(data_only(kept.drop_vars(["rop_gain"])),
                                data_only(old.drop_vars(["rop_gain"])))
    scratch = engine.execute(parse_sweep(text, "tiny.toml"), tmp_path / f"scratch{suffix}",
                             quiet=True)
    xr.testing.assert_identical(data_only(ext), data_only(open_results(scratch.path)))
    # provenance: both runs
    assert ext.attrs["n_points"] == 6 and ext.attrs["sweep_toml"] == text
    earlier = json.loads(ext.attrs["extended_from"])
    assert [e["n_points"] for e in earlier] == [4] and earlier[0]["sweep_toml"] == TINY
    assert earlier[0]["sweep_sha256"] == first.dataset.attrs["sweep_sha256"]
    history = ext.attrs["history"].splitlines()
    assert history[:2] == old.attrs["history"].splitlines()
    assert "extend:" in history[2] and "4 of 6 points on disk, 2 to compute" in history[2]
    assert "finished: 2 points computed" in history[3] and len(history) == 4


def test_an_extension_that_changes_more_than_axis_values_is_refused(tmp_path, capsys):
    f, out = tmp_path / "tiny.toml", tmp_path / "tiny.nc"
    f.write_text(TINY)
    assert cli.main([str(f), "-o", str(out), "-q"]) == 0
    before = out.read_bytes()
    for text, words in ((edit(MORE_FA, "t_end = 0.3", "t_end = 0.4"), "[solver]"),
                        (edit(TINY, "[5e3, 0.0]", "[5e3, 1e3]"), "no longer has the value"),
                        (edit(MORE_FA, "element_length = 200.0", "element_length = 100.0"),
                         "other parameters")):
        f.write_text(text)
        assert cli.main([str(f), "-o", str(out), "--extend"]) == 2
        err = capsys.readouterr().err
        assert "--extend" in err and words in err, err
        assert out.read_bytes() == before


@pytest.mark.parametrize("suffix", [".nc", ".zarr"])
def test_an_interrupted_extension_resumes_with_its_provenance(tmp_path, monkeypatch, suffix):
    """An extension that stops after one of its 2 new points (as if killed) keeps the old
    result (NetCDF) and its journal; --resume computes the other point, and the file still
    records both runs."""
    out = tmp_path / f"tiny{suffix}"
    engine.execute(parse_sweep(TINY, "tiny.toml"), out, quiet=True)
    old_history = open_results(out).attrs["history"].splitlines()
    real = engine._fan_out

    def loses_chunks(chunks, *args, **kw):  # as if the scheduler dropped all but one task
        real(chunks[:1], *args, **kw)
    monkeypatch.setattr(engine, "_fan_out", loses_chunks)
    with pytest.raises(engine.IncompleteSweep, match="1 of 6 points"):
        engine.execute(parse_sweep(MORE_MODES, "tiny.toml"), out, extend=True, chunk_size=1,
                       quiet=True)
    if suffix == ".nc":
        assert open_results(out).sizes["mode"] == 2  # the old file, untouched
    monkeypatch.setattr(engine, "_fan_out", real)
    run = engine.execute(parse_sweep(MORE_MODES, "tiny.toml"), out, resume=True, quiet=True)
    assert run.n_on_disk_before == 5 and run.n_computed == 1
    ext = open_results(out)
    assert json.loads(ext.attrs["extended_from"])[0]["sweep_toml"] == TINY
    history = ext.attrs["history"].splitlines()
    assert history[:2] == old_history and "extend:" in history[2] and "resume:" in history[3]
    assert "5 of 6 points on disk, 1 to compute" in history[3] and len(history) == 5
