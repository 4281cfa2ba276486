"""The paper's 65 quantitative claims as data: one :class:`~cpd_sweep.study.verdicts.Claim` per
item of the checklist in ``../shared/reference/parameters.md``, with the checks that are
particular to one claim. The rules that judge them are in :mod:`cpd_sweep.study.verdicts`.
"""
from __future__ import annotations

import numpy as np

from cpd_sweep.study.trends import shape_of, turning_index
from cpd_sweep.study.verdicts import (
    CONSTRUCTION,
    EPS,
    FA,
    FITTED,
    FT,
    LP,
    TARGET,
    VACUOUS,
    Claim,
    F,
    _fmt,
    bands,
    check,
    curve,
    point,
    trend,
    trend_tolerance,
    value,
)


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


#: share of the 30 s window (0.1 %, 30 ms) below which time stuck, backwards or off bottom
#: is a switch of the bit-rock law chattering for a few steps, not a phase: the 5.9 Hz
#: oscillation of paper_stickslip at dt = 5e-5 s is off bottom for one sample (1.7e-6)
MIN_SHARE = 1e-3


def _bounce(ds):
    off = float(point(ds, mode="none")["bounce_fraction"])
    return f"off bottom {100 * off:.3g} % of time", off >= MIN_SHARE


def _sticks(p, reverse=False) -> bool:
    return float(p["stick_fraction"]) >= MIN_SHARE and \
        (float(p["S2"]) / 100 >= MIN_SHARE or not reverse)


def _stick_text(p) -> str:
    return f"stick {100 * float(p['stick_fraction']):.3g} % of time, " \
        f"backward {float(p['S2']):.3g} %"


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
