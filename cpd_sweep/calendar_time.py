"""Calendar form of the time axis, for readers that insist on it (``[output] time_epoch``).

A result's ``time`` is the simulated time in seconds since the start of the run
(``units = "s"``). CF identifies a *time coordinate* by units of the form ``"s since
<epoch>"``, and compliance-checker also wants a dimension named ``time`` to carry
``standard_name = "time"``, which only such units allow. With ``time_epoch`` set (a nominal
ISO 8601 date, e.g. ``"2000-01-01"``) the writers store ``time`` and ``analysis_time`` as
``"s since <epoch>"`` with a calendar, ``standard_name`` and ``axis``: the file then passes the
CF 1.10 checker without a message, and plain ``xarray.open_dataset`` decodes the times into
dates (epoch + simulated time). :func:`cpd_sweep.io.open_results` undoes it, so the package's
own readers see seconds either way. The values on disk are the same numbers of seconds.
"""
from __future__ import annotations

import datetime

import xarray as xr

EPOCH_ATTR = "time_epoch"  # the global attribute that carries the epoch in a Dataset
CALENDAR = "proleptic_gregorian"
TIME_COORDS = ("time", "analysis_time")  # the coordinates in seconds since the run's start


def parse_epoch(value, key: str = "output.time_epoch") -> str:
    """The epoch as ``"YYYY-MM-DD HH:MM:SS"`` (UDUNITS form) from an ISO 8601 date or date and
    time (a string, or a TOML date / datetime); ValueError naming ``key`` otherwise."""
    if isinstance(value, datetime.datetime):
        moment = value
    elif isinstance(value, datetime.date):
        moment = datetime.datetime(value.year, value.month, value.day)
    elif isinstance(value, str):
        try:
            moment = datetime.datetime.fromisoformat(value)
        except ValueError:
            moment = None
    else:
        moment = None
    if moment is None or moment.tzinfo not in (None, datetime.timezone.utc):
        raise ValueError(f"{key} = {value!r}: must be an ISO 8601 date or date and time in UTC, "
                         "e.g. \"2000-01-01\" or \"2000-01-01T00:00:00\" (the nominal calendar "
                         "date of t = 0 s)")
    if not 1 <= moment.year <= 9999:
        raise ValueError(f"{key} = {value!r}: the year must be in 1-9999")
    return moment.replace(tzinfo=None, microsecond=0).strftime("%Y-%m-%d %H:%M:%S")


def to_calendar(ds: xr.Dataset) -> xr.Dataset:
    """``ds`` with its time coordinates in calendar form if it has a ``time_epoch``
    attribute (a shallow copy), else ``ds`` itself. Values are unchanged (seconds)."""
    epoch = ds.attrs.get(EPOCH_ATTR)
    if not epoch:
        return ds
    ds = ds.copy()
    for name in TIME_COORDS:
        if name in ds.variables and ds[name].attrs.get("units") == "s":
            attrs = {**ds[name].attrs, "units": f"s since {epoch}", "calendar": CALENDAR}
            if name == "time":
                attrs.update(standard_name="time", axis="T")
            ds[name].attrs = attrs
    return ds


def from_calendar(ds: xr.Dataset) -> xr.Dataset:
    """Inverse of :func:`to_calendar` for a Dataset opened with ``decode_times=False``:
    the time coordinates back in plain seconds since the start of the run."""
    epoch = ds.attrs.get(EPOCH_ATTR)
    if not epoch:
        return ds
    for name in TIME_COORDS:
        if name in ds.variables and ds[name].attrs.get("units") == f"s since {epoch}":
            attrs = {k: v for k, v in ds[name].attrs.items()
                     if k not in ("calendar", "standard_name", "axis")}
            ds[name].attrs = {**attrs, "units": "s"}
    return ds
