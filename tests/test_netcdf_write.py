"""``io.to_netcdf4`` (every variable defined before any data is written) makes the file
xarray's own ``to_netcdf`` makes: the same variables in the same order, values, attributes
and on-disk encodings (dtype, compression, fill values), for each kind of variable a results
file holds; the direct netCDF4-python writer (``cpd_sweep.ncwrite``, which ``to_netcdf4``
uses for such Datasets) makes it header for header (libnetcdf's own view: attribute order and
values, dimensions, dtypes, chunking, filters, endianness) and value for value."""
import ctypes

import netCDF4
import numpy as np
import pytest
import xarray as xr

from cpd_sweep import ncwrite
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


def _libnetcdf() -> ctypes.CDLL:
    """The libnetcdf netCDF4-python loaded (its wheel bundles one), for what netCDF4-python
    does not say: the type of an attribute (NC_CHAR and NC_STRING both read back as str)."""
    with open("/proc/self/maps") as maps:
        paths = {line.split()[-1] for line in maps if "libnetcdf" in line.split()[-1]}
    if len(paths) != 1:
        pytest.skip(f"cannot tell which libnetcdf is loaded: {sorted(paths)}")
    return ctypes.CDLL(paths.pop())


def atttype(nc, varid: int, name: str) -> int:
    """The nc_type of attribute ``name`` of variable ``varid`` (-1: global), e.g. 2 NC_CHAR,
    12 NC_STRING."""
    out = ctypes.c_int()
    status = _libnetcdf().nc_inq_atttype(nc._grpid, varid, name.encode(), ctypes.byref(out))
    assert status == 0, (name, status)
    return out.value


def header(path) -> list:
    """What libnetcdf says of a file: its format, global attributes (in order, with types and
    values), dimensions, and every variable's dtype, dimensions, chunking, filters, endianness,
    attributes (in order, with types and values) and raw values."""
    with netCDF4.Dataset(path) as nc:
        nc.set_auto_maskandscale(False)
        out = [nc.data_model,
               [(k, atttype(nc, -1, k), repr(nc.getncattr(k))) for k in nc.ncattrs()],
               [(d.name, len(d), d.isunlimited()) for d in nc.dimensions.values()]]
        for v in nc.variables.values():
            values = v[...]
            out.append((v.name, str(v.dtype), v.dimensions, v.chunking(), v.filters(),
                        v.endian(),
                        [(k, atttype(nc, v._varid, k), repr(v.getncattr(k)))
                         for k in v.ncattrs()],
                        repr(np.asarray(values).tolist())))
    return out


def test_header_sees_attribute_types(tmp_path):
    """The check above can fail on a type alone: one-element list of str as NC_CHAR
    (``setncattr``) and as NC_STRING (``setncattr_string``) read back alike in netCDF4-python."""
    with netCDF4.Dataset(tmp_path / "char.nc", "w") as nc:
        nc.setncattr("a", ["only"])
    with netCDF4.Dataset(tmp_path / "string.nc", "w") as nc:
        nc.setncattr_string("a", ["only"])
    char, string = header(tmp_path / "char.nc"), header(tmp_path / "string.nc")
    assert char[1] == [("a", 2, "'only'")] and string[1] == [("a", 12, "'only'")]


def same_files(ds, enc, tmp_path):
    """The file of xarray's ``to_netcdf`` and that of ``ncwrite.write`` for ``ds``."""
    assert ncwrite.writable(ds, enc)  # (else to_netcdf4 takes xarray's path: nothing tested)
    ds.to_netcdf(tmp_path / "xarray.nc", engine="netcdf4", format="NETCDF4", encoding=enc)
    ncwrite.write(ds, tmp_path / "direct.nc", enc)
    assert header(tmp_path / "xarray.nc") == header(tmp_path / "direct.nc")
    with xr.open_dataset(tmp_path / "xarray.nc") as a, \
            xr.open_dataset(tmp_path / "direct.nc") as b:
        assert list(a.variables) == list(b.variables) and a.identical(b)
        for name in a.variables:
            assert ({k: repr(v) for k, v in a[name].encoding.items() if k != "source"}
                    == {k: repr(v) for k, v in b[name].encoding.items() if k != "source"}), name


@pytest.mark.parametrize("float32", [False, True])
def test_direct_writer_same_header_as_xarray(tmp_path, float32):
    ds = sample().assign_coords(t0=((), 0.5, {"units": "s"}),  # a 0-d coordinate (all vars)
                                b_code=("b", np.int32([1, 2, 3])))  # one of some vars only
    same_files(ds, encoding_for(ds, float32), tmp_path)


