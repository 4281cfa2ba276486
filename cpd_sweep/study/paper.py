"""The paper's quantitative claims, and how our results compare with each of them.

One :class:`Claim` per item of the checklist in ``../shared/reference/parameters.md``
(Sections 3, 4.1, 4.2.1-4.2.5 and the conclusions). Each claim names the study (sweep file)
whose results hold the evidence and knows how to read it: a value with a tolerance, a trend
along an axis (:mod:`cpd_sweep.study.trends`), or severity bands. :func:`compare` evaluates the
claims of one results file, :func:`report` those of a results folder as the markdown table of
``docs/validation.md``:

    python -m cpd_sweep compare results/          # every study found in results/

Verdicts: ``reproduced`` (within the claim's tolerance and of the paper's sign, or the same
trend word); ``partly`` (within three tolerances and of the paper's sign; or a trend with the
same end-to-end direction, or a shape that holds the claimed legs among more; or at least half
of the points of a band claim); ``not``; ``vacuous`` (a claim that something is removed, where
the reference case never has it); ``not run`` when the results file is missing.

Weak evidence is marked per claim (:data:`EVIDENCE`): a quantity the calibration aimed at, a
parameter fitted for this very number, or a claim true by construction of the model. With
results of the same studies at other settings (``dt/2``, an earlier window), :func:`report`
marks each verdict ``robust`` or ``not robust`` with the numbers of every setting.
"""
from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np
import xarray as xr

from cpd_sweep.study.trends import SHAPES, legs, shape_of, turning_index, turning_indices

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
SWEEPS = Path(__file__).resolve().parents[2] / "sweeps"  # the shipped studies (source checkout)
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


# --- claim builders -----------------------------------------------------------------------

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


# --- bespoke checks -----------------------------------------------------------------------

def _optimum_ft(ds, fa):
    s1 = point(ds, **{FA: fa})["S1"].sortby(FT)
    return float(s1[FT][int(np.nanargmin(s1.values))])


def _optima(ds):
    got = {fa: _optimum_ft(ds, fa) for fa in (5e3, 10e3)}
    ours = ", ".join(f"{fa / 1e3:g} kN -> {ft:g} N m" for fa, ft in got.items())
    return ours, got == {5e3: 500.0, 10e3: 1000.0}


def _cpd_beats_axial(ds):
    s1 = ds["S1"].sortby(FA).sortby(FT)
    wins = [float(s1.sel({FA: fa}).isel({FT: slice(1, None)}).min()) <
            float(s1.sel({FA: fa}).isel({FT: 0})) for fa in s1[FA].values[1:]]
    return f"{sum(wins)} of {len(wins)} Fa > 0", all(wins) or (None if any(wins) else False)


def _cpd_sa_above_torsional(ds):
    sa = ds["Sa"].sortby(FA).isel({FT: slice(1, None)}).mean(FT).values  # impact points
    return f"mean Sa over Ft > 0: {_fmt(sa)} at Fa = 0, 5, 10 kN", bool(np.all(sa[1:] > sa[0]))


def _inflection_grows(ds):
    curves = [curve(ds, "S1", FT, **{FA: fa}) for fa in (0.0, 5e3)]
    where = [turning_index(y, trend_tolerance(y)) for y in curves]
    fts = np.sort(ds[FT].values)
    got = [None if w is None else float(fts[w]) for w in where]
    ours = f"minimum at Ft = {got[0]} (Fa 0), {got[1]} (Fa 5 kN) N m"
    return ours, None not in got and got[1] > got[0]


def _penetration_equal(ds):
    p = [float(point(ds, mode=m)["penetration"]) for m in ("none", "cpd")]
    rel = p[1] / p[0] - 1.0
    return f"{p[0]:.4g} vs {p[1]:.4g} m ({100 * rel:+.1f} %)", abs(rel) < 0.05


#: s: the penetration window of the ROP claim, two periods of the about 90 s beat of the
#: hard-rock oscillation (a 30 s window gives 0.988-1.010 V0 T depending on where it falls)
ROP_WINDOW = 180.0


