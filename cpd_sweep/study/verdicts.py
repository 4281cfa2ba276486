"""How a claim is judged: the verdict words, the kinds of weak evidence, and the rules that turn
a results file into a verdict (a value with a tolerance, a trend along an axis, severity bands,
or a custom check). Rules only: the paper's claims themselves are in :mod:`cpd_sweep.study.claims`.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
import xarray as xr

from cpd_sweep.study.trends import SHAPES, legs, shape_of, turning_indices

REPRODUCED, PARTLY, NOT, VACUOUS, NOT_RUN = "reproduced", "partly", "not", "vacuous", "not run"


VERDICTS = (REPRODUCED, PARTLY, NOT, VACUOUS, NOT_RUN)


#: kinds of weak evidence: why a verdict, even "reproduced", says little about the model
TARGET, FITTED, CONSTRUCTION = "calibration target", "fitted", "by construction"


EVIDENCE = {
    TARGET: "the calibration aimed at this number (docs/validation.md, How the preset was found)",
    FITTED: "a parameter was chosen for this very number",
    CONSTRUCTION: "true for any bounded response: the top is driven at V0, so the bit "
                  "advances V0 T over a long window",
}


FA, FT, F = "axial_impact_amplitude", "torsional_impact_amplitude", "impact_frequency"


EPS, LP = "intrinsic_specific_energy", "pipe_length"


@dataclass(frozen=True)
class Claim:
    """One quantitative claim of the paper: where it is, what it says, how to check it."""
    section: str   # paper section, e.g. "4.2.1"
    study: str     # sweep name (sweeps/<study>.toml -> results/<study>.nc)
    text: str      # the claim in words
    paper: str     # the paper's value or trend
    evaluate: Callable[[xr.Dataset], tuple[str, str]]  # results -> (ours, verdict)
    evidence: tuple[str, ...] = ()  # keys of EVIDENCE: why the evidence is weak

    @property
    def command(self) -> str:
        return f"python -m cpd_sweep sweeps/{self.study}.toml"


def point(ds: xr.Dataset, **where) -> xr.Dataset:
    """The point of a results file at the given coordinates (labels exactly, numbers nearest)."""
    labels = {k: v for k, v in where.items() if isinstance(v, str)}
    numbers = {k: v for k, v in where.items() if not isinstance(v, str)}
    out = ds.sel(labels) if labels else ds
    out = out.sel(numbers, method="nearest") if numbers else out
    extra = [d for d in out[next(iter(out.data_vars))].dims if d != "time" and out.sizes[d] == 1]
    return out.isel({d: 0 for d in extra})


def curve(ds: xr.Dataset, var: str, along: str, **where) -> np.ndarray:
    """``var`` along the axis ``along`` (sorted) at the other coordinates ``where``."""
    da = point(ds, **where)[var] if where else ds[var]
    return da.sortby(along).values.astype(float)


def trend_tolerance(values) -> float:
    """Steps below 2 % of the curve's largest magnitude (at least 0.002) count as flat."""
    finite = np.abs(np.asarray(values, float))[np.isfinite(values)]
    return max(0.002, 0.02 * (finite.max() if finite.size else 0.0))


def _fmt(values) -> str:
    return "(" + ", ".join(f"{v:.3g}" for v in values) + ")"


def value(var: str, paper_value: float, tolerance: float, **where):
    """A number: ``ds[var]`` at ``where`` against ``paper_value`` +- ``tolerance``; a value
    of the other sign than a non-zero paper value is ``not`` (the partly band, 3 tolerances,
    may span zero)."""
    def evaluate(ds):
        ours = float(point(ds, **where)[var])
        err = abs(ours - paper_value)
        same_sign = paper_value == 0.0 or np.sign(ours) == np.sign(paper_value)
        verdict = NOT if not same_sign else \
            REPRODUCED if err <= tolerance else PARTLY if err <= 3 * tolerance else NOT
        return f"{ours:.4g}", verdict
    return evaluate


def trend(var: str, along: str, expected: str, turn_at: float | None = None, **where):
    """A trend word (:func:`cpd_sweep.study.trends.shape_of`) of ``var`` along ``along``; with
    ``turn_at``, one of the curve's turning points must lie at that coordinate (else the right
    word is only ``partly``)."""
    def evaluate(ds):
        y = curve(ds, var, along, **where)
        tol = trend_tolerance(y)
        got = shape_of(y, tol)
        ours = f"{got} {_fmt(y)}"
        if got == expected and turn_at is not None:
            x = np.sort(ds[along].values.astype(float))
            at = [float(x[k]) for k in turning_indices(y, tol)]
            ours += f", turns at {', '.join(f'{a:g}' for a in at)}"
            return ours, REPRODUCED if np.isclose(at, turn_at).any() else PARTLY
        verdict = REPRODUCED if got == expected else PARTLY if _half_right(y, tol, expected) \
            else NOT
        return ours, verdict
    return evaluate


def _half_right(y, tol, expected) -> bool:
    """Partly right: a monotone claim whose end-to-end direction holds; a shape claim whose
    legs all appear, in order, among more legs (not just its first leg: any falling curve
    has the first leg of "falls then rises")."""
    signs = legs(y, tol)
    if 0 in signs or not signs:
        return False
    if expected in ("rises", "falls"):  # overall direction right, not monotone
        return np.sign(y[-1] - y[0]) == (1 if expected == "rises" else -1) and \
            abs(y[-1] - y[0]) > tol
    want = next((k for k, word in SHAPES.items() if word == expected), None)
    if not want or len(signs) <= len(want):
        return False
    return any(signs[i:i + len(want)] == want for i in range(len(signs) - len(want) + 1))


def bands(expected: dict, where: Callable[[xr.Dataset], xr.DataArray] | None = None):
    """Severity bands, e.g. ``{"axial_band": "safe", "torsional_band": "safe"}``, at every
    point where the mask ``where(ds)`` is true (every point without ``where``)."""
    def evaluate(ds):
        dims = ds["status"].dims
        selected = np.ones(ds["status"].shape, bool) if where is None else \
            where(ds).broadcast_like(ds["status"]).transpose(*dims).values.astype(bool)
        ok = np.ones(ds["status"].shape, bool)
        for var, band in expected.items():
            values = ds[var].transpose(*dims).values
            if isinstance(band, int):  # a severity level
                ok &= values.astype(float) == band
            else:
                ok &= np.isin(values.astype(str), np.atleast_1d(band))
        ok = ok[selected]
        n, k = ok.size, int(ok.sum())
        verdict = REPRODUCED if k == n else PARTLY if 2 * k >= n else NOT
        return f"{k} of {n} points", verdict
    return evaluate


def check(test: Callable[[xr.Dataset], tuple[str, bool | str | None]]):
    """A bespoke claim: ``test(ds) -> (ours, True | False | None=partly | a verdict)``."""
    def evaluate(ds):
        ours, ok = test(ds)
        if isinstance(ok, str):
            return ours, ok
        return ours, REPRODUCED if ok else PARTLY if ok is None else NOT
    return evaluate
