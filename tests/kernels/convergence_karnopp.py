"""Step convergence of the Karnopp stick law (docs/model.md, "Options of the reference models").

    python tests/kernels/convergence_karnopp.py            # both tables (about 5 min, 1 core)
    python tests/kernels/convergence_karnopp.py oscillator # the textbook oscillator only

Not a test module (no ``test_`` prefix); tests/kernels/test_reference_options.py asserts the
oscillator at one step. Prints, as dt halves: the oscillator's stick time, slip time and peak
speed against their closed form (``stick_slip_oscillator.py``), and the ``paper`` preset from
rest (0-10 s) with ``static_friction = "karnopp"``: its stick-slip summaries and the sign
changes of the bit speed while it is slower than the stick threshold (the chatter), beside the
same without the option.
"""
from __future__ import annotations

import sys

import numpy as np
from stick_slip_oscillator import closed_form, measured

from cpd_sweep.config import preset_values
from cpd_sweep.model.metrics import SUMMARY_NAMES
from cpd_sweep.model.params import make_params
from cpd_sweep.model.point import run_point
from cpd_sweep.model.solver import Output, Solver
from cpd_sweep.physics.layout import TRACE_NAMES

METRICS = ("S1", "stick_fraction", "S2", "bounce_fraction", "stick_slip_frequency")


def oscillator_table(dts=(4e-4, 2e-4, 1e-4, 5e-5, 2.5e-5)):
    want = closed_form()
    print("| dt [s] | stick time [s] | slip time [s] | peak speed [rad/s] | relative errors |")
    print("|---|---|---|---|---|")
    print(f"| closed form | {want[0]:.6g} | {want[1]:.6g} | {want[2]:.6g} | |")
    for dt in dts:
        got = measured(dt)
        err = ", ".join(f"{g / w - 1:.1e}" for g, w in zip(got, want))
        print(f"| {dt:g} | {got[0]:.6g} | {got[1]:.6g} | {got[2]:.6g} | {err} |")


def chatter(r, threshold):
    """Sign changes of the bit speed between consecutive steps slower than ``threshold``."""
    om = r.traces[TRACE_NAMES.index("bit_rotary_speed")]
    slow = (np.abs(om[1:]) < threshold) & (np.abs(om[:-1]) < threshold)
    return int(np.sum((np.sign(om[1:]) != np.sign(om[:-1])) & slow))


def paper_table(dts=(2e-4, 1e-4, 5e-5, 2.5e-5), t_end=10.0):
    print("| law | dt [s] | " + " | ".join(METRICS) + " | chatter (sign changes) |")
    print("|---|---|" + "---|" * (len(METRICS) + 1))
    for law in ("none", "karnopp"):
        for dt in dts:
            p = make_params(dict(preset_values("paper"), initial_state="rest",
                                 static_friction=law))
            r = run_point(p, Solver(dt=dt, t_end=t_end), Output(stride=1))
            s = dict(zip(SUMMARY_NAMES, r.summary))
            vals = " | ".join(f"{s[m]:.6g}" for m in METRICS)
            print(f"| {law} | {dt:g} | {vals} | {chatter(r, p.stick_threshold)} |", flush=True)


if __name__ == "__main__":
    which = sys.argv[1:] or ["oscillator", "paper"]
    if "oscillator" in which:
        oscillator_table()
    if "paper" in which:
        paper_table()