def _rop_gain(ds):
    """ROP gain of CPD as the paper measures it, by penetration: the bit displacement over the
    last ROP_WINDOW seconds of the stored trace (not the mean of step-end velocities over
    30 s, which also carries an O(dt) bias)."""
    x = ds["bit_axial_displacement"]
    t = x["time"]
    t1 = float(t.max())
    p = [float(x.sel(mode=m).interp(time=t1) - x.sel(mode=m).interp(time=t1 - ROP_WINDOW))
         for m in ("none", "cpd")]
    gain = 100 * (p[1] / p[0] - 1.0)
    return f"{gain:+.2f} % (penetration over {t1 - ROP_WINDOW:g}-{t1:g} s)", \
        True if abs(gain - 4.6) <= 1.0 else (None if abs(gain - 4.6) <= 3.0 else False)


def _bounce(ds):
    off = float(point(ds, mode="none")["bounce_fraction"])
    return f"off bottom {100 * off:.1f} % of time", off > 0


def _sticks(p, reverse=False) -> bool:
    return float(p["stick_fraction"]) > 0 and (float(p["S2"]) > 0 or not reverse)


def _stick_text(p) -> str:
    return f"stick {100 * float(p['stick_fraction']):.1f} % of time, " \
        f"backward {float(p['S2']):.1f} %"


def _stick_slip(mode, want: bool, reverse=False):
    def test(ds):
        p = point(ds, mode=mode) if "mode" in ds.dims else point(ds)
        return _stick_text(p), _sticks(p, reverse) == want
    return test


def _stick_slip_removed(ds):
    """CPD removes stick-slip: vacuous when the case without impact never sticks."""
    none, cpd = point(ds, mode="none"), point(ds, mode="cpd")
    ours = f"none: {_stick_text(none)}; CPD: {_stick_text(cpd)}"
    if not _sticks(none):
        return ours, VACUOUS
    return ours, not _sticks(cpd)


def _benefit_grows(along):
    """CPD's benefit, S1(none) - S1(cpd), is positive and rises along ``along``."""
    def test(ds):
        gain = curve(ds, "S1", along, mode="none") - curve(ds, "S1", along, mode="cpd")
        tol = trend_tolerance(gain)
        got = shape_of(gain, tol)
        positive = bool(np.all(gain > 0))
        ours = f"S1(none) - S1(cpd): {got} {_fmt(gain)}"
        if got == "rises" and positive:
            return ours, True
        return ours, None if gain[-1] - gain[0] > tol and gain[-1] > 0 else False
    return test


def _cpd_above_none(along, below):
    """CPD's indices slightly above non-impact's. Sa is the trivial half (the impacts shake the
    bit); the verdict rests on S1: above at every point (and Sa too) -> reproduced, at some ->
    partly, at none -> not."""
    def test(ds):
        xs = [x for x in np.sort(ds[along].values) if x < below]
        higher = {v: [float(point(ds, mode="cpd", **{along: x})[v]) >
                      float(point(ds, mode="none", **{along: x})[v]) for x in xs]
                  for v in ("Sa", "S1")}
        ours = f"S1 higher with CPD at {sum(higher['S1'])} of {len(xs)}, " \
            f"Sa at {sum(higher['Sa'])} of {len(xs)}"
        s1 = higher["S1"]
        return ours, (all(s1) and all(higher["Sa"])) or (None if any(s1) else False)
    return test


#: s: the paper's recommended impact frequencies
RECOMMENDED_HZ = (10.0, 30.0)


def _best_frequency(ds):
    """Severity grades first, then the indices; "10-30 Hz recommended" holds if every
    frequency inside scores better than every one outside (the argmin alone lands inside 3
    times in 5 by chance)."""
    score = (ds["axial_level"].astype(float) + ds["torsional_level"].astype(float) +
             ds["Sa"] + ds["S1"]).sortby(F)
    f = score[F].values
    inside = (f >= RECOMMENDED_HZ[0]) & (f <= RECOMMENDED_HZ[1])
    worst_in, best_out = float(score[inside].max()), float(score[~inside].min())
    ours = f"score (levels + Sa + S1) {_fmt(score.values)} at {_fmt(f)} Hz"
    return ours, worst_in < best_out


