"""Step convergence where the switches fire: the stick-slip summaries as dt halves, with the
observed order and the error at the default dt (docs/model.md, "Convergence in stick-slip").

    python tests/convergence_stickslip.py                 # every case (about 10 min, 1 core)
    python tests/convergence_stickslip.py rest_early      # one case

Not a test module (no ``test_`` prefix); tests/test_convergence.py asserts the cheap case.
For each case and metric: the value at each dt, the difference to the next halving, the
observed order log2 of successive differences, and the error at dt = 1e-4 s against the finest
step. Every step costs the same per simulated second, so the finest dominates the time.
"""
from __future__ import annotations

import sys
from dataclasses import dataclass

import numpy as np

from cpd_sweep.config import merged_params
from cpd_sweep.metrics import SUMMARY_NAMES
from cpd_sweep.model import Output, Solver, run_point

METRICS = ("S1", "stick_fraction", "S2", "bounce_fraction", "stick_slip_frequency")
DEFAULT_DT = 1e-4  # s, the shipped case and sweep files


@dataclass(frozen=True)
class Case:
    preset: str
    overrides: dict
    t_end: float  # s
    t_transient: float  # s, start of the summary window
    dts: tuple  # s, halving, coarsest first
    note: str


CASES = {
    "rest_early": Case("paper", {"initial_state": "rest"}, 10.0, 0.0,
                       (2e-4, 1e-4, 5e-5, 2.5e-5, 1.25e-5, 6.25e-6),
                       "`paper` from rest, 0-10 s: the start-up and the first stick-slip cycles"),
    "rest": Case("paper", {"initial_state": "rest"}, 60.0, 30.0,
                 (2e-4, 1e-4, 5e-5, 2.5e-5, 1.25e-5),
                 "`paper` from rest, window 30-60 s (the shipped case files' window)"),
    "stickslip": Case("paper_stickslip", {}, 600.0, 570.0, (2e-4, 1e-4, 5e-5, 2.5e-5, 1.25e-5),
                      "`paper_stickslip` from steady, window 570-600 s (as its test)"),
}


def window_metrics(case: Case, dts=None) -> np.ndarray:
    """(len(dts), len(METRICS)) summaries of ``case`` at each step."""
    p = merged_params(case.preset, case.overrides)
    out = []
    for dt in case.dts if dts is None else dts:
        r = run_point(p, Solver(dt=dt, t_end=case.t_end, t_transient=case.t_transient),
                      Output(stride=0))
        out.append([r.summary[SUMMARY_NAMES.index(m)] for m in METRICS])
    return np.array(out)


def convergence(values: np.ndarray) -> dict:
    """Differences between successive halvings, observed orders, and the error of each step
    against the last (finest) one, per metric column."""
    diffs = np.abs(np.diff(values, axis=0))
    with np.errstate(divide="ignore", invalid="ignore"):
        orders = np.log2(diffs[:-1] / diffs[1:])
    return {"diffs": diffs, "orders": orders, "errors": np.abs(values - values[-1])}


def table(name: str, case: Case, values: np.ndarray) -> str:
    """Markdown: the values per dt, the observed orders and the error at the default dt."""
    c = convergence(values)
    head = "| dt [s] | " + " | ".join(METRICS) + " |"
    lines = [f"**{name}**: {case.note}", "", head, "|" + "---|" * (len(METRICS) + 1)]
    for dt, row in zip(case.dts, values):
        lines.append(f"| {dt:.3g} | " + " | ".join(f"{v:.6g}" for v in row) + " |")
    lines.append("| observed orders | " + " | ".join(
        ", ".join(f"{o:.1f}" for o in c["orders"][:, j]) for j in range(len(METRICS))) + " |")
    if DEFAULT_DT in case.dts:
        i = case.dts.index(DEFAULT_DT)
        lines.append(f"| error at {DEFAULT_DT:g} s (vs {case.dts[-1]:.3g} s) | " + " | ".join(
            f"{e:.2g} ({100 * e / abs(ref):.2g} %)" if ref else f"{e:.2g}"
            for e, ref in zip(c["errors"][i], values[-1])) + " |")
    return "\n".join(lines) + "\n"


def main(names) -> None:
    for name in names or CASES:
        case = CASES[name]
        print(table(name, case, window_metrics(case)), flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
