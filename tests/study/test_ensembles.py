"""Initial-state ensembles (issue 11 item 4): a label axis over starts (seeds of several sizes and
signs, rest, rolling, a saved stick-slip state) runs in a sweep, each point as the same run
alone, and study.ensembles counts the starts that end in stick-slip."""
import numpy as np
import pytest
import xarray as xr

from cpd_sweep.config import merged_params
from cpd_sweep.io import write_netcdf
from cpd_sweep.model.regime import REGIMES, UNKNOWN, regime_code
from cpd_sweep.model.solver import Output, Solver
from cpd_sweep.run import simulate
from cpd_sweep.study.ensembles import ensemble, start_dim, stick_slip_fraction

STEADY, TORSIONAL, STICK = (regime_code(r) for r in REGIMES)


def hand_made():
    """regime over (Fa, start): Fa = 0 all stick; 5 kN split 2 of 4 (one unknown); 10 kN none
    known; 20 kN all steady."""
    reg = np.array([[STICK, STICK, STICK, STICK],
                    [STICK, STEADY, UNKNOWN, TORSIONAL],
                    [UNKNOWN, UNKNOWN, UNKNOWN, UNKNOWN],
                    [STEADY, STEADY, STEADY, STEADY]], dtype=np.int8)
    coords = {"axial_impact_amplitude": [0.0, 5e3, 1e4, 2e4],
              "start": ["a", "b", "c", "d"],
              "initial_state": ("start", ["steady", "steady", "rest", "rolling"])}
    return xr.Dataset({"regime": (("axial_impact_amplitude", "start"), reg)}, coords=coords)


def test_fractions_of_a_hand_made_ensemble():
    ds = hand_made()
    assert start_dim(ds) == "start"
    out = ensemble(ds)
    np.testing.assert_equal(out["stick_slip_fraction"].values, [1.0, 1 / 3, np.nan, 0.0])
    np.testing.assert_equal(out["steady_fraction"].values, [0.0, 1 / 3, np.nan, 1.0])
    np.testing.assert_equal(out["torsional_oscillation_fraction"].values,
                            [0.0, 1 / 3, np.nan, 0.0])
    assert out["n_starts"].values.tolist() == [4, 3, 0, 4]
    assert out["starts_agree"].values.tolist() == [True, False, False, True]
    assert out["stick_slip_fraction"].dims == ("axial_impact_amplitude",)
    assert stick_slip_fraction(ds.transpose("start", ...)).equals(out["stick_slip_fraction"])
    with pytest.raises(ValueError, match="no axis over initial states"):
        start_dim(ds.drop_vars("initial_state"))
    with pytest.raises(ValueError, match="dim = 'seed': not a dimension"):
        ensemble(ds, "seed")


def test_regime_classified_when_the_file_has_none():
    ds = hand_made().drop_vars("regime")
    shape = (4, 4)
    ds["stick_fraction"] = (("axial_impact_amplitude", "start"), np.zeros(shape))
    ds["S1_slow"] = (("axial_impact_amplitude", "start"), np.full(shape, 0.3))
    ds["S2"] = ds["bounce_fraction"] = ds["stick_fraction"]
    ds["stick_fraction"][0, 1] = 0.2
    out = ensemble(ds)
    assert out["stick_slip_fraction"].values.tolist() == [0.25, 0.0, 0.0, 0.0]
    assert out["torsional_oscillation_fraction"].values.tolist() == [0.75, 1.0, 1.0, 1.0]
    with pytest.raises(ValueError, match="no regime variable and no S1_slow"):
        ensemble(ds.drop_vars(["S1_slow"]))


CHEAP = {"element_length": 100.0, "bit_mass": 1000.0, "bit_inertia": 5.0}  # 21 nodes
DT, T_END, T_TRANSIENT = 1e-4, 1.5, 0.5
LABELS = ["seed_p05", "seed_m05", "seed_p3", "seed_m3", "rest", "rolling", "saved"]
STATES = ["steady"] * 4 + ["rest", "rolling", "file"]
SEEDS = [0.5, -0.5, 3.0, -3.0, 0.0, 0.0, 0.0]


def test_sweep_over_starts_and_its_stick_slip_fraction(tmp_path):
    from cpd_sweep.sweep.engine import execute
    from cpd_sweep.sweep.sweepfile import parse_sweep
    saved = simulate(merged_params("paper", dict(CHEAP, initial_state="rest")),
                     Solver(dt=DT, t_end=0.5), Output(stride=0))
    assert float(saved["stick_fraction"]) > 0   # a developed stick-slip state to start from
    path = write_netcdf(saved, tmp_path / "stuck.nc")
    q = '", "'
    text = (f'[sweep]\nname = "starts"\npreset = "paper"\n[params]\n'
            + "".join(f"{k} = {v}\n" for k, v in CHEAP.items())
            + f'[axes]\naxial_impact_amplitude = [0.0, 5e3]\n'
            f'[axes.start]\nlabels = ["{q.join(LABELS)}"]\n'
            f'initial_state = ["{q.join(STATES)}"]\n'
            f'initial_bit_rotary_speed_perturbation = {SEEDS}\n'
            f'[solver]\ndt = {DT}\nt_end = {T_END}\nt_transient = {T_TRANSIENT}\n'
            f'[initial]\nfrom_file = "{path}"\n')
    ds = execute(parse_sweep(text), tmp_path / "s.nc", scheduler="synchronous",
                 quiet=True).dataset
    assert ds["regime"].dims == ("axial_impact_amplitude", "start")
    assert ds["initial_state"].values.tolist() == STATES
    assert ds["regime"].attrs["flag_meanings"].startswith("unknown steady")
    for fa in (0.0, 5e3):
        for label, state, seed in zip(LABELS, STATES, SEEDS):
            params = dict(CHEAP, axial_impact_amplitude=fa, initial_state=state,
                          initial_bit_rotary_speed_perturbation=seed)
            alone = simulate(merged_params("paper", params),
                             Solver(dt=DT, t_end=T_END, t_transient=T_TRANSIENT),
                             Output(stride=0), initial=path if state == "file" else None)
            got = ds.sel(axial_impact_amplitude=fa, start=label)
            for var in ("S1", "S1_slow", "growth_rate", "stick_fraction", "regime"):
                assert got[var].values == alone[var].values, (fa, label, var)
    # the fraction counted independently from the per-point regimes
    counted = (ds["regime"] == STICK).mean("start").values
    frac = stick_slip_fraction(ds)
    assert frac.values.tolist() == counted.tolist()
    assert 0.0 < counted.min() and counted.max() < 1.0   # the start decides, somewhere
    assert ensemble(ds)["starts_agree"].values.tolist() == [False, False]
