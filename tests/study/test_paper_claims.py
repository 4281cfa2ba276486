"""Trend words (cpd_sweep.study.trends) and the paper's claim table (cpd_sweep.study.paper) on
synthetic results whose answer is known by construction."""
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from cpd_sweep.cli import main
from cpd_sweep.study import paper, verdicts
from cpd_sweep.study.trends import shape_of, turning_index, turning_indices

X = np.linspace(0.0, 1.0, 9)
FIG11 = Path(__file__).resolve().parents[2] / "sweeps" / "fig11.toml"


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


def verdicts_of(ds):
    return {r.claim.text: r.verdict for r in paper.compare(ds)}


def test_fig11_claims_reproduced_when_built_in():
    # S1 falls then rises along Fa at Ft = 0.5, falls at Ft = 1, rises at Ft = 0; minimum over Ft
    # at 500 N m for 5 kN and at 1000 N m for 10 kN; CPD below pure axial at every Fa
    def s1(a, t):
        return {0.0: 0.3 + 0.05 * a, 0.5: 0.1 + 0.01 * (a - 5) ** 2, 1.0: 0.3 - 0.02 * a}[t] \
            if not (a == 5 and t == 1.0) else 0.2
    got = verdicts_of(fig11_like(s1))
    for text in ("Ft = 0: S1 rises with Fa", "Ft = 500 N m: S1 falls, then rises with Fa",
                 "Ft = 1000 N m: S1 falls with Fa", "optimum pairs (also abstract, conclusions)",
                 "CPD beats pure axial impact (lower S1)", "Ft = 0 N m: Sa rises with Fa"):
        assert got[text] == verdicts.REPRODUCED, text


def test_fig11_claims_fail_when_contradicted():
    got = verdicts_of(fig11_like(lambda a, t: 0.5 - 0.03 * a + 0.1 * t))  # S1 falls for every Ft
    assert got["Ft = 0: S1 rises with Fa"] == verdicts.NOT
    # a falling curve has only the first leg of "falls then rises": not even partly
    assert got["Ft = 500 N m: S1 falls, then rises with Fa"] == verdicts.NOT
    assert got["optimum pairs (also abstract, conclusions)"] == verdicts.NOT
    assert got["CPD beats pure axial impact (lower S1)"] == verdicts.NOT


def test_value_claim_tolerances():
    evaluate = verdicts.value("S1", 1.52, 0.2)
    one = xr.Dataset({"S1": ((), 1.6)})
    assert evaluate(one)[1] == verdicts.REPRODUCED
    assert evaluate(one.assign(S1=1.0))[1] == verdicts.PARTLY       # 0.52 off: within 3 x 0.2
    assert evaluate(one.assign(S1=0.35))[1] == verdicts.NOT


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
    assert main(["compare", str(tmp_path), "--robust", str(tmp_path / "nope")]) == 2
    assert main(["compare", str(tmp_path), "--robust", str(tmp_path), "-o", str(out)]) == 0
    assert "not robust: 0 of " in out.read_text()  # the same folder: every verdict holds


# --- each rule says "not" where the claim is false (issue 18) -----------------------------

def claim(text):
    return next(c for c in paper.CLAIMS if c.text == text)


def test_a_drift_of_small_steps_is_a_trend():
    # +4.7 % in 8 steps of 0.6 %: every step is below the 2 % tolerance, the total is not
    y = 0.116 * (1 + 0.047 * X)
    assert shape_of(y, verdicts.trend_tolerance(y)) == "rises"
    wiggle = 0.118 * (1 + 0.004 * np.sin(9 * X))  # 0.8 % up and down: flat
    assert shape_of(wiggle, verdicts.trend_tolerance(wiggle)) == "flat"


def test_turning_indices_of_an_n_shape():
    assert turning_indices(np.r_[0.0, 1.0, 2.0, 1.0, 0.5, 4.0], 1e-3) == [2, 4]


