"""Bit-identity check of the kernel between two checkouts: run a fixed set of cases through the
public ``run_point`` and save (or compare) every trace, summary and final state.

    PYTHONPATH=<checkout A> python benchmarks/identity.py save A.npz
    PYTHONPATH=<checkout B> python benchmarks/identity.py compare A.npz

``compare`` exits 1 unless every array is ``np.array_equal`` (NaN equal to NaN) to the saved
one. The cases cover the switches a kernel change can reach: the benchmark's impact case
(contact switch firing), stick-slip without and with the Karnopp law, distinct and equal
impact phases, every waveform, an impact schedule, the deepest-cut rule, mud drag, imposed
channels, a one-node string and the massless bit.
"""
from __future__ import annotations

import sys

import numpy as np

from cpd_sweep.config import merged_params
from cpd_sweep.model.point import run_point
from cpd_sweep.model.solver import Output, Solver

IMPACT = {"axial_impact_amplitude": 5e3, "torsional_impact_amplitude": 1000.0,
          "impact_frequency": 20.0, "intrinsic_specific_energy": 120e6,
          "contact_stress": 120e6, "bit_mass": 3416.0, "bit_inertia": 13.8}
ONE_NODE = {"lumped": {"node_mass": [3416.0], "node_inertia": [13.8],
                       "element_axial_stiffness": [], "element_torsional_stiffness": []}}
CASES = {  # name: (preset, overrides, t_end s)
    "impact_81": (None, IMPACT, 1.0),
    "impact_81_phase": (None, dict(IMPACT, torsional_impact_phase=0.7), 1.0),
    "impact_rectified": (None, dict(IMPACT, impact_waveform="rectified_sine",
                                    element_length=100.0), 0.5),
    "impact_half_sine_schedule": (None, dict(IMPACT, impact_waveform="half_sine",
                                             impact_start_time=0.1, impact_ramp_time=0.05,
                                             impact_stop_time=0.3, element_length=100.0), 0.5),
    # `paper` from rest: stick-slip (stick 17 %, bounce 17 %, S2 17 % of the samples)
    "rest_stickslip": ("paper", {"initial_state": "rest"}, 4.0),
    "rest_karnopp": ("paper", {"initial_state": "rest", "static_friction": "karnopp"}, 4.0),
    "rest_impact_deepest": ("paper", {"initial_state": "rest", "axial_impact_amplitude": 3e4,
                                      "torsional_impact_amplitude": 1e3,
                                      "delay_rule": "deepest_cut", "deepest_cut_passes": 2}, 3.0),
    "bounce": ("paper", {"axial_impact_amplitude": 6e4, "torsional_impact_amplitude": 2e3}, 1.0),
    "stickslip_preset_impact": ("paper_stickslip", {"axial_impact_amplitude": 3e3,
                                                    "torsional_impact_amplitude": 500.0}, 1.0),
    "deepest_cut_drag": ("paper", dict(IMPACT, delay_rule="deepest_cut", deepest_cut_passes=3,
                                       bit_axial_drag=50.0, bit_torsional_drag=5.0,
                                       contact_switch="moving_down"), 1.0),
    "axial_imposed": ("paper", dict(IMPACT, axial_motion="imposed"), 0.5),
    "torsional_imposed": ("paper", dict(IMPACT, torsional_motion="imposed"), 0.5),
    "one_node": (None, dict(IMPACT, **ONE_NODE), 1.0),
    "massless_rest": ("paper", {"initial_state": "rest", "bit_model": "massless",
                                "axial_contact": "set_valued", "static_friction": "karnopp"},
                      4.0),
    "massless_impact": ("paper", {"bit_model": "massless", "axial_contact": "set_valued",
                                  "static_friction": "karnopp", "axial_impact_amplitude": 3e4,
                                  "torsional_impact_amplitude": 2e3}, 1.0),
}


def run_cases() -> dict:
    """Every array of every case, keyed ``case/what``."""
    out = {}
    for name, (preset, overrides, t_end) in CASES.items():
        p = merged_params(preset, overrides)
        r = run_point(p, Solver(dt=1e-4, t_end=t_end), Output(stride=1))
        out[f"{name}/traces"] = r.traces
        out[f"{name}/summary"] = r.summary
        out[f"{name}/y"] = r.final_state.y
        out[f"{name}/hist"] = r.final_state.hist
        out[f"{name}/status"] = np.array([int(r.status), r.history_out_of_range])
    return out


def compare(saved: dict, now: dict) -> list[str]:
    """Names of the arrays that differ (or are missing) between two :func:`run_cases`."""
    bad = [k for k in saved if k not in now
           or not np.array_equal(saved[k], now[k], equal_nan=True)]
    return bad + [k for k in now if k not in saved]


def main(argv) -> int:
    what, path = argv
    now = run_cases()
    if what == "save":
        np.savez(path, **now)
        return 0
    saved = dict(np.load(path))
    bad = compare(saved, now)
    print(f"{len(now)} arrays of {len(CASES)} cases: "
          + ("all bit-identical" if not bad else f"{len(bad)} differ: {bad}"))
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
