"""The paper's quantitative claims, and how our results compare with each of them.

One :class:`Claim` per item of the checklist in ``../shared/reference/parameters.md``
(Sections 3, 4.1, 4.2.1-4.2.5 and the conclusions). Each claim names the study (sweep file)
whose results hold the evidence and knows how to read it: a value with a tolerance, a trend
along an axis (:mod:`cpd_sweep.trends`), or severity bands. :func:`compare` evaluates the
claims of one results file, :func:`report` those of a results folder as the markdown table of
``docs/validation.md``:

    python -m cpd_sweep compare results/          # every study found in results/

Verdicts: ``reproduced`` (within the claim's tolerance, or the same trend word); ``partly``
(within three tolerances; or a trend with the same end-to-end direction, or a shape with the
claimed first leg; or at least half of the points of a band claim); ``not``; ``not run`` when
the results file is missing.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np
import xarray as xr

from cpd_sweep.trends import legs, shape_of, turning_index

REPRODUCED, PARTLY, NOT, NOT_RUN = "reproduced", "partly", "not", "not run"
SWEEPS = Path(__file__).resolve().parents[1] / "sweeps"  # the shipped studies (source checkout)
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
    """A number: ``ds[var]`` at ``where`` against ``paper_value`` +- ``tolerance``."""
    def evaluate(ds):
        ours = float(point(ds, **where)[var])
        err = abs(ours - paper_value)
        verdict = (REPRODUCED if err <= tolerance else PARTLY if err <= 3 * tolerance else NOT)
        return f"{ours:.4g}", verdict
    return evaluate


def trend(var: str, along: str, expected: str, **where):
    """A trend word (:func:`cpd_sweep.trends.shape_of`) of ``var`` along ``along``."""
    def evaluate(ds):
        y = curve(ds, var, along, **where)
        tol = trend_tolerance(y)
        got = shape_of(y, tol)
        verdict = REPRODUCED if got == expected else PARTLY if _half_right(y, tol, expected) \
            else NOT
        return f"{got} {_fmt(y)}", verdict
    return evaluate


def _half_right(y, tol, expected) -> bool:
    signs = legs(y, tol)
    if 0 in signs or not signs:
        return False
    if expected in ("rises", "falls"):  # overall direction right, not monotone
        return np.sign(y[-1] - y[0]) == (1 if expected == "rises" else -1) and \
            abs(y[-1] - y[0]) > tol
    first = {"falls then rises": -1, "rises then falls": 1, "N-shaped": 1}.get(expected)
    return first is not None and signs[0] == first


def bands(expected: dict, where: Callable[[xr.Dataset], xr.Dataset]):
    """Severity bands, e.g. ``{"axial_band": "safe", "torsional_band": "safe"}``, at every
    point of ``where(ds)``."""
    def evaluate(ds):
        sub = where(ds)
        ok = np.ones(sub["status"].shape, bool)
        for var, band in expected.items():
            if isinstance(band, int):  # a severity level
                ok &= sub[var].values.astype(float) == band
            else:
                ok &= np.isin(sub[var].values.astype(str), np.atleast_1d(band))
        n, k = ok.size, int(ok.sum())
        verdict = REPRODUCED if k == n else PARTLY if 2 * k >= n else NOT
        return f"{k} of {n} points", verdict
    return evaluate


def check(test: Callable[[xr.Dataset], tuple[str, bool | None]]):
    """A bespoke claim: ``test(ds) -> (ours, True | False | None=partly)``."""
    def evaluate(ds):
        ours, ok = test(ds)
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


def _rop_gain(ds):
    r = [float(point(ds, mode=m)["rop"]) for m in ("none", "cpd")]
    gain = 100 * (r[1] / r[0] - 1.0)
    return f"{gain:+.1f} %", True if abs(gain - 4.6) <= 1.0 else (None if gain > 0 else False)


def _bounce(ds):
    off = float(point(ds, mode="none")["bounce_fraction"])
    return f"off bottom {100 * off:.1f} % of time", off > 0


def _stick_slip(mode, want: bool, reverse=False):
    def test(ds):
        p = point(ds, mode=mode) if "mode" in ds.dims else point(ds)
        stick, back = float(p["stick_fraction"]), float(p["S2"])
        ours = f"stick {100 * stick:.1f} % of time, backward {back:.1f} %"
        sticks = stick > 0 and (back > 0 or not reverse)
        return ours, sticks == want
    return test


def _benefit_grows(along):
    """CPD's benefit, S1(none) - S1(cpd), is positive and rises along ``along``."""
    def test(ds):
        gain = curve(ds, "S1", along, mode="none") - curve(ds, "S1", along, mode="cpd")
        got = shape_of(gain, trend_tolerance(gain))
        positive = bool(np.all(gain > 0))
        ours = f"S1(none) - S1(cpd): {got} {_fmt(gain)}"
        if got == "rises" and positive:
            return ours, True
        return ours, None if gain[-1] > gain[0] and gain[-1] > 0 else False
    return test


