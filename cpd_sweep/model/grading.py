"""Vibration severity grading: eight levels (0-7) per index, three bands.

The paper grades the bit response with the Baker Hughes table: ``Sa`` gives the axial level,
``S1`` and ``S2`` the torsional level (taken as the worse of the two, an assumption). The
thresholds of that table were not retrieved; the default shipped in
``cpd_sweep/data/severity_table.toml`` is a *reconstruction* that reproduces every
classification the paper states (see ``docs/metrics.md``). Load a real table with
:func:`load_table`.

Conventions
-----------
* Thresholds are lower bounds: level k covers ``[t_k, t_{k+1})``, level 7 covers
  ``[t_7, inf)``, so a value equal to a threshold falls in the upper level.
* ``t_0`` is 0. A repeated zero (``t_0 = t_1 = 0``, used for S2) makes level 0 the single value
  0 and level 1 the interval ``(0, t_2)``: any backward rotation at all is at least level 1.
* NaN (metric undefined, e.g. empty window) grades as level -1, band ``"unknown"``.
  Negative values are not valid index values and raise ``ValueError``.
"""
import numbers
import tomllib
from dataclasses import dataclass
from functools import lru_cache
from importlib import resources
from math import isfinite
from os import PathLike

import numpy as np

from cpd_sweep.model.metrics import MetricVar
from cpd_sweep.model.params import check_keys

INDICES = ("Sa", "S1", "S2")
BANDS = ("safe", "moderate", "severe")
N_LEVELS = 8
UNKNOWN_LEVEL = -1
UNKNOWN_BAND = "unknown"

GRADE_VARS = (
    MetricVar("axial_level", "1", "axial vibration severity level 0-7 from Sa (-1: undefined)"),
    MetricVar("torsional_level", "1", "torsional vibration severity level 0-7, worse of the "
              "S1 and S2 levels (-1: undefined)"),
    MetricVar("axial_band", "", "axial vibration severity band: safe, moderate or severe"),
    MetricVar("torsional_band", "", "torsional vibration severity band: safe, moderate or severe"),
)
LEVEL_FLAGS = {
    "flag_values": np.arange(UNKNOWN_LEVEL, N_LEVELS, dtype=np.int8),
    "flag_meanings": "undefined " + " ".join(f"level_{k}" for k in range(N_LEVELS)),
}
"""CF flag attributes of the ``*_level`` variables: -1 is "undefined" (a NaN index)."""


def _check_thresholds(key, values):
    if isinstance(values, (str, bytes)) or not hasattr(values, "__len__"):
        raise ValueError(f"{key}: must be a list of {N_LEVELS} numbers")
    if len(values) != N_LEVELS:
        raise ValueError(f"{key}: must have exactly {N_LEVELS} thresholds (lower bounds of "
                         f"levels 0-7), got {len(values)}")
    for i, x in enumerate(values):
        if isinstance(x, bool) or not isinstance(x, numbers.Real) or not isfinite(x):
            raise ValueError(f"{key}: threshold {i} must be a finite number, got {x!r}")
    if values[0] != 0:
        raise ValueError(f"{key}: must start at 0 (lower bound of level 0), got {values[0]!r}")
    for i in range(1, N_LEVELS):
        # The only tie allowed is t_0 = t_1 = 0 (level 0 = exactly zero).
        if not (values[i] > values[i - 1] or (i == 1 and values[1] == 0)):
            raise ValueError(f"{key}: thresholds must be increasing, but threshold {i} "
                             f"({values[i]!r}) is not above threshold {i - 1} "
                             f"({values[i - 1]!r})")


def _check_bands(key, bands):
    if isinstance(bands, (str, bytes)) or not hasattr(bands, "__len__"):
        raise ValueError(f"{key}: must be a list of {N_LEVELS} band names")
    if len(bands) != N_LEVELS:
        raise ValueError(f"{key}: must name the band of each of the {N_LEVELS} levels 0-7, "
                         f"got {len(bands)}")
    for lev, b in enumerate(bands):
        if b not in BANDS:
            raise ValueError(f"{key}: level {lev} has unknown band {b!r}; allowed: "
                             f"{', '.join(BANDS)}")
    for lev in range(1, N_LEVELS):
        if BANDS.index(bands[lev]) < BANDS.index(bands[lev - 1]):
            raise ValueError(f"{key}: bands must be contiguous in the order "
                             f"{' -> '.join(BANDS)}, but level {lev} is {bands[lev]!r} "
                             f"after {bands[lev - 1]!r}")
    missing = [b for b in BANDS if b not in bands]
    if missing:
        raise ValueError(f"{key}: every band must cover at least one level; missing "
                         f"{', '.join(missing)}")


