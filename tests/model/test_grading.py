"""Severity grading: boundaries, validation of user tables, the paper's classifications."""
import copy
import math
import tomllib
from importlib import resources

import numpy as np
import pytest

from cpd_sweep.model.grading import SeverityTable, band, grade, level, load_table

# parameters.md "Table 3" (reconstruction), typed in here independently of the shipped TOML.
TABLE3 = {
    "Sa": (0.0, 0.5, 1.0, 1.5, 2.0, 3.0, 5.0, 10.0),
    "S1": (0.0, 0.1, 0.2, 0.4, 0.6, 0.8, 1.0, 1.5),
    "S2": (0.0, 0.0, 1.0, 2.0, 5.0, 10.0, 15.0, 20.0),
}
BANDS3 = ("safe", "safe", "moderate", "moderate", "moderate", "severe", "severe", "severe")


def default_doc():
    text = resources.files("cpd_sweep").joinpath("data").joinpath("severity_table.toml")
    return tomllib.loads(text.read_text(encoding="utf-8"))


def test_default_table_is_parameters_md_table3():
    t = load_table()
    assert (t.Sa, t.S1, t.S2) == (TABLE3["Sa"], TABLE3["S1"], TABLE3["S2"])
    assert t.bands == BANDS3
    assert "not the source" in t.description.lower()


@pytest.mark.parametrize("index", ["Sa", "S1"])
def test_every_threshold_falls_in_the_upper_level(index):
    table = load_table()
    assert level(table, index, 0.0) == 0
    for k in range(1, 8):
        th = TABLE3[index][k]
        assert level(table, index, th) == k
        assert level(table, index, np.nextafter(th, -np.inf)) == k - 1
    assert level(table, index, 1e6) == 7 and level(table, index, np.inf) == 7


def test_s2_level_zero_is_exactly_no_backward_rotation():
    table = load_table()
    assert level(table, "S2", 0.0) == 0
    assert level(table, "S2", 5e-324) == 1          # any backward rotation at all
    assert level(table, "S2", 0.999) == 1
    for k in range(2, 8):
        th = TABLE3["S2"][k]
        assert level(table, "S2", th) == k
        assert level(table, "S2", np.nextafter(th, -np.inf)) == k - 1


def test_level_is_vectorised_and_nan_is_minus_one():
    table = load_table()
    got = level(table, "Sa", np.array([[0.1, 0.5], [np.nan, 12.0]]))
    assert got.dtype.kind == "i"
    np.testing.assert_array_equal(got, [[0, 1], [-1, 7]])
    assert level(table, "S1", math.nan) == -1
    assert band(table, -1) == "unknown"
    np.testing.assert_array_equal(band(table, got), [["safe", "safe"], ["unknown", "severe"]])


def test_invalid_values_and_levels_raise():
    table = load_table()
    with pytest.raises(ValueError, match="Sa"):
        level(table, "Sa", -0.1)
    with pytest.raises(ValueError, match="unknown severity index"):
        level(table, "S3", 1.0)
    with pytest.raises(ValueError, match="level"):
        band(table, 8)


def table3_level(index, value):
    """Level of ``value`` read off parameters.md Table 3 (TABLE3 above, not the shipped file):
    the highest level whose lower bound the value reaches; S2's level 0 is exactly 0."""
    if index == "S2" and value == 0.0:
        return 0
    return max(k for k, lower in enumerate(TABLE3[index]) if value >= lower)


# The classifications the paper states (Sec. 4.1.1-4.1.2), with the level each value has in
# the published reconstruction (parameters.md Table 3, read by hand): the table must give the
# paper's band, and the code the table's level.
PAPER_CLASSES = [
    ("Sa", 0.079, 0, "safe"),        # soft-rock CPD
    ("S1", 0.008, 0, "safe"),        # soft-rock CPD
    ("Sa", 1.90, 3, "moderate"),     # hard rock, no impact: 1.5 <= Sa < 2.0
    ("S1", 1.52, 7, "severe"),       # hard rock, no impact: S1 > 1.5
    ("S1", (126.11 - 113.81) / 240.0, 0, "safe"),  # hard-rock CPD rpm band: "class 0"
    ("S2", 0.0, 0, "safe"),          # hard-rock CPD: no backward rotation
]


@pytest.mark.parametrize("index, value, table_level, paper_band", PAPER_CLASSES)
def test_paper_classifications_against_the_published_thresholds(index, value, table_level,
                                                                paper_band):
    assert table3_level(index, value) == table_level
    assert BANDS3[table_level] == paper_band
    assert level(load_table(), index, value) == table_level
    assert band(load_table(), table_level) == paper_band


