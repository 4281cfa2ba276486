"""Checks of input tables that name the offending key: a table where one is needed, unknown
keys (with the closest allowed name), and a value against its declaration (a
``model.params.Field``: type, whole number, finite, range or choices, in its units). Used by
the parameter schema and by every file reader (case, sweep, calibration, severity table).
"""
from __future__ import annotations

import difflib
import math
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from cpd_sweep.model.params import Field


def suggest(name: str, candidates) -> str:
    close = difflib.get_close_matches(name, list(candidates), n=1)
    return f" (did you mean {close[0]!r}?)" if close else ""


def check_table(table, prefix: str, example: str = "key = value") -> None:
    """Raise ValueError naming ``prefix`` (``"params."`` -> ``params``) unless ``table`` is a
    table (a dict), e.g. for a TOML ``params = 5`` where ``[params]`` was meant."""
    if not isinstance(table, dict):
        name = prefix.rstrip(".") or "file"
        section = f" (a [{name}] section)" if name.isidentifier() else ""
        raise ValueError(f"{name} = {table!r}: must be a table of {example}{section}")


def check_keys(table, allowed, prefix: str) -> None:
    """Raise ValueError naming ``prefix + key`` for a key of ``table`` not in ``allowed`` (with
    the closest allowed name), or when ``table`` is not a table at all."""
    check_table(table, prefix)
    for key in table:
        if key not in allowed:
            raise ValueError(f"{prefix}{key}: unknown key{suggest(key, allowed)}; "
                             f"allowed: {', '.join(allowed)}")


def check_value(key_path: str, f: Field, value):
    """Return ``value`` converted to the field's type, or raise ValueError naming the key."""
    if f.choices is not None:
        if value not in f.choices:
            raise ValueError(f"{key_path} = {value!r}: must be {f.range_text()}")
        return value
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"{key_path} = {value!r}: must be a number, {f.range_text()}")
    if f.integer:
        if float(value) != int(value):
            raise ValueError(f"{key_path} = {value!r}: must be a whole number, {f.range_text()}")
        value = int(value)
    else:
        value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{key_path} = {value!r}: must be finite, {f.range_text()}")
    bad_low = f.low is not None and (value <= f.low if f.low_open else value < f.low)
    bad_high = f.high is not None and (value >= f.high if f.high_open else value > f.high)
    if bad_low or bad_high:
        hint = ""
        if f.units == "m" and value > 1 and f.high is not None and f.high <= 1.0:
            hint = " (lengths are in metres: was it given in mm or inches?)"
        raise ValueError(f"{key_path} = {value!r}: out of range, allowed {f.range_text()}{hint}")
    return value
