"""The benchmark suite's flags for figures that cannot be right (benchmarks/sanity.py), on
synthetic numbers: the impossible figures earlier runs printed are flagged, plausible ones are
not, and the report prints the reason instead of the figure. No timing."""
import os
import sys

BENCH = os.path.join(os.path.dirname(__file__), "..", "..", "benchmarks")
sys.path.insert(0, os.path.abspath(BENCH))

import sanity  # noqa: E402


def test_the_figures_earlier_runs_printed_are_flagged():
    assert sanity.above_ceiling(2.72, 15 / 8)  # quick mode: 2.72x against 1.875x
    assert sanity.negative(-0.08)  # quick mode: a negative overhead
    assert sanity.too_few_repeats(1)  # "medians of 1 repeat"
    # JiTCDDE full case: "0.026 s simulated in 0 s wall" (it failed after 0.4 s of 15 s)
    assert "NameError" in sanity.stopped_early(False, 0.4, 15.0, "NameError: x")
    assert sanity.unresolved_time(0.0)
    assert sanity.beats_bound(1.72, 2.11)  # "122 % of the L1 bound"
    assert sanity.drifted(3e2, 6.8e5)  # the JiTCDDE ratio, against the previous run's
    # an end-to-end overhead of separate runs on a host whose speed jumps by +-35 %
    assert "wider than the target 5 %" in sanity.too_noisy(-0.12, 0.31, 0.05)


def test_plausible_figures_pass():
    assert sanity.above_ceiling(1.85, 15 / 8) is None
    assert sanity.above_ceiling(1.88, 15 / 8) is None  # within the timing slack
    assert sanity.negative(0.12) is None and sanity.negative(-0.01) is None
    assert sanity.too_few_repeats(3) is None
    assert sanity.stopped_early(False, 15.02, 15.0) is None  # the budget ran out: a speed
    assert sanity.stopped_early(True, 0.4, 15.0) is None  # finished early: a speed
    assert sanity.unresolved_time(0.0009) is None
    assert sanity.beats_bound(2.5, 0.7) is None
    assert sanity.drifted(555.0, 587.0) is None and sanity.drifted(5.0, None) is None
    assert sanity.too_noisy(0.020, 0.045, 0.05) is None  # a spread within the target
    assert sanity.too_noisy(-0.3, 0.3, None) is None  # no target: nothing to judge
    assert sanity.first(None, None) is None and sanity.first(None, "b", "c") == "b"


def _run(budget_row):
    return {"mode": "full", "machine": {}, "gates": {},
            "kernel": [{"nodes": 81, "states": 324, "repeats": 7, "median_s": 0.086,
                        "steps_per_s": 1.16e6, "ns_per_step": 859.0,
                        "ns_per_state_step": 2.65}],
            "limits": {"bounds": {"port_bound_ns_per_state_step": 0.7}},
            "full_case": {"dt_auto": 1e-3, "ours_wall_per_simulated_s_auto": 8.6e-4,
                          "rows": [dict(method="JiTCDDE", nodes=81, rtol=1e-7, budget_s=15.0,
                                        **budget_row)]}}


def test_the_report_prints_the_reason_instead_of_a_failed_peer_run():
    import run
    failed = _run({"simulated_s": 0.026, "seconds": 0.4, "finished": False,
                   "message": "UnsuccessfulIntegration: step size", "wall_per_simulated_s": 15.4,
                   "speedup_vs_auto": 1.8e4})
    failed["flags"] = sanity.run_flags(failed)
    assert list(failed["flags"]) == ["full_case/JiTCDDE/81"]
    text = run.report(failed)
    assert "FLAGGED: stopped after 0.4 s of a 15 s budget" in text
    assert "1.8e+04x" not in text and "simulated in" not in text
    budget = _run({"simulated_s": 0.026, "seconds": 15.1, "finished": False, "message": None,
                   "wall_per_simulated_s": 587.0, "speedup_vs_auto": 6.8e5})
    budget["flags"] = sanity.run_flags(budget)
    assert budget["flags"] == {}
    assert "0.026 s simulated in 15.1 s wall" in run.report(budget)
    moved = sanity.run_flags(budget, previous=_run({"speedup_vs_auto": 3e2}))
    assert "off the previous run" in moved["full_case/JiTCDDE/81"]