def _moderate_then_severe(ds):
    """Non-impact, above 2000 m: torsionally moderate, then severe. Reproduced if the band
    never drops along length and both stages appear; partly if every point is moderate or
    severe but one stage is missing."""
    sub = ds.sel(mode="none").sortby(LP)
    sub = sub.isel({LP: sub[LP].values >= 2000.0})
    rank = {"safe": 0, "moderate": 1, "severe": 2}
    got = [rank.get(str(b), -1) for b in sub["torsional_band"].values]
    ours = "torsional " + ", ".join(str(b) for b in sub["torsional_band"].values) + \
        " at " + ", ".join(f"{x:g}" for x in sub[LP].values) + " m"
    if not got or min(got) < 1:
        return ours, False
    ordered = all(b >= a for a, b in zip(got, got[1:]))
    return ours, True if ordered and {1, 2} <= set(got) else None


def _impact(ds):
    return (ds[FA] > 0) | (ds[FT] > 0)


def _no_impact(ds):
    return (ds[FA] == 0) & (ds[FT] == 0)


def _mode(m, **cond):
    """The points of mode ``m`` with ``lo <= key <= hi`` for each ``key=(lo, hi)``."""
    def mask(ds):
        out = ds["mode"] == m
        for key, (lo, hi) in cond.items():
            out = out & (ds[key] >= lo) & (ds[key] <= hi)
        return out
    return mask


SOFT_NONE, SOFT_CPD = {"mode": "none"}, {"mode": "cpd"}
MPA, LOW, HIGH = 1e6, (0.0, 119e6), (120e6, 1e12)