@dataclass(frozen=True)
class SeverityTable:
    """Thresholds (lower bounds of levels 0-7) per index and the band of each level.

    Attributes
    ----------
    Sa : tuple of float
        Thresholds for Sa, in units of standard gravity.
    S1 : tuple of float
        Thresholds for S1, dimensionless.
    S2 : tuple of float
        Thresholds for S2, percent of time.
    bands : tuple of str
        Band ("safe", "moderate", "severe") of levels 0..7.
    description : str
        Provenance of the table.
    """

    Sa: tuple
    S1: tuple
    S2: tuple
    bands: tuple
    description: str = ""

    def __post_init__(self):
        for name in INDICES:
            values = tuple(getattr(self, name))
            _check_thresholds(f"severity.{name}.thresholds", values)
            object.__setattr__(self, name, tuple(float(x) for x in values))
        _check_bands("severity.bands", self.bands)
        object.__setattr__(self, "bands", tuple(self.bands))

    def thresholds(self, index_name):
        """Thresholds of ``index_name`` (one of :data:`INDICES`)."""
        if index_name not in INDICES:
            raise ValueError(f"unknown severity index {index_name!r}; known: {', '.join(INDICES)}")
        return getattr(self, index_name)


def _from_dict(doc):
    check_keys(doc, ("severity", "description"), "")
    if "severity" not in doc:
        raise ValueError("severity: missing table")
    sev = doc["severity"]
    check_keys(sev, INDICES + ("bands",), "severity.")
    for k in INDICES + ("bands",):
        if k not in sev:
            raise ValueError(f"severity.{k}: missing")
    for name in INDICES:
        check_keys(sev[name], ("thresholds",), f"severity.{name}.")
        if "thresholds" not in sev[name]:
            raise ValueError(f"severity.{name}.thresholds: missing")
    return SeverityTable(**{n: tuple(sev[n]["thresholds"]) for n in INDICES},
                         bands=tuple(sev["bands"]), description=str(doc.get("description", "")))


@lru_cache(maxsize=1)
def _default_table():
    # The table is immutable, so one parsed copy per process is safe to share.
    path = resources.files("cpd_sweep").joinpath("data").joinpath("severity_table.toml")
    return _from_dict(tomllib.loads(path.read_text(encoding="utf-8")))


def load_table(path_or_dict=None):
    """Load and validate a severity table.

    Parameters
    ----------
    path_or_dict : str, os.PathLike, dict or None
        A TOML file, or its parsed content, shaped like ``cpd_sweep/data/severity_table.toml``
        (``[severity]`` with ``bands`` and ``[severity.Sa|S1|S2]`` with ``thresholds``).
        None returns the shipped default (a reconstruction, not the Baker Hughes source).

    Returns
    -------
    SeverityTable

    Raises
    ------
    ValueError
        The message starts with the offending key (e.g. ``severity.S1.thresholds``) and
        states the rule broken.
    """
    if path_or_dict is None:
        return _default_table()
    if isinstance(path_or_dict, (str, PathLike)):
        with open(path_or_dict, "rb") as f:
            return _from_dict(tomllib.load(f))
    return _from_dict(path_or_dict)


def level(table, index_name, value):
    """Severity level of ``value`` for ``index_name``: int 0-7, or -1 for NaN.

    Parameters
    ----------
    table : SeverityTable
    index_name : {"Sa", "S1", "S2"}
    value : float or array_like
        Index value(s), in the units of the index (g, 1, percent); must be >= 0 or NaN.

    Returns
    -------
    int or ndarray of int
        An int for a scalar input, an int64 array of the same shape otherwise.
    """
    th = np.asarray(table.thresholds(index_name))
    v = np.asarray(value, dtype=np.float64)
    if np.any(v < 0.0):
        raise ValueError(f"{index_name}: index values must be >= 0 (or NaN)")
    lev = np.searchsorted(th[1:], v, side="right")  # number of upper thresholds <= v
    if th[1] == th[0]:
        lev = np.where(v == th[0], 0, lev)          # level 0 is the single value 0
    lev = np.where(np.isnan(v), UNKNOWN_LEVEL, lev).astype(np.int64)
    return int(lev) if lev.ndim == 0 else lev


def band(table, level):
    """Band name of ``level`` (int or int array); ``"unknown"`` for level -1."""
    lev = np.asarray(level)
    if np.any((lev < UNKNOWN_LEVEL) | (lev >= N_LEVELS)):
        raise ValueError(f"level must be in -1..{N_LEVELS - 1}, got {level!r}")
    names = np.array(table.bands + (UNKNOWN_BAND,))  # index -1 picks "unknown"
    out = names[lev]
    return str(out) if out.ndim == 0 else out


def grade(summary, table=None):
    """Add ``axial_level``, ``torsional_level``, ``axial_band``, ``torsional_band``.

    Parameters
    ----------
    summary : mapping
        Holds at least ``Sa``, ``S1`` and ``S2`` (scalars or arrays of one shape).
    table : SeverityTable, optional
        Default: :func:`load_table` ``()``.

    Returns
    -------
    dict
        A copy of ``summary`` with the four grades added. The torsional level is the worse
        (larger) of the S1 and S2 levels; it is -1 only if both are undefined.
    """
    table = load_table() if table is None else table
    axial = level(table, "Sa", summary["Sa"])
    torsional = np.maximum(level(table, "S1", summary["S1"]), level(table, "S2", summary["S2"]))
    torsional = int(torsional) if np.ndim(torsional) == 0 else torsional
    out = dict(summary)
    out.update(axial_level=axial, torsional_level=torsional,
               axial_band=band(table, axial), torsional_band=band(table, torsional))
    return out