def test_shape_claim_partly_only_with_every_claimed_leg():
    rule = verdicts.trend("y", "x", "falls then rises")
    def on(y):
        return rule(xr.Dataset({"y": ("x", np.asarray(y, float))},
                               coords={"x": np.arange(len(y), dtype=float)}))[1]
    assert on([3.0, 2.0, 1.0, 2.0, 3.0]) == verdicts.REPRODUCED
    assert on([3.0, 2.0, 1.0, 2.0, 1.0]) == verdicts.PARTLY       # the two legs, then one more
    assert on([3.0, 2.0, 1.0, 0.5, 0.2]) == verdicts.NOT          # falls only
    assert on([1.0, 2.0, 3.0, 2.0, 1.0]) == verdicts.NOT


def fig13_like(sa, s1):
    f = np.array([10.0, 20.0, 30.0, 40.0, 50.0])
    d = ("impact_frequency",)
    zeros = np.zeros(5)
    return xr.Dataset({"Sa": (d, np.asarray(sa, float)), "S1": (d, np.asarray(s1, float)),
                       "axial_level": (d, zeros), "torsional_level": (d, zeros),
                       "status": (d, zeros.astype(np.int8)),
                       "axial_band": (d, np.full(5, "safe", object)),
                       "torsional_band": (d, np.full(5, "safe", object))},
                      coords={"impact_frequency": f}, attrs={"sweep_name": "fig13"})


def test_recommended_band_must_beat_every_frequency_outside():
    text = "10-30 Hz recommended (also conclusions)"
    # our fig13: the best (30 Hz) is inside, but 10 and 20 Hz score worse than 40 Hz
    ours = fig13_like([0.183, 0.118, 0.075, 0.140, 0.206], [0.018, 0.065, 0.055, 0.010, 0.007])
    assert verdicts_of(ours)[text] == verdicts.NOT
    good = fig13_like([0.05, 0.04, 0.06, 0.2, 0.3], [0.01, 0.01, 0.01, 0.05, 0.06])
    assert verdicts_of(good)[text] == verdicts.REPRODUCED


def test_turn_location_counts():
    text = "S1 over f: rises, then falls, turning at 40 Hz"
    at_20 = fig13_like(np.full(5, 0.1), [0.018, 0.065, 0.055, 0.010, 0.007])
    at_40 = fig13_like(np.full(5, 0.1), [0.01, 0.02, 0.03, 0.05, 0.02])
    assert verdicts_of(at_20)[text] == verdicts.PARTLY  # the right word, the turn at 20 Hz
    assert verdicts_of(at_40)[text] == verdicts.REPRODUCED
    n_text = "Sa over f: rises, falls at 40 Hz, rises again"
    assert verdicts_of(fig13_like([0.1, 0.2, 0.3, 0.1, 0.3], np.full(5, 0.01)))[n_text] == \
        verdicts.REPRODUCED
    assert verdicts_of(fig13_like([0.1, 0.3, 0.1, 0.2, 0.3], np.full(5, 0.01)))[n_text] == \
        verdicts.PARTLY  # N-shaped, but its minimum at 30 Hz
    assert verdicts_of(fig13_like([0.18, 0.12, 0.075, 0.14, 0.2], np.full(5, 0.01)))[n_text] \
        == verdicts.NOT  # falls then rises: the last two legs of an N only


def test_impact_bands_count_only_impact_points():
    ds = fig11_like(lambda a, t: 0.1)
    band = np.full((5, 3), "safe", object)
    band[0, 0] = "moderate"              # the no-impact point: not an impact case
    band[1, :] = band[0, 1:] = "moderate"  # 5 impact points moderate: 9 of 14 safe
    ds["torsional_band"] = (ds["S1"].dims, band)
    row = next(r for r in paper.compare(ds)
               if r.claim.text == "every impact case is safe (axial and torsional)")
    assert (row.ours, row.verdict) == ("9 of 14 points", verdicts.PARTLY)


def test_value_of_the_wrong_sign_is_not():
    evaluate = claim("CPD: lowest bit axial velocity").evaluate  # soft rock: 0.001 +- 0.0005
    def soft(v_min):
        return xr.Dataset({"bit_axial_velocity_min": ("mode", [0.00222, v_min])},
                          coords={"mode": ["none", "cpd"]})
    assert evaluate(soft(0.0012))[1] == verdicts.REPRODUCED
    assert evaluate(soft(0.0022))[1] == verdicts.PARTLY
    assert evaluate(soft(-0.0001))[1] == verdicts.NOT  # 0.0011 off, within 3 tolerances, but < 0


