"""The regime of a run (issue 11 item 4): the rules on hand-made summaries, on synthetic bit
speeds through both metric implementations, and on the three regimes of the issue's table
(preset paper, hard rock)."""
import math

import numpy as np
import pytest
from test_metrics import OMEGA0, run, signals, square_stick_slip, summarize  # noqa: F401

from cpd_sweep.config import merged_params
from cpd_sweep.model.regime import (
    REGIMES,
    TORSIONAL_MIN_S1_SLOW,
    UNKNOWN,
    classify,
    regime_attrs,
    regime_code,
)
from cpd_sweep.model.solver import Output, Solver
from cpd_sweep.run import simulate

STEADY, TORSIONAL, STICK = (regime_code(r) for r in REGIMES)


def test_rules_on_given_summaries():
    nan = math.nan
    summary = {  # columns: stuck; swinging; calm; at the threshold; undefined; stuck, no S1_slow
        "stick_fraction": np.array([0.2, 0.0, 0.0, 0.0, nan, 1e-6]),
        "S1_slow": np.array([1.1, 0.35, 0.05, TORSIONAL_MIN_S1_SLOW, nan, nan]),
        "S2": np.array([3.0, 0.0, 0.0, 0.0, nan, 0.0]),
        "bounce_fraction": np.array([0.0, 0.1, 0.0, 0.0, nan, 0.0]),
    }
    got = classify(summary)
    assert got["regime"].tolist() == [STICK, TORSIONAL, STEADY, TORSIONAL, UNKNOWN, STICK]
    assert got["backward_rotation"].tolist() == [1, 0, 0, 0, UNKNOWN, 0]
    assert got["bit_bounce"].tolist() == [0, 1, 0, 0, UNKNOWN, 0]
    assert all(v.dtype == np.int8 for v in got.values())
    scalar = classify({k: float(v[1]) for k, v in summary.items()})
    assert int(scalar["regime"]) == TORSIONAL
    attrs = regime_attrs("regime")
    assert attrs["flag_values"].tolist() == [-1, 0, 1, 2]
    assert attrs["flag_meanings"].split() == ["unknown", "steady", "torsional_oscillation",
                                              "stick_slip"]
    with pytest.raises(ValueError, match="regime 'chaos': unknown"):
        regime_code("chaos")


def regime_of(summarize, t, s, **kw):
    return int(classify(run(summarize, t, s, **kw))["regime"])


def test_regimes_of_synthetic_bit_speeds(summarize):
    dt, f = 1e-3, 20.0
    t, s = signals(20000, dt)
    # a +-15 % impact ripple alone: the raw S1 (0.15) is above the threshold, the slow one 0
    s["w"] = OMEGA0 * (1.0 + 0.15 * np.sin(2 * np.pi * f * t))
    r = run(summarize, t, s, slow_samples=1.0 / (f * dt))
    assert r["S1"] > TORSIONAL_MIN_S1_SLOW > r["S1_slow"]
    assert regime_of(summarize, t, s, slow_samples=1.0 / (f * dt)) == STEADY
    # plus a slow +-20 % swing: torsional oscillation
    s["w"] = s["w"] + 0.2 * OMEGA0 * np.sin(2 * np.pi * 0.25 * t)
    assert regime_of(summarize, t, s, slow_samples=1.0 / (f * dt)) == TORSIONAL
    # square-wave stick-slip (stuck at 0.02 rad/s 3 s of every 8)
    t, s = square_stick_slip()
    assert regime_of(summarize, t, s) == STICK


def paper_run(t_end, window, **over):
    ds = simulate(merged_params("paper", over),
                  Solver(dt=1e-4, t_end=t_end, t_transient=t_end - window), Output(stride=0))
    return ds


@pytest.mark.needs_jit  # minutes in pure Python (NUMBA_DISABLE_JIT)
@pytest.mark.parametrize("start, impact, t_end, window, regime", [
    # steady + 0.5 rad/s seed with CPD (5 kN, 1 kN m, 20 Hz): the seed decays (S1_slow 0.014)
    ({"initial_bit_rotary_speed_perturbation": 0.5}, True, 30.0, 10.0, STEADY),
    # the same without impact: the 0.25 Hz torsional mode grows (S1_slow 0.09 at 60-80 s,
    # 0.17 at 100-120 s, 0.39 at 270-300 s) and never sticks
    ({"initial_bit_rotary_speed_perturbation": 0.5}, False, 120.0, 20.0, TORSIONAL),
    # from rest without impact: stick-slip at once (22 % stuck, backwards, off bottom)
    ({"initial_state": "rest"}, False, 30.0, 10.0, STICK),
])
def test_three_regimes_of_the_issue_table(start, impact, t_end, window, regime):
    cpd = {"axial_impact_amplitude": 5e3, "torsional_impact_amplitude": 1e3} if impact else {}
    ds = paper_run(t_end, window, **start, **cpd)
    assert int(ds["regime"]) == regime, (float(ds["S1_slow"]), float(ds["stick_fraction"]))
    assert ds["regime"].dtype == np.int8 and ds["regime"].attrs["flag_meanings"]
    if regime == STICK:
        assert int(ds["backward_rotation"]) == 1 and int(ds["bit_bounce"]) == 1
    else:
        assert int(ds["backward_rotation"]) == 0 and int(ds["bit_bounce"]) == 0
    if impact:  # the raw S1 carries the 20 Hz ripple, S1_slow does not
        assert float(ds["S1"]) > 2.0 * float(ds["S1_slow"])
