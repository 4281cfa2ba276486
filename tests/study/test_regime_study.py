"""Regime classification, the fraction of starts that stick, and the cure time, on synthetic
Datasets whose answers are known by construction (study/regime.py)."""
import numpy as np
import pytest
import xarray as xr

from cpd_sweep.study.regime import (NO_STICK, STICK_SLIP, UNKNOWN, classify, cure_times,
                                    fraction_sticking, majority)

FA, FT = "axial_impact_amplitude", "torsional_impact_amplitude"
STARTS = ["steady_seed+0.5", "rest", "stickslip"]


def ensemble(stick_fraction, status=None):
    """A Fa(2) x Ft(2) x start(3) result with the given stick fractions."""
    sf = np.asarray(stick_fraction, dtype=float)
    coords = {FA: [0.0, 5e3], FT: [0.0, 1e3], "start": STARTS,
              "initial_state": ("start", ["steady", "rest", "file"])}
    dims = (FA, FT, "start")
    data = {"stick_fraction": (dims, sf), "S1": (dims, 1.1 * (sf > 0) + 0.05)}
    if status is not None:
        data["status"] = (dims, np.asarray(status, dtype=np.int8))
    return xr.Dataset(data, coords=coords)


# cell (0, 0): every start sticks; (0, 1): only the stick-slip start; (1, 0): none;
# (1, 1): rest and stickslip stick, the steady start does not
SF = [[[0.2, 0.18, 0.19], [0.0, 0.0, 0.05]],
      [[0.0, 0.0, 0.0], [0.0, 0.01, 0.2]]]


def test_stick_fraction_above_zero_is_stick_slip():
    names = classify(ensemble(SF))
    assert names.sel({FA: 0.0, FT: 0.0}).values.tolist() == [STICK_SLIP] * 3
    assert names.sel({FA: 5e3, FT: 0.0}).values.tolist() == [NO_STICK] * 3
    assert names.sel({FA: 0.0, FT: 1e3}).values.tolist() == [NO_STICK, NO_STICK, STICK_SLIP]


def test_fraction_of_starts_that_stick_per_cell():
    frac = fraction_sticking(ensemble(SF))
    assert frac.dims == (FA, FT)
    np.testing.assert_allclose(frac.values, [[1.0, 1 / 3], [0.0, 2 / 3]])


def test_failed_points_are_unknown_and_left_out_of_the_fraction():
    status = np.zeros((2, 2, 3))
    status[0, 1, 2] = 2          # the only sticking start of that cell failed
    status[1, 0, :] = 1          # every start of that cell went non-finite
    ds = ensemble(SF, status)
    names = classify(ds)
    assert names.values[0, 1, 2] == UNKNOWN
    frac = fraction_sticking(ds)
    assert frac.values[0, 1] == 0.0 and np.isnan(frac.values[1, 0])
    sf = np.array(SF)
    sf[1, 1, 0] = np.nan
    assert classify(ensemble(sf)).values[1, 1, 0] == UNKNOWN


def test_majority_and_agreement():
    best, agree = majority(classify(ensemble(SF)), "start")
    assert best.values.tolist() == [[STICK_SLIP, NO_STICK], [NO_STICK, STICK_SLIP]]
    assert agree.values.tolist() == [[True, False], [True, False]]
    # a tie goes to stick-slip (the worse case for a driller)
    tie = classify(ensemble(SF)).isel(start=[0, 2])
    best, agree = majority(tie, "start")
    assert best.values[0, 1] == STICK_SLIP and not agree.values[0, 1]


def test_a_regime_summary_with_cf_flags_takes_over():
    from cpd_sweep.model.regime import regime_attrs
    ds = ensemble(SF)
    flags = np.zeros(ds["stick_fraction"].shape, dtype=np.int8)   # steady
    flags[0, 0, :] = 2                                             # stick_slip
    flags[1, 1, 0] = 1                                             # torsional_oscillation
    flags[1, 0, 1] = -1                                            # unknown
    ds["regime"] = (ds["stick_fraction"].dims, flags, regime_attrs("regime"))
    names = classify(ds)
    assert names.values[0, 0, 0] == STICK_SLIP and names.values[1, 1, 0] == \
        "torsional oscillation" and names.values[0, 1, 2] == "steady"
    assert names.values[1, 0, 1] == UNKNOWN
    # stick-slip by the regime counts as sticking; stick_fraction is ignored now
    np.testing.assert_allclose(fraction_sticking(ds).values, [[1.0, 0.0], [0.0, 0.0]])


def test_missing_inputs_are_named():
    with pytest.raises(KeyError, match="stick_fraction"):
        classify(xr.Dataset({"S1": ("x", [1.0])}))
    with pytest.raises(KeyError, match="no dimension 'seed'.*start"):
        fraction_sticking(ensemble(SF), "seed")


def speed_traces():
    """Bit speed [rad/s] on 0-100 s every 0.01 s, CPD on at t_on = 40 s, for three points:
    sticks until 52.3 s then steady; sticks to the end; never sticks after t_on."""
    t = np.round(np.arange(0, 100.001, 0.01), 2)
    stickslip = 12.57 * (1 + np.sin(2 * np.pi * 0.25 * t))  # 0 once per 4 s cycle ...
    stickslip = np.where(np.sin(2 * np.pi * 0.25 * t) < -0.9, 0.0, stickslip)  # ... held there
    cured = np.where(t <= 52.3, stickslip, 12.57)
    cured[np.isclose(t, 52.3)] = 0.0
    clean = np.where(t < 40.0, stickslip, 12.57)
    data = np.stack([cured, stickslip, clean])
    return xr.DataArray(data, dims=("case", "time"), coords={"time": t,
                                                             "case": ["cured", "stuck", "clean"]})


def test_cure_time_is_the_last_stick_after_t_on():
    cure = cure_times(speed_traces(), t_on=40.0, window=30.0)
    assert cure.sel(case="cured") == pytest.approx(12.3)
    assert np.isinf(cure.sel(case="stuck"))
    assert cure.sel(case="clean") == 0.0
    bad = speed_traces().copy()
    bad[0, 9000] = np.nan
    assert np.isnan(cure_times(bad, 40.0).sel(case="cured"))
    with pytest.raises(ValueError, match="outside the record"):
        cure_times(speed_traces(), t_on=150.0)


def test_report_tables():
    from cpd_sweep.study.regime import report
    rows = report(ensemble(SF)).splitlines()
    assert rows[0] == ("| Fa [kN] | Ft [kN m] | steady_seed+0.5 | rest | stickslip | "
                       "fraction that stick |")
    assert rows[3] == ("| 0 | 1 | no stick-slip (S1 0.05) | no stick-slip (S1 0.05) | "
                       "stick-slip (S1 1.15) | 0.33 |")
    speed = speed_traces().rename(case=FA).assign_coords({FA: [0.0, 5e3, 1e4]})
    speed = speed.expand_dims({FT: [0.0]}).transpose(FA, FT, "time")
    dims = (FA, FT)
    ds = xr.Dataset({"bit_rotary_speed": speed, "stick_fraction": (dims, [[0.0], [0.2], [0.0]]),
                     "S1": (dims, np.full((3, 1), 0.5)),
                     "bounce_fraction": (dims, np.full((3, 1), 0.1)),
                     "Sa": (dims, np.full((3, 1), 0.3))})
    rows = report(ds, t_on=40.0).splitlines()
    assert rows[2] == "| 0 | 0 | no stick-slip | 0.500 | 0.0 | 12.3 | 10.0 | 0.300 |"
    assert rows[3].split(" | ")[5] == "still sticks" and rows[4].split(" | ")[5] == "0.0"