def along_mode(axis, values, **vars_by_mode):
    """A two-mode study (none, cpd) over ``axis``: vars_by_mode[name] = (none, cpd) curves."""
    dims = ("mode", axis)
    data = {k: (dims, np.array(v, dtype=object if isinstance(v[0][0], str) else float))
            for k, v in vars_by_mode.items()}
    data["status"] = (dims, np.zeros((2, len(values)), np.int8))
    return xr.Dataset(data, coords={"mode": ["none", "cpd"], axis: np.asarray(values, float)})


def test_cpd_above_none_rests_on_s1():
    text = "below 1500 m CPD's indices are slightly above non-impact's"
    lengths = [1000.0, 1200.0, 2000.0]
    sa = ([0.02, 0.02, 0.02], [0.1, 0.1, 0.1])  # the impacts shake the bit: trivially higher
    def run(s1):
        ds = along_mode("pipe_length", lengths, Sa=sa, S1=s1)
        return claim(text).evaluate(ds)[1]
    assert run(([0.3, 0.3, 0.3], [0.03, 0.03, 0.03])) == verdicts.NOT  # S1 lower: not, not partly
    assert run(([0.01, 0.01, 0.3], [0.02, 0.005, 0.03])) == verdicts.PARTLY
    assert run(([0.01, 0.01, 0.3], [0.02, 0.02, 0.03])) == verdicts.REPRODUCED


def test_moderate_then_severe_needs_both_stages():
    text = "non-impact: above 2000 m moderate, then severe"
    lengths = [1000.0, 2000.0, 2400.0, 2800.0]
    def run(none):
        bands = (none, ["safe"] * 4)
        return claim(text).evaluate(along_mode("pipe_length", lengths, torsional_band=bands))[1]
    assert run(["safe", "moderate", "moderate", "moderate"]) == verdicts.PARTLY  # never severe
    assert run(["safe", "moderate", "severe", "severe"]) == verdicts.REPRODUCED
    assert run(["safe", "severe", "moderate", "moderate"]) == verdicts.PARTLY   # the wrong order
    assert run(["safe", "safe", "moderate", "moderate"]) == verdicts.NOT


def test_stick_slip_removed_is_vacuous_without_stick():
    evaluate = claim("CPD: stick-slip removed").evaluate
    def hard(stick_none, stick_cpd):
        return xr.Dataset({"stick_fraction": ("mode", [stick_none, stick_cpd]),
                           "S2": ("mode", [0.0, 0.0])}, coords={"mode": ["none", "cpd"]})
    assert evaluate(hard(0.0, 0.0))[1] == verdicts.VACUOUS
    assert evaluate(hard(0.15, 0.0))[1] == verdicts.REPRODUCED
    assert evaluate(hard(0.15, 0.02))[1] == verdicts.NOT


def hard_traces(v_none, v_cpd, beat=0.002):
    """Bit displacement traces over 600 s (1 s samples): V t plus a bounded 90 s beat."""
    t = np.arange(0.0, 601.0)
    x = [v * t + beat * np.sin(2 * np.pi * t / 90.0 + phase)
         for v, phase in ((v_none, 0.0), (v_cpd, 2.0))]
    return xr.Dataset({"bit_axial_displacement": (("mode", "time"), np.array(x))},
                      coords={"mode": ["none", "cpd"], "time": t})


def test_rop_gain_by_penetration():
    evaluate = claim("CPD raises the rate of penetration (penetration over 180 s)").evaluate
    v0 = 0.0637 / 30
    assert evaluate(hard_traces(v0, v0))[1] == verdicts.NOT      # both V0 T: no gain
    assert evaluate(hard_traces(v0, 1.046 * v0))[1] == verdicts.REPRODUCED
    assert evaluate(hard_traces(v0, 1.02 * v0))[1] == verdicts.PARTLY


