"""Lumped chain from geometry: totals and natural frequencies against the continuum."""
import math

import numpy as np
import pytest
from conftest import pipe_section_integrals
from scipy.linalg import eigh

from cpd_sweep.model.chain import build_chain, shear_modulus
from cpd_sweep.model.params import make_params


@pytest.mark.parametrize("pipe_length", [1800.0, 1790.0, 612.5])
def test_lumped_totals_equal_integrals(pipe_length):
    p = make_params({"pipe_length": pipe_length})
    chain = build_chain(p)
    mass, inertia = pipe_section_integrals(p)
    assert chain.mass[:-1].sum() == pytest.approx(mass, rel=1e-12)
    assert chain.inertia[:-1].sum() == pytest.approx(inertia, rel=1e-12)
    assert chain.mass[-1] == p.bit_mass and chain.inertia[-1] == p.bit_inertia
    assert chain.depth[-1] == pytest.approx(pipe_length + p.collar_length, rel=1e-12)
    # series springs: the string's overall compliance is the continuum's sum of L / EA
    area_p = math.pi / 4 * (p.pipe_outer_diameter ** 2 - p.pipe_inner_diameter ** 2)
    area_c = math.pi / 4 * (p.collar_outer_diameter ** 2 - p.collar_inner_diameter ** 2)
    compliance = (pipe_length / area_p + p.collar_length / area_c) / p.youngs_modulus
    assert np.sum(1 / chain.axial_stiffness) == pytest.approx(compliance, rel=1e-12)


def _clamped_frequencies(mass, stiffness, count):
    """First natural frequencies [Hz] of the chain with node 0 clamped (a spring to ground of
    the top element replaces the clamp: node 0's mass then carries no motion)."""
    n = mass.size - 1  # free nodes 1..n
    k = np.zeros((n, n))
    for i, kv in enumerate(stiffness):  # element i joins node i and i+1; node 0 is fixed
        if i > 0:
            k[i - 1, i - 1] += kv
            k[i - 1, i] -= kv
            k[i, i - 1] -= kv
        k[i, i] += kv
    w2 = eigh(k, np.diag(mass[1:]), eigvals_only=True)
    return np.sqrt(w2[:count]) / (2 * math.pi)


@pytest.mark.parametrize("channel", ["axial", "torsional"])
def test_natural_frequencies_approach_fixed_free_bar(channel):
    length, od, idia = 2000.0, 0.127, 0.1086
    errors = []
    for n_el in (25, 50, 100, 200):
        el = length / n_el
        base = {"pipe_length": length, "collar_length": 0.0, "element_length": el,
                "pipe_outer_diameter": od, "pipe_inner_diameter": idia}
        lump = build_chain(make_params(base))
        # uniform string: the bit is one more element lump, the top node is held by the clamp
        p = make_params(dict(base, bit_mass=lump.mass[0], bit_inertia=lump.inertia[0]))
        chain = build_chain(p)
        if channel == "axial":
            f = _clamped_frequencies(chain.mass, chain.axial_stiffness, 3)
            c = math.sqrt(p.youngs_modulus / p.steel_density)
        else:
            f = _clamped_frequencies(chain.inertia, chain.torsional_stiffness, 3)
            c = math.sqrt(shear_modulus(p) / p.steel_density)
        exact = np.array([(2 * k - 1) * c / (4 * length) for k in (1, 2, 3)])
        errors.append(np.abs(f / exact - 1))
    errors = np.array(errors)
    assert errors[2, 0] < 0.01  # 100 elements: first mode within 1 %
    assert np.all(np.diff(errors, axis=0) < 0)  # every mode improves with refinement
