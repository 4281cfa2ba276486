"""Trend words (cpd_sweep.trends) and the paper's claim table (cpd_sweep.paper) on synthetic
results whose answer is known by construction."""
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from cpd_sweep import paper
from cpd_sweep.cli import main
from cpd_sweep.trends import shape_of, turning_index

X = np.linspace(0.0, 1.0, 9)
FIG11 = Path(__file__).resolve().parents[1] / "sweeps" / "fig11.toml"


@pytest.mark.parametrize("y, word", [
    (X ** 2, "rises"),
    (1 - X, "falls"),
    ((X - 0.5) ** 2, "falls then rises"),
    (-(X - 0.3) ** 2, "rises then falls"),
    (np.r_[0.0, 1.0, 2.0, 1.0, 0.5, 1.5, 3.0], "N-shaped"),
    (np.full(9, 2.0) + 1e-4 * np.sin(40 * X), "flat"),  # wiggles below the tolerance
    (np.sin(6 * np.pi * X), "irregular"),
    (np.r_[1.0, np.nan, 2.0], "undefined"),
])
def test_shape_words(y, word):
    assert shape_of(y, tolerance=1e-3) == word


def test_small_steps_do_not_break_a_trend():
    y = np.r_[1.0, 2.0, 1.999, 3.0]  # a dip of 1e-3 inside a rise
    assert shape_of(y, 0.01) == "rises" and shape_of(y, 1e-4) == "N-shaped"


def test_turning_index_is_the_first_extremum():
    assert turning_index((X - 0.25) ** 2, 1e-4) == 2  # minimum at x = 0.25
    assert turning_index(np.r_[0.0, 1.0, 2.0, 1.0, 0.5, 4.0], 1e-3) == 2  # not the last max
    assert turning_index(X, 1e-3) is None


def fig11_like(s1_of):
    """A results file shaped like fig11's with S1 = s1_of(Fa [kN], Ft [kN m])."""
    fa, ft = np.array([0, 2.5e3, 5e3, 7.5e3, 10e3]), np.array([0.0, 500.0, 1000.0])
    s1 = np.array([[s1_of(a / 1e3, t / 1e3) for t in ft] for a in fa])
    sa = np.array([[0.05 + 0.02 * a / 1e3 for t in ft] for a in fa])
    dims = ("axial_impact_amplitude", "torsional_impact_amplitude")
    ds = xr.Dataset({"S1": (dims, s1), "Sa": (dims, sa),
                     "status": (dims, np.zeros(s1.shape, np.int8)),
                     "axial_band": (dims, np.full(s1.shape, "safe", object)),
                     "torsional_band": (dims, np.full(s1.shape, "safe", object))},
                    coords={dims[0]: fa, dims[1]: ft},
                    attrs={"sweep_name": "fig11", "sweep_toml": FIG11.read_text()})
    return ds


def verdicts(ds):
    return {r.claim.text: r.verdict for r in paper.compare(ds)}


def test_fig11_claims_reproduced_when_built_in():
    # S1 falls then rises along Fa at Ft = 0.5, falls at Ft = 1, rises at Ft = 0; minimum over Ft
    # at 500 N m for 5 kN and at 1000 N m for 10 kN; CPD below pure axial at every Fa
    def s1(a, t):
        return {0.0: 0.3 + 0.05 * a, 0.5: 0.1 + 0.01 * (a - 5) ** 2, 1.0: 0.3 - 0.02 * a}[t] \
            if not (a == 5 and t == 1.0) else 0.2
    got = verdicts(fig11_like(s1))
    for text in ("Ft = 0: S1 rises with Fa", "Ft = 500 N m: S1 falls, then rises with Fa",
                 "Ft = 1000 N m: S1 falls with Fa", "optimum pairs (also abstract, conclusions)",
                 "CPD beats pure axial impact (lower S1)", "Ft = 0 N m: Sa rises with Fa"):
        assert got[text] == paper.REPRODUCED, text


def test_fig11_claims_fail_when_contradicted():
    got = verdicts(fig11_like(lambda a, t: 0.5 - 0.03 * a + 0.1 * t))  # S1 falls for every Ft
    assert got["Ft = 0: S1 rises with Fa"] == paper.NOT
    assert got["Ft = 500 N m: S1 falls, then rises with Fa"] == paper.PARTLY  # first leg only
    assert got["optimum pairs (also abstract, conclusions)"] == paper.NOT
    assert got["CPD beats pure axial impact (lower S1)"] == paper.NOT


def test_value_claim_tolerances():
    evaluate = paper.value("S1", 1.52, 0.2)
    one = xr.Dataset({"S1": ((), 1.6)})
    assert evaluate(one)[1] == paper.REPRODUCED
    assert evaluate(one.assign(S1=1.0))[1] == paper.PARTLY       # 0.52 off: within 3 x 0.2
    assert evaluate(one.assign(S1=0.35))[1] == paper.NOT


def test_compare_command_reports_missing_studies(tmp_path, capsys):
    fig11_like(lambda a, t: 0.1).to_netcdf(tmp_path / "fig11.nc")
    out = tmp_path / "table.md"
    assert main(["compare", str(tmp_path), "-o", str(out)]) == 0
    table = out.read_text()
    rows = [line for line in table.splitlines() if line.startswith("| ") and "§" not in line]
    assert len(rows) == len(paper.CLAIMS)
    fig11_rows = [r for r in rows if "fig11.toml" in r]
    assert fig11_rows and all("not run" not in r for r in fig11_rows)
    assert all("not run" in r for r in rows if "fig13.toml" in r)
    assert main(["compare", str(tmp_path / "nope")]) == 2
