"""The NetCDF results writer (``sweep.ncfile``): the file a sweep writes through its skeleton
(written while the points run, filled at the end) is the file ``io.write_netcdf`` writes from
the same Dataset: the same variables in the same order, values, attributes in the same order
and on-disk encodings; a Dataset that does not fit the skeleton is written whole."""
import pytest
import xarray as xr
from test_sweep_files import TINY, edit

from cpd_sweep.io import netcdf4_store, write_netcdf
from cpd_sweep.sweep import ncfile, store
from cpd_sweep.sweep.engine import execute
from cpd_sweep.sweep.sweepfile import parse_sweep

# a failing point (a light bit: dt above its limit), besides TINY's traces, label axis with
# zipped parameters and rop_gain reference
FAILING = edit(TINY, "axial_impact_amplitude = [5e3, 0.0]", "bit_mass = [100.0, 0.01]")
# saved states: their dimensions come from the points, so the skeleton does not fit
STATES = edit(FAILING, "stride = 25", "stride = 25\nsave_state = true")


def same_file(a_path, b_path):
    with xr.open_dataset(a_path) as a, xr.open_dataset(b_path) as b:
        assert list(a.variables) == list(b.variables)
        assert list(a.attrs) == list(b.attrs)
        assert a.identical(b)
        for name in a.variables:
            ea, eb = (sorted((k, repr(v)) for k, v in x[name].encoding.items()
                             if k != "source") for x in (a, b))  # repr: NaN fill values
            assert ea == eb, name


@pytest.mark.parametrize("text, skeleton", [(TINY, True), (FAILING, True), (STATES, False)],
                         ids=["tiny", "failing point", "saved states"])
def test_the_skeleton_gives_the_file_of_the_whole_write(tmp_path, monkeypatch, text, skeleton):
    whole = []
    real = store.write_results
    monkeypatch.setattr(store, "write_results", lambda ds, out: whole.append(1) or real(ds, out))
    run = execute(parse_sweep(text), tmp_path / "a.nc", scheduler="synchronous", quiet=True)
    assert bool(whole) != skeleton
    write_netcdf(run.dataset, tmp_path / "b.nc", float32=True)
    same_file(tmp_path / "a.nc", tmp_path / "b.nc")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.nc", "b.nc"]  # no temporaries


def test_a_dataset_that_does_not_fit_is_written_whole(tmp_path, monkeypatch):
    monkeypatch.setattr(ncfile, "fits", lambda skeleton, ds: False)
    run = execute(parse_sweep(TINY), tmp_path / "a.nc", scheduler="threads", quiet=True)
    write_netcdf(run.dataset, tmp_path / "b.nc", float32=True)
    same_file(tmp_path / "a.nc", tmp_path / "b.nc")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.nc", "b.nc"]


def test_fits_refuses_other_variables_dtypes_and_non_strings():
    ds = xr.Dataset({"x": ("a", [1.0, 2.0]), "s": ("a", ["p", "q"])}, attrs={"t": 1})
    ds["s"] = ds["s"].astype(object)
    assert ncfile.fits(ds, ds.copy())
    assert not ncfile.fits(ds, ds.assign(y=ds["x"]))
    assert not ncfile.fits(ds, ds.assign(x=ds["x"].astype("float32")))
    assert not ncfile.fits(ds, ds.assign(s=("a", [None, "q"])))
    assert ncfile.changed(ds, ds.assign(x=("a", [1.0, 3.0]))) == ["x"]



def test_the_skeleton_under_a_local_cluster(tmp_path, monkeypatch):
    """The skeleton is written while a distributed Client is open and filled after it closed."""
    whole = []
    real = store.write_results
    monkeypatch.setattr(store, "write_results", lambda ds, out: whole.append(1) or real(ds, out))
    run = execute(parse_sweep(TINY), tmp_path / "a.nc", scheduler="distributed", workers=1,
                  quiet=True)
    assert not whole
    write_netcdf(run.dataset, tmp_path / "b.nc", float32=True)
    same_file(tmp_path / "a.nc", tmp_path / "b.nc")


def test_the_store_lock_is_local_while_a_client_is_open(tmp_path):
    """xarray picks a distributed lock for a file opened while a Client is the default
    scheduler; that lock fails once the cluster is gone (at the skeleton's close)."""
    from distributed import Client, Lock

    with Client(processes=False, n_workers=1, threads_per_worker=1, dashboard_address=":0"):
        st = netcdf4_store(tmp_path / "x.nc")
    try:
        locks = getattr(st.lock, "locks", [st.lock])
        assert locks and not any(isinstance(lock, Lock) for lock in locks)
    finally:
        st.close()
