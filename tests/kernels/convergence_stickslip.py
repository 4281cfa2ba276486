"""Step convergence where the switches fire: the stick-slip summaries as dt halves, with the
observed order and the error at the default dt (docs/model.md, "Convergence in stick-slip").

    python tests/kernels/convergence_stickslip.py                 # every case (about 10 min, 1 core)
    python tests/kernels/convergence_stickslip.py rest_early      # one case
    python tests/kernels/convergence_stickslip.py --divergence    # when dt and dt/2 part (from rest)
    python tests/kernels/convergence_stickslip.py --windows       # paper_stickslip, 30 s windows

Not a test module (no ``test_`` prefix); tests/kernels/test_convergence.py asserts the cheap case.
For each case and metric: the value at each dt, the difference to the next halving, the
observed order log2 of successive differences, and the error at dt = 1e-4 s against the finest
step. Every step costs the same per simulated second, so the finest dominates the time.
"""
from __future__ import annotations

import sys
from dataclasses import dataclass

import numpy as np

from cpd_sweep.config import merged_params
from cpd_sweep.model.metrics import SUMMARY_NAMES
from cpd_sweep.model.point import run_point
from cpd_sweep.model.solver import Output, Solver
from cpd_sweep.physics.layout import TRACE_NAMES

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


def bit_speed(case: Case, dt: float, t_end: float, spacing: float = 2e-3):
    """(time [s], bit rotary speed [rad/s]) every ``spacing`` s."""
    r = run_point(merged_params(case.preset, case.overrides), Solver(dt=dt, t_end=t_end),
                  Output(stride=round(spacing / dt)))
    return r.traces[0], r.traces[TRACE_NAMES.index("bit_rotary_speed")]


def divergence(case: Case, dts=(2e-4, 1e-4, 5e-5, 2.5e-5), horizons=(5, 10, 15, 20, 30, 40)):
    """Max |omega_dt - omega_dt/2| [rad/s] over t <= each horizon: the trajectories converge
    until sensitive dependence takes over."""
    runs = [bit_speed(case, dt, max(horizons)) for dt in dts]
    t = runs[0][0]
    print(f"max |bit speed(dt) - bit speed(dt/2)| [rad/s], {case.note}")
    print("t <= [s] | " + " | ".join(f"{a:.3g} vs {b:.3g}" for a, b in zip(dts, dts[1:])))
    for h in horizons:
        keep = t <= h
        d = [np.max(np.abs(a[1][keep] - b[1][keep])) for a, b in zip(runs, runs[1:])]
        print(f"{h} | " + " | ".join(f"{x:.3g}" for x in d))


def windows(case: Case, dts=(1e-4, 5e-5), width=30.0):
    """S1 and the spectral peak [Hz] of the bit speed in successive windows at each dt."""
    runs = [bit_speed(case, dt, case.t_end) for dt in dts]
    p = merged_params(case.preset, case.overrides)
    print(f"per {width:g} s window: S1 and spectral peak [Hz] at dt = "
          + ", ".join(f"{dt:g}" for dt in dts))
    t = runs[0][0]
    for start in np.arange(0.0, case.t_end, width):
        keep = (t >= start) & (t < start + width)
        cells = []
        for _, w in runs:
            w = w[keep]
            peak = np.argmax(np.abs(np.fft.rfft(w - w.mean())))
            freq = np.fft.rfftfreq(w.size, t[1] - t[0])[peak]
            cells.append(f"{(w.max() - w.min()) / (2 * p.rotary_speed):.3f} {freq:.3f}")
        print(f"{start:g} | " + " | ".join(cells))


def main(names) -> None:
    if names[:1] == ["--divergence"]:
        return divergence(CASES["rest"])
    if names[:1] == ["--windows"]:
        return windows(CASES["stickslip"])
    for name in names or CASES:
        case = CASES[name]
        print(table(name, case, window_metrics(case)), flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
