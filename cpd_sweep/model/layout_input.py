"""The drill string given other than by the pipe and collar shortcuts: as ``sections`` (a
list of lengths and diameters, top to bottom) or as a ``lumped`` chain (node masses and
inertias, element stiffnesses and dampings directly: the 1- or 2-DOF literature models). Their
keys and checks; the schema is :mod:`cpd_sweep.model.params`.
"""
from __future__ import annotations

import math

from cpd_sweep.model.checks import check_keys, check_value
from cpd_sweep.model.options import LUMPED_DRAG_KEYS, SECTION_DRAG_KEYS, SHORTCUT_DRAG_FIELDS

# The lumped chain may be given directly instead of from geometry (1- or 2-DOF literature models).
LUMPED_KEYS = ("node_mass", "node_inertia", "element_axial_stiffness",
               "element_torsional_stiffness", "element_axial_damping",
               "element_torsional_damping") + LUMPED_DRAG_KEYS
SECTION_KEYS = ("length", "outer_diameter", "inner_diameter")  # required; the drag optional
GEOMETRY_SHORTCUTS = ("pipe_length", "pipe_outer_diameter", "pipe_inner_diameter",
                      "collar_length", "collar_outer_diameter", "collar_inner_diameter"
                      ) + SHORTCUT_DRAG_FIELDS



def check_sections(sections, prefix: str, fields: dict) -> tuple:
    """``params.sections`` checked (``fields``: the schema's ``FIELDS``, whose pipe ranges
    a section's length [m], diameters [m] and drag take): a tuple of dicts, top to bottom;
    ValueError naming ``<prefix>sections[i].<key>``."""
    out = []
    if not isinstance(sections, (list, tuple)) or not sections:
        raise ValueError(f"{prefix}sections: must be a list of at least one section "
                         "{length, outer_diameter, inner_diameter}, top to bottom")
    for i, s in enumerate(sections):
        where = f"{prefix}sections[{i}]"
        check_keys(s, SECTION_KEYS + SECTION_DRAG_KEYS, f"{where}.")
        for key in SECTION_KEYS:
            if key not in s:
                raise ValueError(f"{where}.{key}: missing")
        length = check_value(f"{where}.length", fields["pipe_length"], s["length"])
        od = check_value(f"{where}.outer_diameter", fields["pipe_outer_diameter"],
                         s["outer_diameter"])
        idia = check_value(f"{where}.inner_diameter", fields["pipe_inner_diameter"],
                           s["inner_diameter"])
        if idia >= od:
            raise ValueError(f"{where}.inner_diameter = {idia!r}: must be smaller than "
                             f"outer_diameter = {od!r} m")
        out.append({"length": length, "outer_diameter": od, "inner_diameter": idia})
        for key in SECTION_DRAG_KEYS:
            if key in s:
                out[-1][key] = check_value(f"{where}.{key}", fields[f"pipe_{key}"], s[key])
    return tuple(out)


def check_lumped(lumped, prefix: str) -> dict:
    """``params.lumped`` checked: :data:`LUMPED_KEYS` -> tuple of floats (one per node, or
    per element, in SI units); ValueError naming ``<prefix>lumped.<key>``."""
    where = f"{prefix}lumped"
    check_keys(lumped, LUMPED_KEYS, f"{where}.")
    for key in LUMPED_KEYS[:4]:
        if key not in lumped:
            raise ValueError(f"{where}.{key}: missing (give all of {', '.join(LUMPED_KEYS[:4])})")
    out = {}
    if not isinstance(lumped["node_mass"], (list, tuple)) or not lumped["node_mass"]:
        raise ValueError(f"{where}.node_mass: must be a list of at least one number (one per "
                         "node, the bit last)")
    n_nodes = len(lumped["node_mass"])
    for key, val in lumped.items():
        if not isinstance(val, (list, tuple)) or not all(
                isinstance(v, (int, float)) and not isinstance(v, bool) for v in val):
            raise ValueError(f"{where}.{key}: must be a list of numbers")
        vals = tuple(float(v) for v in val)
        want = n_nodes if key.startswith("node_") else n_nodes - 1
        if len(vals) != want:
            raise ValueError(f"{where}.{key}: has {len(vals)} values, needs {want} "
                             f"({'one per node' if key.startswith('node_') else 'one per element'}"
                             f", {n_nodes} nodes including the bit)")
        positive = key in ("node_mass", "node_inertia") or "stiffness" in key
        if any((v <= 0) if positive else (v < 0) for v in vals) or not all(map(math.isfinite, vals)):
            raise ValueError(f"{where}.{key}: every value must be finite and "
                             f"{'> 0' if positive else '>= 0'}")
        out[key] = vals
    return out