CLAIMS: tuple[Claim, ...] = (
    # Sec. 3: field validation
    Claim("3", "fig05", "stick-slip peak bit speed", "249 rpm",
          value("bit_speed_max_rpm", 249.0, 25.0)),
    Claim("3", "fig05", "stick-slip frequency", "about 0.13 Hz",
          value("stick_slip_frequency", 0.13, 0.02), (FITTED,)),
    Claim("3", "fig05", "the bit sticks (speed drops to 0)", "stick phases",
          check(_stick_slip(None, True))),
    # Sec. 4.1.1: soft rock
    Claim("4.1.1", "fig07_08", "non-impact: steady, bit speed = top speed", "S1 = 0",
          value("S1", 0.0, 0.01, **SOFT_NONE), (TARGET,)),
    Claim("4.1.1", "fig07_08", "non-impact: bit axial velocity = V0", "0.00222 m/s",
          value("rop", 0.00222, 0.0001, **SOFT_NONE), (CONSTRUCTION,)),
    Claim("4.1.1", "fig07_08", "CPD: highest bit speed", "126.79 rpm",
          value("bit_speed_max_rpm", 126.79, 2.0, **SOFT_CPD), (TARGET,)),
    Claim("4.1.1", "fig07_08", "CPD: lowest bit speed", "113.19 rpm",
          value("bit_speed_min_rpm", 113.19, 2.0, **SOFT_CPD), (TARGET,)),
    Claim("4.1.1", "fig07_08", "CPD: highest bit axial velocity", "0.0034 m/s",
          value("bit_axial_velocity_max", 0.0034, 0.0005, **SOFT_CPD)),
    Claim("4.1.1", "fig07_08", "CPD: lowest bit axial velocity", "0.001 m/s",
          value("bit_axial_velocity_min", 0.001, 0.0005, **SOFT_CPD)),
    Claim("4.1.1", "fig07_08", "CPD: Sa", "0.079 g", value("Sa", 0.079, 0.02, **SOFT_CPD),
          (TARGET,)),
    Claim("4.1.1", "fig07_08", "CPD: S1 (contradicts the quoted speed band, which is 0.057)",
          "0.008", value("S1", 0.008, 0.005, **SOFT_CPD)),
    Claim("4.1.1", "fig07_08", "CPD vs non-impact: no significant difference in displacement",
          "equal penetration", check(_penetration_equal), (CONSTRUCTION,)),
    # Sec. 4.1.2: hard rock
    Claim("4.1.2", "fig09_10", "non-impact: stick-slip with reverse rotation",
          "stick and backward rotation", check(_stick_slip("none", True, reverse=True))),
    Claim("4.1.2", "fig09_10", "non-impact: bit bounce (off bottom part of the time)",
          "bounce", check(_bounce)),
    Claim("4.1.2", "fig09_10", "non-impact: slip peak bit speed", "341.78 rpm",
          value("bit_speed_max_rpm", 341.78, 30.0, mode="none"), (TARGET,)),
    Claim("4.1.2", "fig09_10", "non-impact: peak bit axial velocity", "0.15 m/s",
          value("bit_axial_velocity_max", 0.15, 0.03, mode="none")),
    Claim("4.1.2", "fig09_10", "non-impact: Sa", "1.90 g (moderate)",
          value("Sa", 1.90, 0.3, mode="none"), (TARGET,)),
    Claim("4.1.2", "fig09_10", "non-impact: S1", "1.52 (severe)",
          value("S1", 1.52, 0.2, mode="none"), (TARGET,)),
    Claim("4.1.2", "fig09_10", "CPD: stick-slip removed", "no stick",
          check(_stick_slip_removed)),
    Claim("4.1.2", "fig09_10", "CPD: highest bit speed", "126.11 rpm",
          value("bit_speed_max_rpm", 126.11, 2.0, mode="cpd"), (TARGET,)),
    Claim("4.1.2", "fig09_10", "CPD: lowest bit speed", "113.81 rpm",
          value("bit_speed_min_rpm", 113.81, 2.0, mode="cpd"), (TARGET,)),
    Claim("4.1.2", "fig09_10", "CPD: highest bit axial velocity", "0.0027 m/s",
          value("bit_axial_velocity_max", 0.0027, 0.0005, mode="cpd")),
    Claim("4.1.2", "fig09_10", "CPD: lowest bit axial velocity", "0.0018 m/s",
          value("bit_axial_velocity_min", 0.0018, 0.0005, mode="cpd")),
    Claim("4.1.2", "fig09_10", "CPD: severity class 0 (axial and torsional)", "level 0",
          bands({"axial_level": 0, "torsional_level": 0}, _mode("cpd"))),
    Claim("4.1.2", "fig09_10", "CPD raises the rate of penetration (penetration over 180 s)",
          "+4.6 %", check(_rop_gain), (TARGET, CONSTRUCTION)),
    # Sec. 4.2.1: axial amplitude (Fig. 11)
    Claim("4.2.1", "fig11", "every impact case is safe (axial and torsional)", "all safe",
          bands({"axial_band": "safe", "torsional_band": "safe"}, _impact)),
    Claim("4.2.1", "fig11", "no impact: axial moderate, torsional severe", "moderate / severe",
          bands({"axial_band": "moderate", "torsional_band": "severe"},
                _no_impact)),
    *(Claim("4.2.1", "fig11", f"Ft = {ft:g} N m: Sa rises with Fa", "rises",
            trend("Sa", FA, "rises", **{FT: ft})) for ft in (0.0, 500.0, 1000.0)),
    Claim("4.2.1", "fig11", "Ft = 0: S1 rises with Fa", "rises",
          trend("S1", FA, "rises", **{FT: 0.0})),
    Claim("4.2.1", "fig11", "Ft = 500 N m: S1 falls, then rises with Fa", "falls then rises",
          trend("S1", FA, "falls then rises", **{FT: 500.0})),
    Claim("4.2.1", "fig11", "Ft = 1000 N m: S1 falls with Fa", "falls",
          trend("S1", FA, "falls", **{FT: 1000.0})),
    Claim("4.2.1", "fig11", "CPD beats pure axial impact (lower S1)", "every Fa",
          check(_cpd_beats_axial)),
    Claim("4.2.1", "fig11", "optimum pairs (also abstract, conclusions)",
          "5 kN -> 500 N m, 10 kN -> 1000 N m", check(_optima)),
    # Sec. 4.2.2: torsional amplitude (Fig. 12)
    *(Claim("4.2.2", "fig12", f"Fa = {fa / 1e3:g} kN: Ft has a negligible effect on Sa", "flat",
            trend("Sa", FT, "flat", **{FA: fa})) for fa in (0.0, 5e3, 10e3)),
    Claim("4.2.2", "fig12", "CPD gives higher Sa than pure torsional impact", "Sa(Fa>0) > Sa(0)",
          check(_cpd_sa_above_torsional)),
    Claim("4.2.2", "fig12", "Fa = 0: S1 first falls, then rises with Ft", "falls then rises",
          trend("S1", FT, "falls then rises", **{FA: 0.0})),
    Claim("4.2.2", "fig12", "Fa = 5 kN: S1 first falls, then rises with Ft", "falls then rises",
          trend("S1", FT, "falls then rises", **{FA: 5e3})),
    Claim("4.2.2", "fig12", "the Ft of the S1 minimum grows with Fa", "grows",
          check(_inflection_grows)),
    Claim("4.2.2", "fig12", "Fa = 10 kN: S1 falls with Ft", "falls",
          trend("S1", FT, "falls", **{FA: 10e3})),
    # Sec. 4.2.3: frequency (Fig. 13)
    Claim("4.2.3", "fig13", "all frequencies safe, no stick-slip", "all safe",
          bands({"axial_band": "safe", "torsional_band": "safe"})),
    Claim("4.2.3", "fig13", "Sa over f: rises, falls at 40 Hz, rises again", "N-shaped",
          trend("Sa", F, "N-shaped", turn_at=40.0)),
    Claim("4.2.3", "fig13", "S1 over f: rises, then falls, turning at 40 Hz", "rises then falls",
          trend("S1", F, "rises then falls", turn_at=40.0)),
    Claim("4.2.3", "fig13", "10-30 Hz recommended (also conclusions)", "10-30 Hz",
          check(_best_frequency)),
    # Sec. 4.2.4: rock strength (Fig. 14)
    Claim("4.2.4", "fig14", "non-impact: Sa rises with rock strength", "rises",
          trend("Sa", EPS, "rises", mode="none")),
    Claim("4.2.4", "fig14", "non-impact: S1 rises with rock strength", "rises",
          trend("S1", EPS, "rises", mode="none")),
    Claim("4.2.4", "fig14", "non-impact: safe below 120 MPa", "safe",
          bands({"axial_band": "safe", "torsional_band": "safe"}, _mode("none", **{EPS: LOW}))),
    Claim("4.2.4", "fig14", "non-impact: from 120 MPa axial moderate, torsional severe",
          "moderate / severe", bands({"axial_band": "moderate", "torsional_band": "severe"},
                                     _mode("none", **{EPS: HIGH}))),
    Claim("4.2.4", "fig14", "CPD: safe at every strength", "safe",
          bands({"axial_band": "safe", "torsional_band": "safe"}, _mode("cpd"))),
    Claim("4.2.4", "fig14", "CPD: Sa falls as strength rises", "falls",
          trend("Sa", EPS, "falls", mode="cpd")),
    Claim("4.2.4", "fig14", "CPD: S1 falls as strength rises", "falls",
          trend("S1", EPS, "falls", mode="cpd")),
    Claim("4.2.4", "fig14", "below 120 MPa CPD's indices are slightly above non-impact's",
          "CPD higher", check(_cpd_above_none(EPS, 119e6))),
    Claim("conclusions", "fig14", "the benefit of CPD grows with rock strength", "grows",
          check(_benefit_grows(EPS))),
    # Sec. 4.2.5: string length (Fig. 15)
    *(Claim("4.2.5", "fig15", f"{m}: {v} rises with pipe length", "rises",
            trend(v, LP, "rises", mode=m)) for m in ("none", "cpd") for v in ("Sa", "S1")),
    Claim("4.2.5", "fig15", "non-impact: safe below 1500 m", "safe",
          bands({"axial_band": "safe", "torsional_band": "safe"}, _mode("none", **{LP: (0, 1500)}))),
    Claim("4.2.5", "fig15", "non-impact: above 2000 m moderate, then severe", "moderate/severe",
          check(_moderate_then_severe)),
    Claim("4.2.5", "fig15", "CPD: safe at every length", "safe",
          bands({"axial_band": "safe", "torsional_band": "safe"}, _mode("cpd"))),
    Claim("4.2.5", "fig15", "below 1500 m CPD's indices are slightly above non-impact's",
          "CPD higher", check(_cpd_above_none(LP, 1500.0))),
    Claim("conclusions", "fig15", "the benefit of CPD grows with string length", "grows",
          check(_benefit_grows(LP))),
)


