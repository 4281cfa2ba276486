"""cpd_sweep beside the distributed reference model of Aarsnes and van de Wouw (2019),
run in Octave on its own main case (tests/data/reference_atds/README.md says how): natural
frequencies, the regime of the 30 rpm main case and of its 20 rpm variant, the cycle frequency
at 20 rpm.

Tolerances and the two known disagreements: docs/validation.md, "Side by side with a
distributed reference model". The regime checks are ``xfail(strict=True)``: the
models disagree there today (measured, explained in the docs), and a change that makes them
agree turns the test red so that the docs get updated.
"""
import csv
import functools
import json
import math
from pathlib import Path

import numpy as np
import pytest
from reference_atds_case import reference_case, window_metrics

from cpd_sweep.model.chain import build_chain
from cpd_sweep.model.point import run_point
from cpd_sweep.model.solver import Output, Solver
from cpd_sweep.model.stability import channel_eigenvalues
from cpd_sweep.physics.layout import TRACE_NAMES

DATA = Path(__file__).resolve().parents[1] / "data" / "reference_atds"
CASES = json.loads((DATA / "cases.json").read_text())
# the lumped chain's modes k = 1 .. 4 of each channel: discretisation error (kappa h)^2 / 24
# (0.078 % at k = 4 for h = 25 m) plus the top spring's compliance (5e-5)
MODES, FREQUENCY_TOLERANCE = 4, 1e-3
# the 20 rpm cycle's frequency: 2.0 % apart at dt = 5e-5 and 2.5e-5 s (docs)
CYCLE_FREQUENCY_TOLERANCE = 0.05


def reference_frequencies(channel):
    with open(DATA / "natural_frequencies.csv") as f:
        rows = [r for r in csv.DictReader(f) if r["channel"] == channel]
    return np.array([float(r["frequency_hz"]) for r in rows])[:MODES]


@pytest.mark.parametrize("channel", ["axial", "torsional"])
def test_natural_frequencies_match_the_distributed_string(channel):
    """The undamped chain with the bit law off (the reference's free, massless bit end and
    its imposed top velocity: our stiff top spring) against the peaks of the reference's own
    transfer functions: the first four modes to 0.1 %."""
    p = reference_case(30.0)
    c = build_chain(p)
    inertia, stiffness, top = ((c.mass, c.axial_stiffness, p.top_axial_stiffness)
                               if channel == "axial" else
                               (c.inertia, c.torsional_stiffness, p.top_torsional_stiffness))
    ev = channel_eigenvalues(inertia, stiffness, 0.0 * stiffness, top, 0.0)
    ours = np.sort(ev.imag[ev.imag > 0])[:MODES] / (2 * math.pi)
    ref = reference_frequencies(channel)
    assert ref.size == MODES
    np.testing.assert_allclose(ours, ref, rtol=FREQUENCY_TOLERANCE)


@pytest.mark.parametrize("case", ["main_30rpm", "rpm_20"])
def test_stored_traces_give_the_stored_metrics(case):
    """The decimated reference traces, through today's ``window_metrics``, give the metrics
    stored from the full 3 ms records: the regime, and the cycle frequency, S1 and peak to
    1 % (measured: 0.03 %, 0.004 %, 0; the trace keeps every 3rd or 10th sample)."""
    ref = CASES[case]
    with open(DATA / ref["trace"]) as f:
        a = np.array([[float(v) for v in r.values()] for r in csv.DictReader(f)])
    got = window_metrics(a[:, 0], a[:, 1], a[:, 2], ref["rpm"] * math.pi / 30, *ref["window"])
    want = ref["window_metrics"]
    assert got["regime"] == want["regime"]
    for key in ("rotary_frequency", "S1", "peak_bit_speed"):
        assert got[key] == pytest.approx(want[key], rel=0.01), key


@functools.lru_cache(maxsize=None)
def run_ours(case, dt):
    """Our run of a reference case: the lumped chain from the ``rolling`` start (the string
    turning at Omega0, the bit about to stick: the built start closest to the reference's),
    over the reference's run length, metrics over the same window."""
    ref = CASES[case]
    p = reference_case(ref["rpm"], initial_state="rolling")
    r = run_point(p, Solver(dt=dt, t_end=ref["t_end"]), Output(stride=round(3e-3 / dt)))
    tr = {k: r.traces[i] for i, k in enumerate(TRACE_NAMES)}
    return ref["window_metrics"], window_metrics(
        tr["time"], tr["bit_axial_velocity"], tr["bit_rotary_speed"], p.rotary_speed,
        *ref["window"])


@pytest.mark.xfail(strict=True, reason="known disagreement: the reference drills steadily, "
                   "we find a 5.9 Hz axial limit cycle (docs/validation.md, side by side)")
def test_main_case_regime():
    """The 30 rpm main case (our regime is the same at dt = 1e-4, 5e-5 and 2.5e-5 s)."""
    ref, ours = run_ours("main_30rpm", 1e-4)
    assert ours["regime"] == ref["regime"]


def test_20rpm_cycle_frequency():
    """At 20 rpm both bits oscillate in a coupled cycle near the second torsional mode: its
    frequency (the rotary speed's spectral peak over 80-100 s) to 5 %. Measured -2.0 % at
    this step and at 2.5e-5 s (-8.2 % at 1e-4 s). The frequency is locked to the delay (0.9
    of the blade-passing frequency in both): it checks the regenerative mechanism, not the
    string's stiffness. The regime: ``test_20rpm_regime``."""
    ref, ours = run_ours("rpm_20", 5e-5)
    assert ref["regime"] == "stick_slip"
    assert ours["rotary_frequency"] == pytest.approx(ref["rotary_frequency"],
                                                     rel=CYCLE_FREQUENCY_TOLERANCE)


@pytest.mark.xfail(strict=True, reason="known disagreement: the reference stick-slips at "
                   "20 rpm, ours oscillates without sticking at dt <= 5e-5 s (docs/validation.md,"
                   " side by side)")
def test_20rpm_regime():
    """The 20 rpm regime at dt = 5e-5 s (the same at 2.5e-5 s; at 1e-4 s ours sticks)."""
    ref, ours = run_ours("rpm_20", 5e-5)
    assert ours["regime"] == ref["regime"]
