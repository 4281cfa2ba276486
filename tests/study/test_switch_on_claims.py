"""The switch-on rows of the claims table (study/switch_on_claims.py) on synthetic results
whose answer is known: each rule must say reproduced where the cure happens, not where it does
not, and vacuous where there is no stick-slip to cure."""
import numpy as np
import xarray as xr

from cpd_sweep.study import paper, verdicts
from cpd_sweep.study.switch_on_claims import SWITCH_ON_CLAIMS

FA = np.array([0.0, 2.5e3, 5e3, 10e3])
FT = np.array([0.0, 500.0, 1000.0])
HEADLINE, GRID, CONTINUATION = SWITCH_ON_CLAIMS


def cure_map(stuck):
    """A Fa x Ft result whose stick fraction is ``stuck(fa, ft)``."""
    sf = np.array([[stuck(a, t) for t in FT] for a in FA])
    dims = (verdicts.FA, verdicts.FT)
    return xr.Dataset({"stick_fraction": (dims, sf), "S2": (dims, 50 * sf),
                       "S1": (dims, np.where(sf > 0, 1.1, 0.05))},
                      coords={verdicts.FA: FA, verdicts.FT: FT})


def test_the_headline_row_follows_the_paper_point():
    cured = cure_map(lambda a, t: 0.0 if (a, t) == (5e3, 1e3) else 0.2)
    assert HEADLINE.evaluate(cured)[1] == verdicts.REPRODUCED
    assert HEADLINE.evaluate(cure_map(lambda a, t: 0.2))[1] == verdicts.NOT
    never = cure_map(lambda a, t: 0.0)  # no stick-slip to begin with
    assert HEADLINE.evaluate(never)[1] == verdicts.VACUOUS


def test_the_grid_row_counts_the_impact_points_that_still_stick():
    assert GRID.evaluate(cure_map(lambda a, t: 0.2 if a == t == 0 else 0.0))[1] == \
        verdicts.REPRODUCED
    some = GRID.evaluate(cure_map(lambda a, t: 0.0 if a >= 5e3 else 0.2))
    assert some[1] == verdicts.PARTLY and some[0].startswith("5 of 11")
    assert GRID.evaluate(cure_map(lambda a, t: 0.2))[1] == verdicts.NOT


def continuation(up, down):
    sf = np.stack([up, down], axis=-1)
    dims = (verdicts.FA, "direction")
    return xr.Dataset({"stick_fraction": (dims, sf), "S2": (dims, 0 * sf),
                       "S1": (dims, np.where(sf > 0, 1.1, 0.05))},
                      coords={verdicts.FA: FA, "direction": ["up", "down"]})


def test_the_continuation_row_reads_both_branches():
    on = np.array([0.2, 0.2, 0.0, 0.0])
    assert CONTINUATION.evaluate(continuation(on, on))[1] == verdicts.REPRODUCED
    # hysteresis: cured going up, the stick-slip stays coming down
    assert CONTINUATION.evaluate(continuation(on, np.full(4, 0.2)))[1] == verdicts.PARTLY
    assert CONTINUATION.evaluate(continuation(np.full(4, 0.2), np.full(4, 0.2)))[1] == \
        verdicts.NOT


def test_the_rows_are_counted_apart_from_the_papers_65():
    rows = [paper.Row(c, "-", verdicts.NOT) for c in paper.CLAIMS]
    text = paper.summary(rows)
    n = len(paper.PAPER_CLAIMS)
    assert f"not {n}, vacuous 0, not run 0 (of {n})" in text
    assert "switch-on" in text and "not 3, vacuous 0, not run 0 (of 3)" in text
