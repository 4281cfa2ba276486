"""Sampled axes: random and Latin-hypercube ensembles of parameters along one axis.

::

    [axes.draw]
    sample = "latin_hypercube"        # or "random" (independent uniform draws)
    num = 64                          # points along the axis
    seed = 7                          # the file names one grid: same seed, same values
    axial_impact_amplitude = {low = 0.0, high = 1e4}              # N
    impact_frequency = {low = 5.0, high = 50.0, scale = "log"}    # Hz, uniform in log f

The axis's coordinate is the sample number 0 .. num - 1; the drawn parameters are coordinates
along it (as zipped ones, with units), so the results say what every point ran with. A
``scale = "log"`` parameter is drawn uniformly in its logarithm (``low > 0``). Latin hypercube:
each parameter has exactly one point in each of the ``num`` equal strata of its range (in the
scale given), the strata paired at random. The draws use ``numpy.random.default_rng(seed)``;
since the values are stored in the results, a result stays readable even if a later numpy
drew other numbers from the same seed.
"""
from __future__ import annotations

import math

import numpy as np

from cpd_sweep.model.params import check_keys, check_value, suggest

SAMPLERS = ("random", "latin_hypercube")
SAMPLE_KEYS = ("sample", "num", "seed")
DRAW_KEYS = ("low", "high", "scale")
SCALES = ("linear", "log")


def latin_hypercube(n: int, d: int, rng: np.random.Generator) -> np.ndarray:
    """``n`` points in [0, 1)^d: each dimension has exactly one point per 1/n stratum."""
    u = (rng.random((n, d)) + np.arange(n)[:, None]) / n
    for j in range(d):
        u[:, j] = u[rng.permutation(n), j]
    return u


def _whole(value, where: str, low: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < low:
        raise ValueError(f"{where} = {value!r}: must be a whole number >= {low}")
    return value


def _draw(key: str, spec, where: str, field) -> tuple[float, float, str]:
    """``(low, high, scale)`` of one sampled parameter, checked against its schema field."""
    if field is None or key in ("sections", "lumped"):
        from cpd_sweep.model.params import FIELDS
        raise ValueError(f"{where}: unknown key{suggest(key, list(FIELDS))}; a sampled axis "
                         f"takes {', '.join(SAMPLE_KEYS)} and parameter = {{low, high}} tables")
    if field.choices is not None or field.integer:
        raise ValueError(f"{where}: only a real-valued parameter can be sampled ({key} is "
                         f"{field.range_text()}); use a values axis for it")
    if not isinstance(spec, dict):
        raise ValueError(f"{where}: must be a table {{low = ..., high = ...}} (and optionally "
                         "scale = \"log\")")
    check_keys(spec, DRAW_KEYS, where + ".")
    for k in ("low", "high"):
        if k not in spec:
            raise ValueError(f"{where}.{k}: missing; a sampled parameter needs low and high")
    low = check_value(f"{where}.low", field, spec["low"])
    high = check_value(f"{where}.high", field, spec["high"])
    if not high > low:
        raise ValueError(f"{where}.high = {high!r}: must be above low = {low!r}")
    scale = spec.get("scale", "linear")
    if scale not in SCALES:
        raise ValueError(f"{where}.scale = {scale!r}: must be one of "
                         f"{', '.join(map(repr, SCALES))}")
    if scale == "log" and low <= 0:
        raise ValueError(f"{where}.low = {low!r}: scale = \"log\" needs low > 0")
    return low, high, scale


def parse_sampled(name: str, spec: dict, where: str, max_points: int, field_of):
    """``(coordinate values, {parameter: values})`` of the sampled axis table ``spec`` named
    ``name`` (see the module docstring; the name is checked by ``axes.check_axis_name``);
    ValueError naming the key."""
    sampler = spec["sample"]
    if sampler not in SAMPLERS:
        raise ValueError(f"{where}.sample = {sampler!r}: must be one of "
                         f"{', '.join(map(repr, SAMPLERS))}")
    for k in ("num", "seed"):
        if k not in spec:
            raise ValueError(f"{where}.{k}: missing; a sampled axis needs num and seed (the "
                             "seed makes the file name one grid)")
    num = _whole(spec["num"], f"{where}.num", 1)
    if num > max_points:
        raise ValueError(f"{where}.num = {num!r}: more values than the grid may have points "
                         f"({max_points}, --max-points; max_points= in Python)")
    seed = _whole(spec["seed"], f"{where}.seed", 0)
    draws = {k: _draw(k, v, f"{where}.{k}", field_of(k)) for k, v in spec.items()
             if k not in SAMPLE_KEYS}
    if not draws:
        raise ValueError(f"{where}: a sampled axis must draw at least one parameter "
                         "(parameter = {low, high})")
    rng = np.random.default_rng(seed)
    u = (rng.random((num, len(draws))) if sampler == "random"
         else latin_hypercube(num, len(draws), rng))
    sets = {}
    for j, (key, (low, high, scale)) in enumerate(draws.items()):
        if scale == "log":
            a, b = math.log(low), math.log(high)
            vals = np.exp(a + u[:, j] * (b - a))
        else:
            vals = low + u[:, j] * (high - low)
        field = field_of(key)
        # clipped into [low, high]: exp(log(x)) may land one ulp outside the range
        sets[key] = tuple(check_value(f"{where}.{key}[{i}]", field, min(max(float(v), low),
                                                                          high))
                          for i, v in enumerate(vals))
    return tuple(range(num)), sets