@dataclass(frozen=True)
class Row:
    claim: Claim
    ours: str
    verdict: str
    #: (setting, ours, verdict) of the same claim on results at other settings
    checks: tuple[tuple[str, str, str], ...] = ()

    @property
    def robust(self) -> str:
        """``robust`` if every other setting gives the same verdict, else ``not robust`` with
        the numbers of each setting that differs; empty if unchecked or not run."""
        if not self.checks or self.verdict == NOT_RUN:
            return ""
        differ = [c for c in self.checks if c[2] != self.verdict]
        if not differ:
            return "robust"
        return "not robust: " + "; ".join(f"{label}: {ours} ({verdict})"
                                          for label, ours, verdict in differ)


def compare(ds: xr.Dataset, study: str | None = None) -> list[Row]:
    """Evaluate every claim whose evidence is in ``ds`` (a results file of ``study``, by
    default its ``sweep_name`` attribute)."""
    study = study or ds.attrs.get("sweep_name", "")
    rows = []
    for claim in CLAIMS:
        if claim.study == study:
            try:
                ours, verdict = claim.evaluate(ds)
            except (KeyError, ValueError, IndexError) as exc:  # a grid without the point
                ours, verdict = f"cannot evaluate on this grid ({exc})", NOT_RUN
            rows.append(Row(claim, ours, verdict))
    return rows


