"""Python values as TOML text: the sweep file that a Python call (``sweep.api.run_grid``)
stands for, so that its results carry a ``sweep_toml`` that runs again as a file."""
from __future__ import annotations

import json
import re

import numpy as np

_BARE = re.compile(r"[A-Za-z0-9_\-]+")


def toml_key(key) -> str:
    """A TOML key: bare if it can be, else quoted."""
    key = str(key)
    return key if _BARE.fullmatch(key) else json.dumps(key)


def toml_value(v) -> str:
    """A Python value (number, string, bool, list, table) as TOML text; floats as ``repr``
    (which reads back to the same float), numpy scalars and arrays as their Python values."""
    if isinstance(v, (bool, np.bool_)):
        return "true" if v else "false"
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        return repr(float(v))
    if isinstance(v, np.ndarray):
        v = v.tolist()
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{toml_key(k)} = {toml_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(f"cannot write {v!r} as TOML")


def toml_document(doc: dict) -> str:
    """``{table: {key: value}}`` as TOML text, one ``[table]`` per entry in order, every key of
    a table on one line (inline tables inside), so the order of the keys is kept."""
    lines = []
    for table, body in doc.items():
        lines.append(f"[{toml_key(table)}]")
        lines += [f"{toml_key(k)} = {toml_value(v)}" for k, v in body.items()]
    return "\n".join(lines) + "\n"
