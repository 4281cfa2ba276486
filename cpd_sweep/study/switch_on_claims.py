"""The paper's headline asked as a driller asks it (issue 11): stick-slip is there, then the
CPD tool starts. These rows join the claims table (:mod:`cpd_sweep.study.paper`) in a section
of their own, ``switch-on``: they re-ask claims of Sec. 4.1.2 and 4.2.1 on the switch-on
studies (``sweeps/cure_map.toml``: CPD ramped on at 300 s into the stick-slip developed from
rest; ``sweeps/fig11_continuation.toml``: Fa up and down at Ft = 1 kN m, each point from the
previous point's final state), so they are not counted among the paper's 65.
"""
from __future__ import annotations

import numpy as np

from cpd_sweep.study.claim_checks import stick_text, sticks
from cpd_sweep.study.verdicts import FA, FT, VACUOUS, Claim, check, point

SECTION = "switch-on"
PAPER_FA, PAPER_FT = 5e3, 1e3  # N, N m: the paper's CPD operating point


def _cure_at_the_paper_loads(ds):
    """CPD (5 kN, 1 kN m) switched on into the stick-slip removes it; vacuous where the run
    without impact does not stick by the end."""
    none = point(ds, **{FA: 0.0, FT: 0.0})
    cpd = point(ds, **{FA: PAPER_FA, FT: PAPER_FT})
    ours = f"without impact: {stick_text(none)}; CPD: {stick_text(cpd)}, S1 " \
           f"{float(cpd['S1']):.3g}"
    if not sticks(none):
        return ours, VACUOUS
    return ours, not sticks(cpd)


def _grid_cures(ds):
    """Every impact pair of the Fig. 11 grid (Fa <= 10 kN, Ft <= 1 kN m, not both 0) removes
    the stick-slip: reproduced if all do, partly if some, not if none."""
    fa, ft = ds[FA], ds[FT]
    grid = ds.where((fa <= 10e3) & (ft <= 1e3) & ((fa > 0) | (ft > 0)), drop=True)
    sticking = [bool(sticks(grid.sel({FA: a, FT: t})))
                for a in grid[FA].values for t in grid[FT].values
                if np.isfinite(float(grid["stick_fraction"].sel({FA: a, FT: t})))]
    n, stuck = len(sticking), sum(sticking)
    ours = f"{stuck} of {n} impact points still stick; S1 " \
           f"{float(grid['S1'].min()):.3g}-{float(grid['S1'].max()):.3g}"
    return ours, (True if stuck == 0 else None if stuck < n else False)


def _continuation_cures(ds):
    """Along Fa at Ft = 1 kN m, up and down from the stick-slip: no stick for Fa >= 5 kN."""
    big = ds.where(ds[FA] >= PAPER_FA, drop=True)
    sticking = [bool(sticks(big.sel({FA: a, "direction": d})))
                for a in big[FA].values for d in big["direction"].values]
    n, stuck = len(sticking), sum(sticking)
    s1 = ds["S1"]
    ours = f"{stuck} of {n} points (Fa >= 5 kN, up and down) still stick; S1 up " \
           f"{float(s1.sel(direction='up').min()):.3g}-{float(s1.sel(direction='up').max()):.3g}," \
           f" down {float(s1.sel(direction='down').min()):.3g}-" \
           f"{float(s1.sel(direction='down').max()):.3g}"
    return ours, (True if stuck == 0 else None if stuck < n else False)


SWITCH_ON_CLAIMS = (
    Claim(SECTION, "cure_map", "headline (4.1.2): CPD at the paper's loads, switched on into a "
          "developed hard-rock stick-slip, removes it", "stick-slip without impact, no stick "
          "with CPD (5 kN, 1 kN m)", check(_cure_at_the_paper_loads)),
    Claim(SECTION, "cure_map", "4.2.1 from a developed stick-slip: every impact pair of the "
          "Fig. 11 grid removes it", "every impact case safe", check(_grid_cures)),
    Claim(SECTION, "fig11_continuation", "4.2.1 along Fa at Ft = 1 kN m, going up and coming "
          "down from a developed stick-slip: no stick for Fa >= 5 kN", "stick-slip removed",
          check(_continuation_cures)),
)