def _sweep_difference(got, want) -> str:
    """The first way sweep ``got`` differs from ``want`` in what the claims read (preset,
    ``[params]``, axes, solver), as "<theirs>, not <ours>", or "" if it does not."""
    def grid(sweep):
        return " x ".join(f"{a.name} {len(a)}" for a in sweep.grid.axes)

    def grading(sweep):  # the thresholds, whatever the table's description
        t = sweep.severity
        return None if t is None else (t.Sa, t.S1, t.S2, t.bands)
    if got.preset != want.preset:
        return f"preset {got.preset!r}, not {want.preset!r}"
    if got.grid.base != want.grid.base:
        keys = sorted(set(got.grid.base) ^ set(want.grid.base) | {
            k for k in got.grid.base if got.grid.base.get(k) != want.grid.base.get(k)})
        return f"[params] differ in {', '.join(keys)}"
    if [(a.name, a.values, a.sets) for a in got.grid.axes] != \
            [(a.name, a.values, a.sets) for a in want.grid.axes]:
        return f"a grid of {grid(got)}, not the shipped {grid(want)} or other values"
    for key in ("dt", "t_end", "t_transient", "dt_safety", "history_resolution",
                "history_sectors"):
        theirs, ours = getattr(got.solver, key), getattr(want.solver, key)
        if theirs != ours:
            return f"solver.{key} = {theirs!r}, not {ours!r}"
    if grading(got) != grading(want):
        return "graded with another [severity] table"
    return ""


def check_study(ds: xr.Dataset, study: str, path: str | Path = "") -> None:
    """Raise ValueError (the message starts with ``path``) unless ``ds`` holds the results of
    the study's shipped sweep: its ``sweep_name``, and, where ``sweeps/<study>.toml`` is at
    hand (a source checkout), the same preset, ``[params]``, axes and solver as that file."""
    from cpd_sweep.sweep.sweepfile import load_sweep, parse_sweep
    run = f"; run python -m cpd_sweep sweeps/{study}.toml"
    name = ds.attrs.get("sweep_name")
    if name != study:
        if name:
            it = f"the {name} sweep"
        elif "case_toml" in ds.attrs:
            it = f"a single case run, {ds.attrs.get('title', '')!r}"
        else:
            it = "not a sweep results file of cpd_sweep: no sweep_name attribute"
        raise ValueError(f"{path}: not the {study} sweep (it is {it}){run}")
    shipped = SWEEPS / f"{study}.toml"
    if not shipped.exists():  # an installed package without the sweep files: the name must do
        return
    try:
        got = parse_sweep(ds.attrs["sweep_toml"], max_points=10 ** 9)
    except (KeyError, ValueError) as exc:
        raise ValueError(f"{path}: not the {study} sweep (its sweep_toml attribute is missing "
                         f"or not a valid sweep file: {exc}){run}") from None
    diff = _sweep_difference(got, load_sweep(shipped))
    if diff:
        raise ValueError(f"{path}: not the {study} sweep of {shipped} (it has {diff}){run}")