def test_lists_of_strings_as_attributes_typed_as_xarray_types_them(tmp_path):
    """xarray's rule (``netCDF4_._is_list_of_strings``): a global attribute that is an array
    of more than one string is NC_STRING, a one-element list or tuple NC_CHAR; variables'
    attributes all through ``setncatts``."""
    ds = sample()
    ds.attrs.update(one=["only"], one_tuple=("t",), names=["x", "yz"], pair=("p", "q"))
    ds["bit_mass"].attrs.update(refs=["one"], both=["a", "b"])
    same_files(ds, encoding_for(ds), tmp_path)


@pytest.mark.parametrize("key", ["coordinates", "bounds"])
def test_coordinates_and_cf_keys_in_a_variables_encoding_honoured(tmp_path, key):
    """xarray writes a variable's own ``encoding["coordinates"]`` in place of the coordinates
    it would list, and leaves a coordinate named in a CF key of an encoding (``bounds``, ...)
    out of every ``coordinates`` attribute: ``to_netcdf4`` writes the attributes it writes."""
    ds = sample().assign_coords(c=("a", np.arange(5.0)), d=("a", np.arange(5.0) + 1))
    ds["Sa"].encoding[key] = "c" if key == "coordinates" else "d"
    enc = encoding_for(ds)
    ds.to_netcdf(tmp_path / "xarray.nc", engine="netcdf4", format="NETCDF4", encoding=enc)
    to_netcdf4(ds, tmp_path / "ours.nc", enc)
    with netCDF4.Dataset(tmp_path / "xarray.nc") as a, netCDF4.Dataset(tmp_path / "ours.nc") as b:
        assert ({n: v.__dict__.get("coordinates") for n, v in a.variables.items()}
                == {n: v.__dict__.get("coordinates") for n, v in b.variables.items()})
        assert a.__dict__.get("coordinates") == b.__dict__.get("coordinates")


SWEEP = """
[sweep]
name = "nc"
preset = "hard"
[params]
element_length = 200.0
[axes]
axial_impact_amplitude = [5e3, 0.0]
[axes.mode]
labels = ["none", "cpd"]
torsional_impact_amplitude = [0.0, 1000.0]
[solver]
dt = 2e-4
t_end = 0.1
t_transient = 0.05
[output]
traces = ["bit_rotary_speed"]
stride = 25
reference = {mode = "none"}
save_state = true
time_epoch = "2026-01-01T00:00:00"
[compute]
scheduler = "synchronous"
"""


def test_a_sweeps_results_file_is_the_file_xarray_writes(tmp_path):
    """A real results Dataset (summaries, grades, label axis, zipped coordinate, traces, saved
    states, the window's 0-d coordinates, rop_gain, calendar time): the file the sweep wrote
    through the direct writer is xarray's, header for header."""
    from cpd_sweep.calendar_time import to_calendar
    from cpd_sweep.sweep.engine import execute
    f = tmp_path / "nc.toml"
    f.write_text(SWEEP)
    run = execute(f, tmp_path / "run.nc", quiet=True)
    ds = to_calendar(run.dataset)
    same_files(ds, encoding_for(ds, True), tmp_path)
    ds.to_netcdf(tmp_path / "ref.nc", engine="netcdf4", format="NETCDF4",
                 encoding=encoding_for(ds, True))
    assert header(tmp_path / "run.nc") == header(tmp_path / "ref.nc")


def test_what_the_direct_writer_cannot_write_goes_through_xarray(tmp_path):
    ds = sample()
    for odd in (ds.assign(flag=(("a",), np.array([True, False] * 2 + [True]))),  # bool
                ds.assign(when=((), np.datetime64("2026-01-01"))),
                ds.assign(gap=(("a",), np.array(["x", None, "y", "z", "w"], dtype=object))),
                ds.assign(big=(("a",), np.arange(5.0).astype(">f8"))),  # byte order
                ds.assign(count=(("a",), np.arange(5, dtype=np.uint16)))):
        assert not ncwrite.writable(odd, encoding_for(odd))
        to_netcdf4(odd, tmp_path / "odd.nc", encoding_for(odd))
        with xr.open_dataset(tmp_path / "odd.nc") as back:
            assert set(back.variables) == set(odd.variables)
