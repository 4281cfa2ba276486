"""docs/parameters.md lists every schema default and every value of the shipped presets, with
the values the code uses (so the page cannot drift from params.py and the preset files)."""
import math
import re
import tomllib
from pathlib import Path

from cpd_sweep.model.params import FIELDS, SCHEMA

ROOT = Path(__file__).resolve().parents[1]
DOC = (ROOT / "docs" / "parameters.md").read_text()


def _rows(section: str) -> dict:
    """``{key: (value text, source text, confidence)}`` of the table under ``section``."""
    text = DOC.split(section, 1)[1].split("\n#", 1)[0]
    rows = {}
    for line in text.splitlines():
        m = re.match(r"\| `(\w+)` \| ([^|]+) \|(.*)\|$", line)
        if m:
            cells = [c.strip() for c in m.group(3).split("|")]
            rows[m.group(1)] = (m.group(2).strip(), cells)
    return rows


def _same(text: str, value) -> bool:
    text = text.split(" (")[0].strip('"')
    if isinstance(value, str):
        return text == value
    return float(text) == value or math.isclose(float(text), value, rel_tol=1e-4)


def test_every_schema_default_is_listed_with_its_value_source_and_confidence():
    rows = _rows("## Schema defaults")
    assert set(rows) == {f.name for f in SCHEMA}
    for f in SCHEMA:
        value, cells = rows[f.name]
        assert _same(value, f.default), (f.name, value, f.default)
        assert cells[-2] and cells[-1] in ("V", "I", "A", "V/I", "V/A", "I/A", "option",
                                           "V (sweeps)"), (f.name, cells)


def test_every_preset_value_is_listed():
    for preset in sorted((ROOT / "cpd_sweep" / "presets").glob("*.toml")):
        params = tomllib.loads(preset.read_text())["params"]
        rows = _rows(f"### `{preset.stem}`")
        assert set(rows) == set(params), preset.stem
        for key, value in params.items():
            assert _same(rows[key][0], value), (preset.stem, key)
            assert _same(rows[key][1][0], FIELDS[key].default), (preset.stem, key)
