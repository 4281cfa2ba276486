import math

import numpy as np
import pytest

from cpd_sweep.model.params import make_params

G0 = 9.81


@pytest.fixture
def soft():
    """Soft-rock parameters (the preset's values), no impacts."""
    return make_params({"intrinsic_specific_energy": 50e6, "contact_stress": 50e6})


def pipe_section_integrals(p):
    """(mass [kg], polar inertia [kg m2]) of the pipe + collar sections, from closed forms."""
    mass = inertia = 0.0
    for length, od, idia in ((p.pipe_length, p.pipe_outer_diameter, p.pipe_inner_diameter),
                             (p.collar_length, p.collar_outer_diameter, p.collar_inner_diameter)):
        mass += p.steel_density * math.pi / 4 * (od ** 2 - idia ** 2) * length
        inertia += p.steel_density * math.pi / 32 * (od ** 4 - idia ** 4) * length
    return mass, inertia


def steady_law(p):
    """Independent hand calculation of the steady depth of cut, WOB and TOB (Eq. 10)."""
    d = p.feed_velocity * 2 * math.pi / (p.blade_count * p.rotary_speed)
    a, n = p.bit_radius, p.blade_count
    wob = p.intrinsic_specific_energy * a * p.cutter_inclination * n * d \
        + p.contact_stress * a * p.wear_flat_length
    tob = 0.5 * p.intrinsic_specific_energy * a ** 2 * n * d \
        + 0.5 * p.friction_coefficient * p.bit_geometry_factor * a ** 2 * p.contact_stress \
        * p.wear_flat_length
    return d, wob, tob


def trace(result, name):
    from cpd_sweep.physics.layout import TRACE_NAMES
    return result.traces[TRACE_NAMES.index(name)]


def tridiagonal(top, element_values):
    """(n, n) matrix of a spring (or damper) chain: element i joins nodes i and i + 1, ``top``
    ties node 0 to the (moving) ground."""
    n = len(element_values) + 1
    mat = np.zeros((n, n))
    for i, val in enumerate(element_values):
        mat[i:i + 2, i:i + 2] += val * np.array([[1.0, -1.0], [-1.0, 1.0]])
    mat[0, 0] += top
    return mat


# The long tests (10 s or more each in a --durations run of the whole suite on 2 shared
# cores, load average 19): marked ``slow`` here, by node id (a test, or every test of a
# module), so that `pytest -m "not slow"` is a fast subset. README, "Tests", gives both times.
SLOW = (
    # the golden small studies (one module fixture runs five of them) and the trend checks
    "tests/study/test_paper_trends.py",
    # fresh numba builds of the kernel
    "tests/kernels/test_kernel_cache.py::test_an_edited_physics_file_is_compiled_afresh",
    "tests/kernels/test_jit.py::test_both_builds_give_bit_identical_traces",
    # long physics runs
    "tests/kernels/test_convergence.py::test_stick_slip_summaries_converge_as_dt_halves",
    "tests/model/test_damping.py::test_kernel_chain_is_eq3_built_from_the_geometry",
    "tests/benchmarks_smoke/test_bench_peers.py::test_batched_prototype_reproduces_per_point_"
    "layout",
    # whole commands in subprocesses and on dask clusters, kills and resumes
    "tests/study/test_calibrate.py::test_command_line",
    "tests/study/test_notebooks.py",  # every notebook in a Jupyter kernel
    "tests/study/test_plots.py::test_cli_plot",
    "tests/test_bad_input.py::test_no_traceback_reaches_the_terminal",
    "tests/test_io_cli.py::test_cli_end_to_end",
    "tests/sweep/test_continuation.py::test_a_killed_continuation_sweep_resumes_to_the_"
    "uninterrupted_result",
    "tests/sweep/test_continuation.py::test_every_scheduler_worker_count_and_chunk_size_gives_"
    "identical_results",
    "tests/sweep/test_sweep_resume.py::test_killed_sweep_resumes_to_the_same_file_without_"
    "recomputing",
    "tests/sweep/test_sweep_run.py::test_every_scheduler_and_chunk_size_gives_identical_numbers",
    "tests/sweep/test_sweep_run.py::test_cli_end_to_end",
    "tests/sweep/test_stability_sweep.py::test_distributed_scheduler_gives_the_same_file",
    "tests/sweep/test_sweep_faults.py::test_kill_at_a_random_moment_then_recover",
    "tests/sweep/test_sweep_faults.py::test_a_second_run_on_a_live_output_is_refused_and_"
    "touches_nothing",
    "tests/sweep/test_grid_scale.py::test_a_dry_run_of_ten_million_points",
)


def _is_slow(nodeid: str) -> bool:
    return any(nodeid == s or nodeid.startswith(s + "[") or nodeid.startswith(s + "::")
               for s in SLOW)


@pytest.hookimpl(tryfirst=True)  # before -m selects: the marks must be there
def pytest_collection_modifyitems(config, items):
    """Mark the SLOW tests ``slow``; leave the ``stress`` tests out unless the ``-m``
    expression names them (so that `pytest -m "not slow"` does not bring them in); with the
    kernels in pure Python (``NUMBA_DISABLE_JIT=1``, the coverage run of
    tests/coverage/kernel_coverage.py) skip the tests marked ``needs_jit``, which would take
    minutes each there, and only there."""
    import numba

    for item in items:
        if _is_slow(item.nodeid):
            item.add_marker(pytest.mark.slow)
    if "stress" not in (config.getoption("markexpr") or ""):
        stress = [item for item in items if "stress" in item.keywords]
        if stress:
            config.hook.pytest_deselected(items=stress)
            items[:] = [item for item in items if "stress" not in item.keywords]
    if not numba.config.DISABLE_JIT:
        return
    skip = pytest.mark.skip(reason="needs_jit: too slow with NUMBA_DISABLE_JIT=1")
    for item in items:
        if "needs_jit" in item.keywords:
            item.add_marker(skip)
