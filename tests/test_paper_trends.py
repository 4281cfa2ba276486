"""Regression of the paper's parameter-study trends that the `paper` preset reproduces
(docs/validation.md), on small grids of the real sweep files (tests/golden/small_studies.py).

Two checks per study: the claims listed below come out `reproduced` on the fresh small grid
(cpd_sweep.paper evaluates them, as for the full figures), and every summary agrees with the
golden file to 1 %. After an intended change of the physics regenerate the golden files with

    python tests/golden/small_studies.py

Cost: 27 points of 600 s on 2 workers, about 75 s.
"""
import numpy as np
import pytest
import xarray as xr
from distributed import LocalCluster

from cpd_sweep import paper
from golden.small_studies import COMPARED, GOLDEN, SMALL_AXES, run_small

#: per study, the claims (paper.CLAIMS texts) we reproduce and that the small grid can show
REPRODUCED = {
    "fig11": ["Ft = 1000 N m: S1 falls with Fa"],
    "fig12": ["Fa = 0 kN: Ft has a negligible effect on Sa",
              "Fa = 10 kN: Ft has a negligible effect on Sa",
              "CPD gives higher Sa than pure torsional impact"],
    "fig13": ["all frequencies safe, no stick-slip"],  # S1 turns at 20 Hz, not 40: partly
    "fig14": ["non-impact: Sa rises with rock strength",
              "non-impact: S1 rises with rock strength", "CPD: safe at every strength"],
    "fig15": ["CPD: safe at every length"],
}


@pytest.fixture(scope="module")
def small_results(tmp_path_factory):
    out = tmp_path_factory.mktemp("small")
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster:
        return {s: run_small(s, out / f"{s}.nc", scheduler=cluster.scheduler_address)
                for s in SMALL_AXES}


@pytest.mark.parametrize("study", sorted(SMALL_AXES))
def test_reproduced_trends_hold(study, small_results):
    verdicts = {r.claim.text: (r.verdict, r.ours) for r in paper.compare(small_results[study])}
    for text in REPRODUCED[study]:
        assert verdicts[text][0] == paper.REPRODUCED, (text, verdicts[text][1])


@pytest.mark.parametrize("study", sorted(SMALL_AXES))
def test_summaries_match_golden(study, small_results):
    with xr.open_dataset(GOLDEN / f"{study}_small.nc") as golden:
        new = small_results[study]
        for var in COMPARED:
            np.testing.assert_allclose(new[var].values.astype(float),
                                       golden[var].values.astype(float), rtol=0.01, atol=1e-4,
                                       err_msg=f"{study}: {var}")


def test_stickslip_preset_sticks_and_slips_in_hard_rock():
    """The rival preset exists for one property the paper reports and `paper` lacks: hard rock
    without impact, from the steady start, sticks (bit at rest), turns backwards and bounces
    (docs/validation.md: S1 1.32, 15.7 % stuck, 18.7 % backward at 570-600 s)."""
    from cpd_sweep.config import merged_params
    from cpd_sweep.metrics import SUMMARY_NAMES
    from cpd_sweep.model import Output, Solver, run_point
    r = run_point(merged_params("paper_stickslip", {}),
                  Solver(dt=1e-4, t_end=600.0, t_transient=570.0), Output(stride=10))
    s = dict(zip(SUMMARY_NAMES, r.summary))
    assert s["S1"] > 1.0 and s["stick_fraction"] > 0.05 and s["S2"] > 5.0
    assert s["bounce_fraction"] > 0.0
