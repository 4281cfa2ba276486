"""The lumped-mass drill string (paper Eq. 1-3): node masses, inertias, element springs and dampers.

Node ``i`` (0-based, top to bottom) carries the whole mass and rotational inertia of element
``i``; element spring ``i`` joins node ``i`` to node ``i + 1`` with the stiffness of element ``i``;
the last node is the bit, with its own mass and inertia (paper Sec. 2.2: ``n`` elements plus the
bit). Damping follows the paper's Eq. 3, ``c_i = alpha m_i + beta k_i``, applied to the relative
velocity across element ``i`` (so, unlike textbook Rayleigh damping ``C = alpha M + beta K``, the
rigid-body drilling motion is not damped). Optional absolute (mud) drag acts on each node's
absolute velocity: per metre of string for each section, lumped onto the node with the
element's length like the mass, plus the bit's own (``model.options``). The top node hangs
on the top-drive spring-damper, which is a run parameter, not part of this chain.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Chain:
    """Lumped chain of ``n`` nodes (the bit last). Arrays are float64, SI units.

    Attributes
    ----------
    mass, inertia : (n,) kg, kg m2
    axial_stiffness, torsional_stiffness : (n - 1,) N/m, N m/rad (element i joins nodes i, i+1)
    axial_damping, torsional_damping : (n - 1,) N s/m, N m s/rad
    depth : (n,) m, position of each node below the top (the bit at the total length); NaN
        for a string given as ``lumped`` masses and stiffnesses, which has no lengths
    axial_drag, torsional_drag : (n,) N s/m, N m s/rad, absolute (mud) drag of each node
        (zeros unless the option is given)
    """

    mass: np.ndarray
    inertia: np.ndarray
    axial_stiffness: np.ndarray
    torsional_stiffness: np.ndarray
    axial_damping: np.ndarray
    torsional_damping: np.ndarray
    depth: np.ndarray
    axial_drag: np.ndarray
    torsional_drag: np.ndarray

    @property
    def n_nodes(self) -> int:
        return self.mass.size


def string_sections(p) -> tuple[dict, ...]:
    """The string as sections top to bottom: ``p.sections`` or the pipe + collar shortcuts."""
    if p.sections is not None:
        return tuple(p.sections)
    out = [dict(length=p.pipe_length, outer_diameter=p.pipe_outer_diameter,
                inner_diameter=p.pipe_inner_diameter, axial_drag=p.pipe_axial_drag,
                torsional_drag=p.pipe_torsional_drag)]
    if p.collar_length > 0:
        out.append(dict(length=p.collar_length, outer_diameter=p.collar_outer_diameter,
                        inner_diameter=p.collar_inner_diameter, axial_drag=p.collar_axial_drag,
                        torsional_drag=p.collar_torsional_drag))
    return tuple(out)


def shear_modulus(p) -> float:
    """G = E / (2 (1 + nu)) [Pa]."""
    return p.youngs_modulus / (2.0 * (1.0 + p.poisson_ratio))


def build_chain(p) -> Chain:
    """Lumped chain from geometry (paper Eq. 3) or from ``p.lumped`` given directly.

    Each section of length L is cut into ``max(1, round(L / element_length))`` equal elements;
    node i's drag is its section's drag per metre times the element length.
    """
    if p.lumped is not None:
        return _chain_from_lumped(p)
    g_mod = shear_modulus(p)
    m, j, ka, kt, le, da, dt = [], [], [], [], [], [], []
    for s in string_sections(p):
        n_el = max(1, int(round(s["length"] / p.element_length)))
        length = s["length"] / n_el
        area = math.pi / 4.0 * (s["outer_diameter"] ** 2 - s["inner_diameter"] ** 2)
        polar = math.pi / 32.0 * (s["outer_diameter"] ** 4 - s["inner_diameter"] ** 4)
        m += [p.steel_density * area * length] * n_el
        j += [p.steel_density * polar * length] * n_el
        ka += [p.youngs_modulus * area / length] * n_el
        kt += [g_mod * polar / length] * n_el
        le += [length] * n_el
        da += [s.get("axial_drag", 0.0) * length] * n_el
        dt += [s.get("torsional_drag", 0.0) * length] * n_el
    massless = p.bit_model == "massless"  # the bit node without mass or inertia
    mass = np.array(m + [0.0 if massless else p.bit_mass])
    inertia = np.array(j + [0.0 if massless else p.bit_inertia])
    ka, kt = np.array(ka), np.array(kt)
    return Chain(mass, inertia, ka, kt,
                 axial_damping=p.rayleigh_alpha * mass[:-1] + p.rayleigh_beta * ka,
                 torsional_damping=p.rayleigh_alpha * inertia[:-1] + p.rayleigh_beta * kt,
                 depth=np.concatenate([[0.0], np.cumsum(le)]),
                 axial_drag=np.array(da + [p.bit_axial_drag]),
                 torsional_drag=np.array(dt + [p.bit_torsional_drag]))


def _chain_from_lumped(p) -> Chain:
    lp = p.lumped
    mass = np.array(lp["node_mass"], dtype=float)
    inertia = np.array(lp["node_inertia"], dtype=float)
    ka = np.array(lp["element_axial_stiffness"], dtype=float)
    kt = np.array(lp["element_torsional_stiffness"], dtype=float)
    ca = lp.get("element_axial_damping")
    ct = lp.get("element_torsional_damping")
    ca = p.rayleigh_alpha * mass[:-1] + p.rayleigh_beta * ka if ca is None else np.array(ca)
    ct = p.rayleigh_alpha * inertia[:-1] + p.rayleigh_beta * kt if ct is None else np.array(ct)
    # the bit's own drag adds to the last node's
    bit = np.zeros(mass.size)
    bit[-1] = 1.0
    da = np.array(lp.get("node_axial_drag", np.zeros(mass.size)), dtype=float)
    dt = np.array(lp.get("node_torsional_drag", np.zeros(mass.size)), dtype=float)
    return Chain(mass, inertia, ka, kt, ca, ct, depth=np.full(mass.size, np.nan),
                 axial_drag=da + p.bit_axial_drag * bit,
                 torsional_drag=dt + p.bit_torsional_drag * bit)


def buoyancy_factor(p) -> float:
    """f_B = 1 - rho_m / rho_s [-]."""
    return 1.0 - p.mud_density / p.steel_density
