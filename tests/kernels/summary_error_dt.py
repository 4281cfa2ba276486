"""The error of every judged summary against dt, for the four paper cases, a few points of each
figure sweep and the stick-slip cases (docs/model.md, "Summary error against dt").

    python tests/kernels/summary_error_dt.py --table     # the table, from tests/data (no run)
    python tests/kernels/summary_error_dt.py -j 2 --cache /tmp/sed.json    # measure anew
    python tests/kernels/summary_error_dt.py --auto -j 2  # dt = "auto" against that table

``--auto``: for each case the step ``dt = "auto"`` chooses at a 1 % tolerance and at the
accuracy the default 1e-4 s reaches there (its largest error in the table), and at 1 % on
the figures' Sa and S1 alone (``accuracy_summaries``), the pilot's cost,
and the error of the full run at that step against the same reference (run when the step is
at least 1e-4 s); the speed-up counts the pilot's steps.

Not a test module (no ``test_`` prefix). Every case runs at each of :data:`DTS` and at the
reference ``REFERENCE_DT`` (1/4 of the smallest); the relative error is
``model.accuracy.relative_error`` (floors per summary). Runs already in the cache are not
repeated, so an interrupted measurement continues. About 20 min of one core at low load
(the reference runs dominate: 600 s at 2.5e-5 s is 2.4e7 steps).
"""
from __future__ import annotations

import argparse
import json
import multiprocessing
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cpd_sweep.config import merged_params
from cpd_sweep.model.accuracy import ACCURACY_SUMMARIES, floors, judged, relative_error
from cpd_sweep.model.autodt import choose_step
from cpd_sweep.model.chain import build_chain
from cpd_sweep.model.point import resolve_dt, run_point
from cpd_sweep.model.solver import TOLERANCE_RANGE, Output, Solver

#: the measured runs of docs/model.md (2026-12-21): the table prints from it without a run
CACHE = Path(__file__).resolve().parents[1] / "data" / "summary_error_dt.json"
DTS = (1e-3, 5e-4, 2.5e-4, 1e-4)  # s: 1e-3 is dt = "stable" with 20 Hz impacts
DEFAULT_DT = 1e-4  # s, the shipped files' step
FIGURE_SUMMARIES = ("Sa", "S1")  # what Figs. 11-15 plot
REFERENCE_DT = DTS[-1] / 4
SEED = {"initial_bit_rotary_speed_perturbation": 0.5}  # rad/s, as every shipped file
CPD = {"axial_impact_amplitude": 5e3, "torsional_impact_amplitude": 1000.0,
       "impact_frequency": 20.0}
NONE = {"axial_impact_amplitude": 0.0, "torsional_impact_amplitude": 0.0}
SOFT = {"intrinsic_specific_energy": 50e6, "contact_stress": 50e6}


@dataclass(frozen=True)
class Case:
    preset: str
    overrides: dict
    t_end: float = 600.0  # s, as the shipped figure sweeps
    t_transient: float = 570.0  # s


def _fig(**values) -> dict:
    return {**SEED, "impact_frequency": 20.0, **values}


