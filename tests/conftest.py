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


def pytest_collection_modifyitems(config, items):
    """With the kernels in pure Python (``NUMBA_DISABLE_JIT=1``, the coverage run of
    tests/coverage/kernel_coverage.py) the tests marked ``needs_jit`` would take minutes each:
    skip them there, and only there."""
    import numba

    if not numba.config.DISABLE_JIT:
        return
    skip = pytest.mark.skip(reason="needs_jit: too slow with NUMBA_DISABLE_JIT=1")
    for item in items:
        if "needs_jit" in item.keywords:
            item.add_marker(skip)