def _cpd_above_none(along, below):
    def test(ds):
        sub = ds.where(ds[along] < below, drop=True)
        higher = [(float(point(sub, mode="cpd", **{along: x})[v]) >
                   float(point(sub, mode="none", **{along: x})[v]))
                  for x in sub[along].values for v in ("Sa", "S1")]
        return f"{sum(higher)} of {len(higher)} (Sa, S1) pairs higher with CPD", \
            all(higher) or (None if any(higher) else False)
    return test


def _best_frequency(ds):
    score = ds["axial_level"].astype(float) + ds["torsional_level"].astype(float) + \
        ds["Sa"] + ds["S1"]  # lowest grades first, then the lowest indices
    best = float(ds[F][int(np.nanargmin(score.values))])
    return f"lowest severity at {best:g} Hz", 10.0 <= best <= 30.0


def _impact(ds):
    return ds.where((ds[FA] > 0) | (ds[FT] > 0), drop=True)


def _mode(m, **cond):
    def sub(ds):
        out = ds.sel(mode=m)
        for key, (lo, hi) in cond.items():
            out = out.where((out[key] >= lo) & (out[key] <= hi), drop=True)
        return out
    return sub


SOFT_NONE, SOFT_CPD = {"mode": "none"}, {"mode": "cpd"}
MPA, LOW, HIGH = 1e6, (0.0, 119e6), (120e6, 1e12)

