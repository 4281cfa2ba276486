"""Figures that cannot be right: the checks the suite applies before printing a number.

A shared, noisy machine produces impossible figures now and then (a speed-up above its
arithmetic ceiling, a negative overhead, a run "in 0 s"), and a failed peer run can look like
a fast one. Each check takes plain numbers and returns ``None`` (plausible) or the reason a
figure is flagged; :func:`run_flags` applies them to a whole ``run.py`` result, and the
report prints the reason in place of the figure. Pure functions, no timing:
``tests/benchmarks_smoke/test_sanity.py`` feeds them synthetic numbers.
"""
from __future__ import annotations

MIN_REPEATS = 3  # a median of fewer is not a median
DRIFT_FACTOR = 10.0  # the same figure in the previous run of the same mode, this far off
SLACK = 0.02  # timing resolution allowed above a ceiling or below zero


def above_ceiling(value: float, ceiling: float, what: str = "speed-up") -> str | None:
    """``value`` above an arithmetic or measured ceiling (by more than SLACK)."""
    if value is not None and ceiling is not None and value > ceiling * (1.0 + SLACK):
        return f"{what} {value:.3g}x exceeds its ceiling {ceiling:.3g}x (load changed between runs)"
    return None


def negative(value: float, what: str = "overhead") -> str | None:
    """A cost that came out below zero by more than SLACK (relative)."""
    if value is not None and value < -SLACK:
        return f"{what} {100 * value:.1f} % is negative (the compared runs saw different load)"
    return None


def too_noisy(p10: float, p90: float, target: float | None,
              what: str = "overhead") -> str | None:
    """A figure whose p10-p90 spread over the repeats is wider than its target: the repeats
    cannot say whether the target is met (the machine's speed jumps between runs)."""
    if target is not None and p10 is not None and p90 - p10 > target:
        return (f"{what} p10..p90 = {100 * p10:.1f}..{100 * p90:.1f} %: the spread "
                f"{100 * (p90 - p10):.1f} % is wider than the target {100 * target:g} %")
    return None


def too_few_repeats(repeats: int) -> str | None:
    """A 'median' of fewer than MIN_REPEATS measurements."""
    if repeats < MIN_REPEATS:
        return (f"{repeats} repeat{'s' if repeats != 1 else ''}: a single measurement, not a "
                f"median (at least {MIN_REPEATS} needed)")
    return None


def unresolved_time(seconds: float, resolution: float = 1e-6) -> str | None:
    """A wall time that is not positive or below the clock's resolution."""
    if seconds is None or not seconds > resolution:
        return f"wall time {seconds!r} s is not a measurement (resolution {resolution:g} s)"
    return None


def stopped_early(finished: bool, seconds: float, budget_s: float,
                  message: str | None = None) -> str | None:
    """A budgeted run that neither finished nor used its budget: it failed, so its simulated
    time per wall second is not its speed."""
    if finished or seconds >= budget_s * (1.0 - SLACK):
        return None
    why = f": {message}" if message else ""
    return f"stopped after {seconds:.2g} s of a {budget_s:.0f} s budget without finishing{why}"


def beats_bound(measured: float, bound: float, what: str = "bound") -> str | None:
    """A measured time per unit of work below a lower bound: the bound is not one."""
    if measured is not None and bound and measured < bound * (1.0 - SLACK):
        return (f"{measured:.3g} is below the {what} {bound:.3g} ({100 * bound / measured:.0f} "
                "% of it): not a bound")
    return None


def drifted(value: float, previous: float, what: str = "figure") -> str | None:
    """The same figure ``DRIFT_FACTOR`` times off the previous run of the same mode."""
    if value and previous and max(value / previous, previous / value) > DRIFT_FACTOR:
        return (f"{what} {value:.3g} is {max(value / previous, previous / value):.3g}x off the "
                f"previous run's {previous:.3g}")
    return None


def first(*reasons: str | None) -> str | None:
    """The first flag among ``reasons``, or None if every check passed."""
    return next((r for r in reasons if r), None)


def run_flags(res: dict, previous: dict | None = None) -> dict:
    """The figures of one ``run.py`` result that cannot be right, keyed by where the report
    shows them: ``{key: reason}``. ``previous``: the last result of the same mode, for figures
    that moved more than ``DRIFT_FACTOR``."""
    out = {}
    kern = res.get("kernel") if isinstance(res.get("kernel"), list) else []
    bound = res.get("limits", {}).get("bounds", {}).get("port_bound_ns_per_state_step")
    for r in kern:
        out[f"kernel/{r['nodes']}"] = first(
            too_few_repeats(r["repeats"]), unresolved_time(r["median_s"]),
            beats_bound(r["ns_per_state_step"], bound, "port bound"))
    fit = res.get("kernel_fit")
    if fit:
        out["kernel_fit"] = beats_bound(fit["ns_per_state_step_marginal"], bound,
                                               "port bound")
    prev_rows = {(r["method"], r["nodes"]): r for r in
                 ((previous or {}).get("full_case") or {}).get("rows", [])}
    for r in (res.get("full_case") or {}).get("rows", []):
        key = f"full_case/{r['method']}/{r['nodes']}"
        old = prev_rows.get((r["method"], r["nodes"]), {})
        if r["method"] == "numpy RK4":
            out[key] = first(unresolved_time(r["ns_per_step"] * 1e-9),
                                    drifted(r.get("speedup"), old.get("speedup"),
                                                   "ratio"))
        else:
            out[key] = first(
                unresolved_time(r["seconds"]),
                stopped_early(r["finished"], r["seconds"], r["budget_s"],
                                     r.get("message")),
                None if r["simulated_s"] else "simulated nothing",
                drifted(r.get("speedup_vs_auto"), old.get("speedup_vs_auto"), "ratio"))
    for r in (res.get("accuracy") or {}).get("rows", []):
        out[f"accuracy/{r['method']}/{r['setting']}"] = unresolved_time(r["seconds"])
    sw = (res.get("sweep") or {}).get("result") or {}
    for k, why in (sw.get("flags") or {}).items():
        out[f"sweep/{k}"] = why
    return {k: v for k, v in out.items() if v}