def test_weak_evidence_is_marked():
    assert claim("stick-slip frequency").evidence == (verdicts.FITTED,)
    assert verdicts.CONSTRUCTION in claim("CPD vs non-impact: no significant difference in "
                                       "displacement").evidence
    assert verdicts.TARGET in claim("CPD: highest bit speed").evidence
    assert all(k in verdicts.EVIDENCE for c in paper.CLAIMS for k in c.evidence)


def test_a_verdict_that_changes_with_the_setting_is_not_robust(tmp_path):
    base, half = tmp_path / "dt", tmp_path / "dt2"
    base.mkdir(), half.mkdir()
    attrs = {"solver": "RK4, t_end=600.0 s", "t_transient": 570.0}
    for folder, dt, slope in ((base, 1e-4, -0.02), (half, 5e-5, 0.02)):
        ds = fig11_like(lambda a, t: 0.2 + slope * a * t)  # S1 at Ft = 1 kN m falls, rises
        ds["dt"] = ds["S1"] * 0 + dt
        ds.attrs.update(attrs)
        ds.to_netcdf(folder / "fig11.nc")
    rows = {r.claim.text: r for r in paper.report(base, others=(half,))}
    optima = rows["optimum pairs (also abstract, conclusions)"]
    assert optima.robust == "robust"
    s1 = rows["Ft = 1000 N m: S1 falls with Fa"]
    assert s1.verdict == verdicts.REPRODUCED
    assert s1.robust.startswith("not robust: dt 5e-05 s, window 570-600 s: rises (")
    assert rows["stick-slip frequency"].robust == ""  # not run: nothing to check
    summary = paper.summary(list(rows.values()))
    assert "not robust: " in summary and "vacuous 0" in summary


def test_benefit_grows_needs_a_rising_positive_gain():
    text = "the benefit of CPD grows with string length"
    lengths = [1000.0, 1500.0, 2000.0, 2500.0]
    def run(none, cpd):
        return claim(text).evaluate(along_mode("pipe_length", lengths, S1=(none, cpd)))[1]
    cpd = [0.05, 0.05, 0.05, 0.05]
    assert run([0.1, 0.2, 0.3, 0.4], cpd) == verdicts.REPRODUCED
    assert run([0.1, 0.3, 0.2, 0.4], cpd) == verdicts.PARTLY   # up end to end, not monotone
    assert run([0.4, 0.3, 0.2, 0.1], cpd) == verdicts.NOT
    assert run([0.30, 0.33, 0.32, 0.301], cpd) == verdicts.NOT  # about constant


def fig12_like(s1_of, sa_of=lambda a, t: 0.05):
    """Fig. 12's grid (Fa 0, 5, 10 kN x Ft 0-1000 N m) with S1 = s1_of(Fa [kN], Ft [kN m])."""
    fa, ft = np.array([0.0, 5e3, 10e3]), np.linspace(0.0, 1000.0, 5)
    dims = ("axial_impact_amplitude", "torsional_impact_amplitude")
    grid = [(a / 1e3, t / 1e3) for a in fa for t in ft]
    return xr.Dataset({"S1": (dims, np.reshape([s1_of(*g) for g in grid], (3, 5))),
                       "Sa": (dims, np.reshape([sa_of(*g) for g in grid], (3, 5)))},
                      coords={dims[0]: fa, dims[1]: ft}, attrs={"sweep_name": "fig12"})


def test_minimum_of_s1_must_move_to_larger_ft():
    text = "the Ft of the S1 minimum grows with Fa"
    grows = fig12_like(lambda a, t: 0.1 + (t - 0.25 - a / 20) ** 2)  # minima 250, 500 N m
    same = fig12_like(lambda a, t: 0.1 + (t - 0.5) ** 2)
    monotone = fig12_like(lambda a, t: 0.1 + 0.1 * t)
    assert verdicts_of(grows)[text] == verdicts.REPRODUCED
    assert verdicts_of(same)[text] == verdicts.NOT
    assert verdicts_of(monotone)[text] == verdicts.NOT


