"""The integration loop's private numba option ``_nrt=False``: a speed switch only, with a
fallback when numba rejects it."""
import numba
import numpy as np
import pytest

from cpd_sweep import kernels
from cpd_sweep.config import merged_params
from cpd_sweep.model.point import run_point
from cpd_sweep.model.solver import Output, Solver
from cpd_sweep.numerics import jit

pytestmark = pytest.mark.needs_jit  # the numba builds themselves: nothing to test in pure Python


def test_a_rejected_option_falls_back_to_plain_njit_with_a_warning():
    with pytest.warns(RuntimeWarning, match="rejects"):
        decorate = jit.runtime_free_jit({"_no_such_numba_option": False})
    assert decorate is jit.njit


def test_the_installed_numba_accepts_it():
    assert kernels.integrate.targetoptions.get("_nrt") is False


def test_both_builds_give_bit_identical_traces(monkeypatch):
    """The loop built with and without numba's runtime (fresh compiles, no disk cache) on 0.3 s
    of CPD in stick-slip (impacts, the switches of the bit law firing)."""
    flags = dict(jit.JIT_FLAGS, cache=False)
    p = merged_params("paper", {"initial_state": "rest", "axial_impact_amplitude": 20e3,
                                "torsional_impact_amplitude": 1e3})
    results = []
    for options in ({"_nrt": False}, {}):
        monkeypatch.setattr(kernels, "integrate",
                            numba.njit(**flags, **options)(kernels.integrate.py_func))
        results.append(run_point(p, Solver(dt=2e-4, t_end=0.3), Output(stride=1)))
    fast, plain = results
    assert fast.status == plain.status and fast.status.name == "ok"
    assert np.array_equal(fast.traces, plain.traces)
    assert np.array_equal(fast.summary, plain.summary, equal_nan=True)
