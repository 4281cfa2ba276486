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
    "fig13": ["all frequencies safe, no stick-slip",
              "S1 over f: rises, then falls, turning at 40 Hz"],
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
