"""Regression of the paper's parameter-study trends that the `paper` preset reproduces
(docs/validation.md), on small grids of the real sweep files (tests/golden/small_studies.py).

Two checks per study: the claims listed below come out `reproduced` on the fresh small grid
(cpd_sweep.study.paper evaluates them, as for the full figures), and every summary agrees with the
golden file within its own tolerance (GOLDEN_TOLERANCE). The golden comparison is a regression
guard: the golden files are this code's own earlier output, so it catches a change of the
results, not an error the code always had (the physics is checked against independent results
in test_kernel_physics, test_damping, test_convergence). After an intended change of the physics
regenerate the golden files with

    python tests/golden/small_studies.py

Cost: 27 points of 600 s on 2 workers, about 75 s.
"""
import numpy as np
import pytest
import xarray as xr
from distributed import LocalCluster
from golden.small_studies import COMPARED, GOLDEN, SMALL_AXES, run_small

from cpd_sweep.study import paper, verdicts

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


#: per summary (relative tolerance, absolute tolerance in its units): relative, so that a
#: small-valued variable is not hidden under an absolute floor (1e-4 was 4.5 % of the ROP). The
#: means move little across the studies (ROP 2.6 %, WOB and TOB means 20-30 %) and the paper's
#: ROP claim is 4.6 %: 0.2 %. The indices and speed extremes: 1 %. S2 is 0 in every study
#: (no backward rotation): 0.01 percentage points. status: exact.
GOLDEN_TOLERANCE = {"Sa": (0.01, 0.0), "S1": (0.01, 0.0), "S2": (0.01, 0.01),
                    "bit_speed_max_rpm": (0.01, 0.0), "bit_speed_min_rpm": (0.01, 0.0),
                    "rop": (0.002, 0.0), "wob_mean": (0.002, 0.0), "tob_mean": (0.002, 0.0),
                    "status": (0.0, 0.0)}


@pytest.fixture(scope="module")
def small_results(tmp_path_factory):
    out = tmp_path_factory.mktemp("small")
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster:
        return {s: run_small(s, out / f"{s}.nc", scheduler=cluster.scheduler_address)
                for s in SMALL_AXES}


@pytest.mark.parametrize("study", sorted(SMALL_AXES))
def test_reproduced_trends_hold(study, small_results):
    by_text = {r.claim.text: (r.verdict, r.ours) for r in paper.compare(small_results[study])}
    for text in REPRODUCED[study]:
        assert by_text[text][0] == verdicts.REPRODUCED, (text, by_text[text][1])


@pytest.mark.parametrize("study", sorted(SMALL_AXES))
def test_summaries_match_golden(study, small_results):
    with xr.open_dataset(GOLDEN / f"{study}_small.nc") as golden:
        new = small_results[study]
        assert set(GOLDEN_TOLERANCE) == set(COMPARED)
        for var in COMPARED:
            rtol, atol = GOLDEN_TOLERANCE[var]
            np.testing.assert_allclose(new[var].values.astype(float),
                                       golden[var].values.astype(float), rtol=rtol, atol=atol,
                                       err_msg=f"{study}: {var}")


def test_stickslip_preset_sticks_and_slips_in_hard_rock():
    """The rival preset exists for one property the paper reports and `paper` lacks: hard rock
    without impact, from the steady start, sticks (bit at rest), turns backwards and bounces
    (docs/validation.md: S1 1.32, 15.7 % stuck, 18.7 % backward at 570-600 s)."""
    from cpd_sweep.config import merged_params
    from cpd_sweep.model.metrics import SUMMARY_NAMES
    from cpd_sweep.model.point import run_point
    from cpd_sweep.model.solver import Output, Solver
    r = run_point(merged_params("paper_stickslip", {}),
                  Solver(dt=1e-4, t_end=600.0, t_transient=570.0), Output(stride=10))
    s = dict(zip(SUMMARY_NAMES, r.summary))
    assert s["S1"] > 1.0 and s["stick_fraction"] > 0.05 and s["S2"] > 5.0
    assert s["bounce_fraction"] > 0.0