def open_results(path: str | Path) -> xr.Dataset:
    """A results file read whole into memory; ValueError naming the path if it cannot be
    read (truncated, damaged, not NetCDF)."""
    try:
        with xr.open_dataset(path) as ds:
            return ds.load()
    except (OSError, RuntimeError, ValueError, KeyError) as exc:
        raise ValueError(f"{path}: cannot be read as a NetCDF results file (truncated or "
                         f"damaged? {type(exc).__name__}: {exc})") from None


def setting(ds: xr.Dataset) -> str:
    """The numerical setting of a results file: time step and analysis window."""
    t_end = re.search(r"t_end=([0-9.eE+-]+)", ds.attrs.get("solver", ""))
    dt = float(np.nanmax(ds["dt"].values)) if "dt" in ds else float("nan")
    window = f"{float(ds.attrs['t_transient']):g}-{float(t_end.group(1)):g} s" \
        if t_end and "t_transient" in ds.attrs else "?"
    return f"dt {dt:g} s, window {window}"


def _study_rows(folder: Path, study: str, shipped: bool = True) -> tuple[list[Row], str]:
    """The study's rows from ``folder/<study>.nc`` and its setting; ``shipped``: the file must
    be the shipped sweep (:func:`check_study`), else only a sweep of that name (a variant at
    another dt or window)."""
    path = Path(folder) / f"{study}.nc"
    if not path.exists():
        return [Row(c, "-", NOT_RUN) for c in CLAIMS if c.study == study], ""
    ds = open_results(path)
    if shipped:
        check_study(ds, study, path)
    elif ds.attrs.get("sweep_name") != study:
        raise ValueError(f"{path}: not a variant of the {study} sweep (its sweep_name is "
                         f"{ds.attrs.get('sweep_name')!r})")
    return compare(ds, study), setting(ds)


def report(results_dir: str | Path = "results", others: tuple = ()) -> list[Row]:
    """Every claim, evaluated on ``results_dir/<study>.nc`` where that file exists; with
    ``others``, folders of the same studies at other settings (dt/2, an earlier window), each
    row also carries their verdicts for :attr:`Row.robust`. Raises ValueError naming the file
    for one that is not the study's sweep (:func:`check_study`) or cannot be read."""
    rows = []
    for study in dict.fromkeys(c.study for c in CLAIMS):
        base, _ = _study_rows(results_dir, study)
        checks: list[list[tuple[str, str, str]]] = [[] for _ in base]
        for folder in others:
            other, label = _study_rows(folder, study, shipped=False)
            for k, r in enumerate(other):
                if r.verdict != NOT_RUN:
                    checks[k].append((label, r.ours, r.verdict))
        rows += [Row(r.claim, r.ours, r.verdict, tuple(c)) for r, c in zip(base, checks)]
    return rows


def summary(rows: list[Row]) -> str:
    """The count of verdicts, of weak evidence among the reproduced, and of robust verdicts."""
    counts = ", ".join(f"{v} {sum(r.verdict == v for r in rows)}" for v in VERDICTS)
    weak = [r for r in rows if r.verdict == REPRODUCED and r.claim.evidence]
    kinds = {k: sum(k in r.claim.evidence for r in weak) for k in EVIDENCE}
    text = f"{counts} (of {len(rows)}); weak evidence among the reproduced: {len(weak)} (" + \
        ", ".join(f"{k} {n}" for k, n in kinds.items()) + ")"
    checked = [r for r in rows if r.robust]
    if checked:
        shaky = [r for r in checked if r.robust != "robust"]
        text += f"; not robust: {len(shaky)} of {len(checked)} checked"
        solid = [r for r in checked if r.robust == "robust" and r.verdict == REPRODUCED
                 and not r.claim.evidence]
        text += f"; reproduced, robust and not weak: {len(solid)}"
    return text


def markdown(rows: list[Row]) -> str:
    """The rows as a markdown table (section, claim, paper, ours, verdict, evidence, robust,
    command) and the :func:`summary` line."""
    lines = ["| § | claim | paper | ours | verdict | weak evidence | robust | command |",
             "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        c = r.claim
        lines.append(f"| {c.section} | {c.text} | {c.paper} | {r.ours} | {r.verdict} | "
                     f"{', '.join(c.evidence)} | {r.robust or '-'} | `{c.command}` |")
    lines += ["", summary(rows)]
    return "\n".join(lines)