CASES = {
    # the four paper cases (sweeps/{soft,hard}_{none,cpd}.toml)
    "soft_none": Case("paper", {**SEED, **SOFT, **NONE}),
    "soft_cpd": Case("paper", {**SEED, **SOFT, **CPD}),
    "hard_none": Case("paper", {**SEED, **NONE}),
    "hard_cpd": Case("paper", {**SEED, **CPD}),
    # stick-slip: `paper` from rest over its first 10 s, and `paper_stickslip`
    "rest_early": Case("paper", {"initial_state": "rest"}, 10.0, 0.0),
    "stickslip": Case("paper_stickslip", {}),
    # figure sweeps (sweeps/fig11..fig15.toml): corners and ends of their axes
    "fig11_Fa10k_Ft0": Case("paper", _fig(axial_impact_amplitude=10e3,
                                          torsional_impact_amplitude=0.0)),
    "fig11_Fa0_Ft1000": Case("paper", _fig(axial_impact_amplitude=0.0,
                                           torsional_impact_amplitude=1000.0)),
    "fig12_Ft250_Fa5k": Case("paper", _fig(axial_impact_amplitude=5e3,
                                           torsional_impact_amplitude=250.0)),
    "fig13_f50": Case("paper", {**SEED, **CPD, "impact_frequency": 50.0}),
    "fig14_e100_none": Case("paper", {**SEED, **NONE, "intrinsic_specific_energy": 100e6,
                                      "contact_stress": 100e6}),
    "fig14_e140_cpd": Case("paper", {**SEED, **CPD, "intrinsic_specific_energy": 140e6,
                                     "contact_stress": 140e6}),
    "fig15_L800_none": Case("paper", {**SEED, **NONE, "collar_length": 200.0,
                                      "pipe_length": 800.0}),
    "fig15_L2800_cpd": Case("paper", {**SEED, **CPD, "collar_length": 200.0,
                                      "pipe_length": 2800.0}),
}


def run_one(job) -> tuple:
    """(case name, dt, judged summaries as a list, wall seconds)."""
    name, dt = job
    case = CASES[name]
    start = time.perf_counter()
    r = run_point(merged_params(case.preset, case.overrides),
                  Solver(dt=dt, t_end=case.t_end, t_transient=case.t_transient),
                  Output(stride=0))
    return name, dt, judged(r.summary).tolist(), time.perf_counter() - start


def load(cache: Path) -> dict:
    """{(case, dt): judged summaries} of the runs in the cache file."""
    if not cache.exists():
        return {}
    return {(row["case"], row["dt"]): np.array(row["values"], float)
            for row in map(json.loads, cache.read_text().splitlines()) if row}


def measure(names, cache: Path, workers: int) -> None:
    done = load(cache)
    jobs = [(n, dt) for n in names for dt in (REFERENCE_DT,) + DTS if (n, dt) not in done]
    with multiprocessing.Pool(workers) as pool, cache.open("a") as out:
        for name, dt, values, wall in pool.imap_unordered(run_one, jobs):
            out.write(json.dumps({"case": name, "dt": dt, "values": values,
                                  "wall_s": wall}) + "\n")
            out.flush()
            print(f"{name} dt={dt:g}: {wall:.1f} s", flush=True)


def table(names, cache: Path) -> str:
    """Markdown: per case and dt the relative error [%] of each judged summary against the
    reference, and the reference values."""
    done = load(cache)
    head = "| case | dt [s] | " + " | ".join(ACCURACY_SUMMARIES) + " | max |"
    lines = [head, "|" + "---|" * (len(ACCURACY_SUMMARIES) + 3)]
    for name in names:
        ref = done.get((name, REFERENCE_DT))
        if ref is None:
            continue
        lines.append(f"| {name} | ref {REFERENCE_DT:g} | "
                     + " | ".join(f"{v:.4g}" for v in ref) + " | |")
        errors = {}
        for dt in DTS:
            if (name, dt) in done:
                err = errors[dt] = 100 * relative_error(done[(name, dt)], ref)
                lines.append(f"| | {dt:g} | " + " | ".join(f"{e:.2g}" for e in err)
                             + f" | {np.max(err):.2g} |")
        if DTS[-2] in errors and DTS[-1] in errors:  # observed order over the last two steps
            with np.errstate(divide="ignore", invalid="ignore"):
                order = (np.log(errors[DTS[-2]] / errors[DTS[-1]])
                         / np.log(DTS[-2] / DTS[-1]))
            lines.append(f"| | order {DTS[-2]:g}→{DTS[-1]:g} | "
                         + " | ".join(f"{o:.1f}" if np.isfinite(o) else "–" for o in order)
                         + " | |")
    return "\n".join(lines) + "\n"


