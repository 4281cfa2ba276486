"""The checks particular to one claim of the paper (the table of claims is
:mod:`cpd_sweep.study.claims`): each takes a study's results Dataset and returns ``(ours,
verdict)``, the text of what we found and True / None (partly) / False or ``VACUOUS``, as
:func:`cpd_sweep.study.verdicts.check` wants; the masks (:func:`impact`, :func:`no_impact`,
:func:`mode_points`) pick a claim's points for :func:`~cpd_sweep.study.verdicts.bands`.
"""
from __future__ import annotations

import numpy as np

from cpd_sweep.study.trends import shape_of, turning_index
from cpd_sweep.study.verdicts import (
    F,
    FA,
    FT,
    LP,
    VACUOUS,
    _fmt,
    curve,
    point,
    trend_tolerance,
)


def _optimum_ft(ds, fa):
    s1 = point(ds, **{FA: fa})["S1"].sortby(FT)
    return float(s1[FT][int(np.nanargmin(s1.values))])


def optima(ds):
    got = {fa: _optimum_ft(ds, fa) for fa in (5e3, 10e3)}
    ours = ", ".join(f"{fa / 1e3:g} kN -> {ft:g} N m" for fa, ft in got.items())
    return ours, got == {5e3: 500.0, 10e3: 1000.0}


def cpd_beats_axial(ds):
    s1 = ds["S1"].sortby(FA).sortby(FT)
    wins = [float(s1.sel({FA: fa}).isel({FT: slice(1, None)}).min()) <
            float(s1.sel({FA: fa}).isel({FT: 0})) for fa in s1[FA].values[1:]]
    return f"{sum(wins)} of {len(wins)} Fa > 0", all(wins) or (None if any(wins) else False)


def cpd_sa_above_torsional(ds):
    sa = ds["Sa"].sortby(FA).isel({FT: slice(1, None)}).mean(FT).values  # impact points
    return f"mean Sa over Ft > 0: {_fmt(sa)} at Fa = 0, 5, 10 kN", bool(np.all(sa[1:] > sa[0]))


def inflection_grows(ds):
    curves = [curve(ds, "S1", FT, **{FA: fa}) for fa in (0.0, 5e3)]
    where = [turning_index(y, trend_tolerance(y)) for y in curves]
    fts = np.sort(ds[FT].values)
    got = [None if w is None else float(fts[w]) for w in where]
    ours = f"minimum at Ft = {got[0]} (Fa 0), {got[1]} (Fa 5 kN) N m"
    return ours, None not in got and got[1] > got[0]


def penetration_equal(ds):
    p = [float(point(ds, mode=m)["penetration"]) for m in ("none", "cpd")]
    rel = p[1] / p[0] - 1.0
    return f"{p[0]:.4g} vs {p[1]:.4g} m ({100 * rel:+.1f} %)", abs(rel) < 0.05


#: s: the penetration window of the ROP claim, two periods of the about 90 s beat of the
#: hard-rock oscillation (a 30 s window gives 0.988-1.010 V0 T depending on where it falls)
ROP_WINDOW = 180.0


def rop_gain(ds):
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


def bounce(ds):
    off = float(point(ds, mode="none")["bounce_fraction"])
    return f"off bottom {100 * off:.3g} % of time", off >= MIN_SHARE


def sticks(p, reverse=False) -> bool:
    return float(p["stick_fraction"]) >= MIN_SHARE and \
        (float(p["S2"]) / 100 >= MIN_SHARE or not reverse)


def stick_text(p) -> str:
    return f"stick {100 * float(p['stick_fraction']):.3g} % of time, " \
        f"backward {float(p['S2']):.3g} %"


def stick_slip(mode, want: bool, reverse=False):
    def test(ds):
        p = point(ds, mode=mode) if "mode" in ds.dims else point(ds)
        return stick_text(p), sticks(p, reverse) == want
    return test


def stick_slip_removed(ds):
    """CPD removes stick-slip: vacuous when the case without impact never sticks."""
    none, cpd = point(ds, mode="none"), point(ds, mode="cpd")
    ours = f"none: {stick_text(none)}; CPD: {stick_text(cpd)}"
    if not sticks(none):
        return ours, VACUOUS
    return ours, not sticks(cpd)


def benefit_grows(along):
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


def cpd_above_none(along, below):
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


def best_frequency(ds):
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


def moderate_then_severe(ds):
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


def impact(ds):
    """The points with an impact load (either amplitude above 0)."""
    return (ds[FA] > 0) | (ds[FT] > 0)


def no_impact(ds):
    """The points without impact (both amplitudes 0)."""
    return (ds[FA] == 0) & (ds[FT] == 0)


def mode_points(m, **cond):
    """The points of mode ``m`` with ``lo <= key <= hi`` for each ``key=(lo, hi)``."""
    def mask(ds):
        out = ds["mode"] == m
        for key, (lo, hi) in cond.items():
            out = out & (ds[key] >= lo) & (ds[key] <= hi)
        return out
    return mask
