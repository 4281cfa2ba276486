"""``io.to_netcdf4`` (every variable defined before any data is written) makes the file
xarray's own ``to_netcdf`` makes: the same variables in the same order, values, attributes
and on-disk encodings (dtype, compression, fill values), for each kind of variable a results
file holds."""
import numpy as np
import pytest
import xarray as xr

from cpd_sweep.io import encoding_for, to_netcdf4


def sample() -> xr.Dataset:
    rng = np.random.default_rng(3)
    return xr.Dataset(
        {"Sa": (("a", "b"), rng.normal(size=(5, 3)), {"units": "1", "long_name": "Sa"}),
         "status": (("a", "b"), np.int8([[0, 1, 2]] * 5),
                    {"flag_values": np.int8([0, 1, 2]), "flag_meanings": "ok bad failed"}),
         "message": (("a", "b"), np.array([["", "x", "long text"]] * 5, dtype=object), {}),
         "band": (("a", "b"), np.array([["safe", "severe", "moderate"]] * 5, dtype=object)),
         "n_steps": (("a", "b"), np.arange(15, dtype=np.int64).reshape(5, 3), {"units": "1"}),
         "trace": (("a", "b", "time"), rng.normal(size=(5, 3, 7)), {"units": "m s-1"}),
         "bit_mass": ((), 1234.5, {"units": "kg"}),
         "sections": ((), '[{"length": 1.0}]', {"long_name": "JSON"}),
         "nan_scalar": ((), np.nan, {})},
        coords={"a": ("a", np.linspace(0, 1, 5), {"units": "N"}),
                "b": ("b", np.array(["none", "cpd", "axial"], dtype=object)),
                "time": ("time", np.arange(7) * 1e-3, {"units": "s"})},
        attrs={"title": "t", "history": "a\nb", "n_points": 15})


@pytest.mark.parametrize("float32", [False, True])
def test_same_file_as_to_netcdf(tmp_path, float32):
    ds = sample()
    enc = encoding_for(ds, float32)
    ds.to_netcdf(tmp_path / "plain.nc", engine="netcdf4", format="NETCDF4", encoding=enc)
    to_netcdf4(ds, tmp_path / "fast.nc", enc)
    with xr.open_dataset(tmp_path / "plain.nc") as a, xr.open_dataset(tmp_path / "fast.nc") as b:
        assert list(a.variables) == list(b.variables)
        assert a.identical(b)
        for name in a.variables:
            ea, eb = (sorted((k, repr(v)) for k, v in x[name].encoding.items()
                             if k != "source") for x in (a, b))  # repr: NaN fill values
            assert ea == eb, name
    with xr.open_dataset(tmp_path / "fast.nc", mask_and_scale=False) as raw:
        assert raw["trace"].dtype == (np.float32 if float32 else np.float64)
        assert "_FillValue" not in raw["n_steps"].attrs  # integers: no fill value


def test_dask_backed_data_written_too(tmp_path):
    pytest.importorskip("dask")
    ds = sample().chunk({"a": 2})
    to_netcdf4(ds, tmp_path / "lazy.nc", encoding_for(ds))
    with xr.open_dataset(tmp_path / "lazy.nc") as back:
        assert back.identical(sample())