CLAIMS: tuple[Claim, ...] = (
    # Sec. 3: field validation
    Claim("3", "fig05", "stick-slip peak bit speed", "249 rpm",
          value("bit_speed_max_rpm", 249.0, 25.0)),
    Claim("3", "fig05", "stick-slip frequency", "about 0.13 Hz",
          value("stick_slip_frequency", 0.13, 0.02)),
    Claim("3", "fig05", "the bit sticks (speed drops to 0)", "stick phases",
          check(_stick_slip(None, True))),
    # Sec. 4.1.1: soft rock
    Claim("4.1.1", "fig07_08", "non-impact: steady, bit speed = top speed", "S1 = 0",
          value("S1", 0.0, 0.01, **SOFT_NONE)),
    Claim("4.1.1", "fig07_08", "non-impact: bit axial velocity = V0", "0.00222 m/s",
          value("rop", 0.00222, 0.0001, **SOFT_NONE)),
    Claim("4.1.1", "fig07_08", "CPD: highest bit speed", "126.79 rpm",
          value("bit_speed_max_rpm", 126.79, 2.0, **SOFT_CPD)),
    Claim("4.1.1", "fig07_08", "CPD: lowest bit speed", "113.19 rpm",
          value("bit_speed_min_rpm", 113.19, 2.0, **SOFT_CPD)),
    Claim("4.1.1", "fig07_08", "CPD: highest bit axial velocity", "0.0034 m/s",
          value("bit_axial_velocity_max", 0.0034, 0.0005, **SOFT_CPD)),
    Claim("4.1.1", "fig07_08", "CPD: lowest bit axial velocity", "0.001 m/s",
          value("bit_axial_velocity_min", 0.001, 0.0005, **SOFT_CPD)),
    Claim("4.1.1", "fig07_08", "CPD: Sa", "0.079 g", value("Sa", 0.079, 0.02, **SOFT_CPD)),
    Claim("4.1.1", "fig07_08", "CPD: S1 (contradicts the quoted speed band, which is 0.057)",
          "0.008", value("S1", 0.008, 0.005, **SOFT_CPD)),
    Claim("4.1.1", "fig07_08", "CPD vs non-impact: no significant difference in displacement",
          "equal penetration", check(_penetration_equal)),
    # Sec. 4.1.2: hard rock
    Claim("4.1.2", "fig09_10", "non-impact: stick-slip with reverse rotation",
          "stick and backward rotation", check(_stick_slip("none", True, reverse=True))),
    Claim("4.1.2", "fig09_10", "non-impact: bit bounce (off bottom part of the time)",
          "bounce", check(_bounce)),
    Claim("4.1.2", "fig09_10", "non-impact: slip peak bit speed", "341.78 rpm",
          value("bit_speed_max_rpm", 341.78, 30.0, mode="none")),
    Claim("4.1.2", "fig09_10", "non-impact: peak bit axial velocity", "0.15 m/s",
          value("bit_axial_velocity_max", 0.15, 0.03, mode="none")),
    Claim("4.1.2", "fig09_10", "non-impact: Sa", "1.90 g (moderate)",
          value("Sa", 1.90, 0.3, mode="none")),
    Claim("4.1.2", "fig09_10", "non-impact: S1", "1.52 (severe)",
          value("S1", 1.52, 0.2, mode="none")),
    Claim("4.1.2", "fig09_10", "CPD: stick-slip removed", "no stick",
          check(_stick_slip("cpd", False))),
    Claim("4.1.2", "fig09_10", "CPD: highest bit speed", "126.11 rpm",
          value("bit_speed_max_rpm", 126.11, 2.0, mode="cpd")),
    Claim("4.1.2", "fig09_10", "CPD: lowest bit speed", "113.81 rpm",
          value("bit_speed_min_rpm", 113.81, 2.0, mode="cpd")),
    Claim("4.1.2", "fig09_10", "CPD: highest bit axial velocity", "0.0027 m/s",
          value("bit_axial_velocity_max", 0.0027, 0.0005, mode="cpd")),
    Claim("4.1.2", "fig09_10", "CPD: lowest bit axial velocity", "0.0018 m/s",
          value("bit_axial_velocity_min", 0.0018, 0.0005, mode="cpd")),
    Claim("4.1.2", "fig09_10", "CPD: severity class 0 (axial and torsional)", "level 0",
          bands({"axial_level": 0, "torsional_level": 0}, lambda ds: ds.sel(mode=["cpd"]))),
    Claim("4.1.2", "fig09_10", "CPD raises the rate of penetration", "+4.6 %",
          check(_rop_gain)),
    # Sec. 4.2.1: axial amplitude (Fig. 11)
    Claim("4.2.1", "fig11", "every impact case is safe (axial and torsional)", "all safe",
          bands({"axial_band": "safe", "torsional_band": "safe"}, _impact)),
    Claim("4.2.1", "fig11", "no impact: axial moderate, torsional severe", "moderate / severe",
          bands({"axial_band": "moderate", "torsional_band": "severe"},
                lambda ds: ds.sel({FA: [0.0], FT: [0.0]}))),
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
          bands({"axial_band": "safe", "torsional_band": "safe"}, lambda ds: ds)),
    Claim("4.2.3", "fig13", "Sa over f: rises, falls at 40 Hz, rises again", "N-shaped",
          trend("Sa", F, "N-shaped")),
    Claim("4.2.3", "fig13", "S1 over f: rises, then falls, turning at 40 Hz", "rises then falls",
          trend("S1", F, "rises then falls")),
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
          bands({"torsional_band": ["moderate", "severe"]}, _mode("none", **{LP: (2000, 1e5)}))),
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
    from cpd_sweep.sweepfile import load_sweep, parse_sweep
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


def report(results_dir: str | Path = "results") -> list[Row]:
    """Every claim, evaluated on ``results_dir/<study>.nc`` where that file exists; raises
    ValueError naming the file for one that is not the study's sweep (:func:`check_study`)
    or cannot be read."""
    rows = []
    for study in dict.fromkeys(c.study for c in CLAIMS):
        path = Path(results_dir) / f"{study}.nc"
        if path.exists():
            ds = open_results(path)
            check_study(ds, study, path)
            rows += compare(ds, study)
        else:
            rows += [Row(c, "-", NOT_RUN) for c in CLAIMS if c.study == study]
    return rows


def markdown(rows: list[Row]) -> str:
    """The rows as a markdown table (section, claim, paper, ours, verdict, command)."""
    lines = ["| § | claim | paper | ours | verdict | command |", "|---|---|---|---|---|---|"]
    for r in rows:
        c = r.claim
        lines.append(f"| {c.section} | {c.text} | {c.paper} | {r.ours} | {r.verdict} | "
                     f"`{c.command}` |")
    counts = {v: sum(r.verdict == v for r in rows) for v in (REPRODUCED, PARTLY, NOT, NOT_RUN)}
    lines.append("")
    lines.append(", ".join(f"{k}: {n}" for k, n in counts.items()))
    return "\n".join(lines)