def test_hard_rock_cpd_is_class_zero():
    # rpm 113.81-126.11 around 120 rpm: S1 = 12.3 / 240 = 0.051, no backward rotation.
    g = grade({"Sa": 0.04, "S1": (126.11 - 113.81) / 240.0, "S2": 0.0})
    assert g["axial_level"] == 0 and g["torsional_level"] == 0


def test_grade_takes_the_worse_torsional_index():
    g = grade({"Sa": 1.90, "S1": 0.05, "S2": 12.0, "other": 3.0})
    assert (g["axial_level"], g["axial_band"]) == (3, "moderate")
    assert (g["torsional_level"], g["torsional_band"]) == (5, "severe")   # from S2, not S1
    assert g["other"] == 3.0
    g = grade({"Sa": np.array([0.1, np.nan]), "S1": np.array([1.52, np.nan]),
               "S2": np.array([0.0, np.nan])}, load_table())
    np.testing.assert_array_equal(g["torsional_level"], [7, -1])
    np.testing.assert_array_equal(g["axial_band"], ["safe", "unknown"])


def mutated(path, value):
    doc = default_doc()
    node = doc
    for k in path[:-1]:
        node = node[k]
    if value is KeyError:
        del node[path[-1]]
    else:
        node[path[-1]] = value
    return doc


@pytest.mark.parametrize("path, value, key, rule", [
    (("severity", "S1", "thresholds"), [0.0, 0.1, 0.2, 0.4, 0.6, 0.8, 1.0],
     "severity.S1.thresholds", "exactly 8"),
    (("severity", "Sa", "thresholds"), [0.0, 0.5, 1.0, 0.9, 2.0, 3.0, 5.0, 10.0],
     "severity.Sa.thresholds", "increasing"),
    (("severity", "S2", "thresholds"), [0.1, 0.2, 1.0, 2.0, 5.0, 10.0, 15.0, 20.0],
     "severity.S2.thresholds", "start at 0"),
    (("severity", "S1", "thresholds"), [0.0, 0.0, 0.0, 0.4, 0.6, 0.8, 1.0, 1.5],
     "severity.S1.thresholds", "increasing"),
    (("severity", "S1", "thresholds"), [0.0, 0.1, 0.2, 0.4, "x", 0.8, 1.0, 1.5],
     "severity.S1.thresholds", "finite number"),
    (("severity", "bands"), ["safe", "safe", "medium", "moderate", "moderate", "severe",
                             "severe", "severe"], "severity.bands", "unknown band"),
    (("severity", "bands"), ["safe", "moderate", "safe", "moderate", "moderate", "severe",
                             "severe", "severe"], "severity.bands", "contiguous"),
    (("severity", "bands"), ["safe"] * 4 + ["severe"] * 4, "severity.bands", "missing moderate"),
    (("severity", "bands"), ["safe"] * 7, "severity.bands", "8 levels"),
    (("severity", "S2", "limits"), [1.0], "severity.S2.limits", "unknown key"),
    (("severity", "S2"), KeyError, "severity.S2", "missing"),
])
def test_malformed_table_names_the_key(path, value, key, rule):
    with pytest.raises(ValueError, match=rf"^{key}: .*{rule}"):
        load_table(mutated(path, value))


def test_load_user_table_from_file(tmp_path):
    text = (resources.files("cpd_sweep").joinpath("data").joinpath("severity_table.toml")
            .read_text(encoding="utf-8"))
    path = tmp_path / "bh.toml"
    path.write_text(text.replace("[0.0, 0.5, 1.0,", "[0.0, 0.05, 1.0,"), encoding="utf-8")
    table = load_table(path)
    assert level(table, "Sa", 0.079) == 1 and level(load_table(), "Sa", 0.079) == 0
    bad = tmp_path / "bad.toml"
    bad.write_text(text.replace('"moderate", "severe", "severe"', '"severe", "moderate", "severe"'),
                   encoding="utf-8")
    with pytest.raises(ValueError, match="^severity.bands: .*contiguous"):
        load_table(str(bad))


def test_table_is_frozen_and_validates_on_construction():
    table = load_table()
    with pytest.raises(AttributeError):
        table.Sa = (0.0,) * 8
    with pytest.raises(ValueError, match="^severity.Sa.thresholds"):
        SeverityTable(Sa=(0.0, 1.0), S1=TABLE3["S1"], S2=TABLE3["S2"], bands=BANDS3)
    assert copy.deepcopy(table) == table