def auto_row(job) -> dict:
    """dt = "auto" at ``tolerance`` on the summaries ``names`` of case ``name``: the choice,
    and the full run's error against ``ref`` (None below the default step: that run would
    cost more than the table's)."""
    name, tolerance, names, ref = job
    case = CASES[name]
    p = merged_params(case.preset, case.overrides)
    solver = Solver(dt="auto", tolerance=tolerance, t_end=case.t_end,
                    t_transient=case.t_transient, accuracy_summaries=names)
    start = time.perf_counter()
    choice = choose_step(run_point, p, solver, None, resolve_dt(p, build_chain(p), solver))
    row = {"case": name, "tolerance": tolerance, "names": names, "dt": choice.dt,
           "estimate": choice.estimate,
           "limiting": choice.limiting, "pilot_steps": choice.pilot_steps,
           "pilot_s": time.perf_counter() - start, "error": None}
    if choice.dt >= DEFAULT_DT * (1 - 1e-9):
        r = run_point(p, Solver(dt=choice.dt, t_end=case.t_end, t_transient=case.t_transient),
                      Output(stride=0))
        keep = [ACCURACY_SUMMARIES.index(n) for n in names]
        err = relative_error(judged(r.summary)[keep], ref[keep], floors(names))
        row.update(error=float(np.max(err)), worst=names[int(np.argmax(err))])
    return row


def auto_table(names, cache: Path, workers: int) -> str:
    """Markdown: per case and tolerance the step chosen, the estimate, the measured error and
    the speed-up against the default step (steps, the pilot's included)."""
    done = load(cache)
    jobs = []
    for name in names:
        ref, fixed = done.get((name, REFERENCE_DT)), done.get((name, DEFAULT_DT))
        if ref is None or fixed is None:
            continue
        reached = float(np.clip(np.max(relative_error(fixed, ref)), *TOLERANCE_RANGE))
        jobs += [(name, 0.01, ACCURACY_SUMMARIES, ref), (name, reached, ACCURACY_SUMMARIES, ref),
                 (name, 0.01, FIGURE_SUMMARIES, ref)]
    with multiprocessing.Pool(workers) as pool:
        rows = pool.map(auto_row, jobs)
    lines = ["| case | tolerance | judged | dt auto [s] | estimate (limiting) | pilot steps | "
             "measured error (largest) | speed-up vs 1e-4 s |", "|---|---|---|---|---|---|---|---|"]
    for row in rows:
        t_end = CASES[row["case"]].t_end
        steps = row["pilot_steps"] + round(t_end / row["dt"])
        measured = ("not run (dt < 1e-4 s)" if row["error"] is None
                    else f"{100 * row['error']:.2g} % ({row['worst']})")
        judged_names = "all" if row["names"] == ACCURACY_SUMMARIES else "+".join(row["names"])
        lines.append(f"| {row['case']} | {100 * row['tolerance']:.2g} % | {judged_names} | "
                     f"{row['dt']:.3g} | "
                     f"{100 * row['estimate']:.2g} % ({row['limiting']}) | "
                     f"{row['pilot_steps']} | {measured} | "
                     f"{round(t_end / DEFAULT_DT) / steps:.3g} |")
    return "\n".join(lines) + "\n"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("cases", nargs="*", help=f"of {', '.join(CASES)} (default all)")
    ap.add_argument("--cache", type=Path, default=CACHE)
    ap.add_argument("-j", type=int, default=1, help="worker processes")
    ap.add_argument("--table", action="store_true", help="print the table, run nothing")
    ap.add_argument("--auto", action="store_true", help="the dt = \"auto\" table")
    args = ap.parse_args()
    names = args.cases or list(CASES)
    if args.auto:
        print(auto_table(names, args.cache, args.j))
        return
    if not args.table:
        measure(names, args.cache, args.j)
    print(table(names, args.cache))


if __name__ == "__main__":
    main()