def test_cpd_sa_above_pure_torsional():
    text = "CPD gives higher Sa than pure torsional impact"
    assert verdicts_of(fig12_like(lambda a, t: 0.1, lambda a, t: 0.03 + 0.02 * a))[text] == \
        verdicts.REPRODUCED
    assert verdicts_of(fig12_like(lambda a, t: 0.1, lambda a, t: 0.2 - 0.01 * a))[text] == verdicts.NOT


def test_penetration_bounce_and_reverse_rotation_rules():
    equal = claim("CPD vs non-impact: no significant difference in displacement").evaluate
    bounce = claim("non-impact: bit bounce (off bottom part of the time)").evaluate
    reverse = claim("non-impact: stick-slip with reverse rotation").evaluate
    def two(**v):
        return xr.Dataset({k: ("mode", np.asarray(x, float)) for k, x in v.items()},
                          coords={"mode": ["none", "cpd"]})
    assert equal(two(penetration=[0.0666, 0.0667]))[1] == verdicts.REPRODUCED
    assert equal(two(penetration=[0.0637, 0.0700]))[1] == verdicts.NOT  # 10 % apart
    assert bounce(two(bounce_fraction=[0.05, 0.0]))[1] == verdicts.REPRODUCED
    assert bounce(two(bounce_fraction=[0.0, 0.0]))[1] == verdicts.NOT
    # one sample off bottom in a 30 s window at dt = 5e-5 s is chatter, not bounce
    assert bounce(two(bounce_fraction=[1.7e-6, 0.0]))[1] == verdicts.NOT
    assert reverse(two(stick_fraction=[0.15, 0.0], S2=[10.0, 0.0]))[1] == verdicts.REPRODUCED
    assert reverse(two(stick_fraction=[0.15, 0.0], S2=[0.0, 0.0]))[1] == verdicts.NOT  # forward
    assert reverse(two(stick_fraction=[0.0, 0.0], S2=[0.0, 0.0]))[1] == verdicts.NOT
    # a few samples stuck or backwards (below 0.1 % of the window) are not a phase
    assert reverse(two(stick_fraction=[2e-5, 0.0], S2=[10.0, 0.0]))[1] == verdicts.NOT
    assert reverse(two(stick_fraction=[0.15, 0.0], S2=[0.002, 0.0]))[1] == verdicts.NOT


def test_compare_on_a_rival_preset_needs_the_preset_named(tmp_path, capsys):
    """The shipped sweep on another preset is judged only with ``--preset`` naming it, and a
    file on the shipped preset is refused under another one."""
    rival, own = tmp_path / "rival", tmp_path / "own"
    rival.mkdir(), own.mkdir()
    ds = fig11_like(lambda a, t: 0.1)
    ds.to_netcdf(own / "fig11.nc")
    toml = FIG11.read_text().replace('preset = "paper"', 'preset = "paper_stickslip"')
    assert toml != FIG11.read_text()
    ds.assign_attrs(sweep_toml=toml).to_netcdf(rival / "fig11.nc")
    capsys.readouterr()
    assert main(["compare", str(rival)]) == 2
    assert "preset 'paper_stickslip', not 'paper'" in capsys.readouterr().err
    assert main(["compare", str(rival), "--preset", "paper_stickslip"]) == 0
    assert main(["compare", str(own), "--preset", "paper_stickslip"]) == 2
    assert "on preset 'paper_stickslip' (it has preset 'paper'" in capsys.readouterr().err
    # its dt/2 run, where S1 at Ft = 1 kN m falls instead of staying flat: not robust
    half = tmp_path / "rival_dt2"
    half.mkdir()
    fig11_like(lambda a, t: 0.3 - 0.02 * a * t).assign_attrs(sweep_toml=toml).to_netcdf(
        half / "fig11.nc")
    assert main(["compare", str(rival), "--preset", "paper_stickslip", "--robust",
                 str(half)]) == 0
    out = capsys.readouterr().out
    row = next(line for line in out.splitlines() if "Ft = 1000 N m: S1 falls" in line)
    assert "| not | " in row and "not robust: " in row and "falls (" in row
    assert "not robust: " in out and "not robust: 0 of " not in out
