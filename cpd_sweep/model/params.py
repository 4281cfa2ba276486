"""The parameter schema: every model parameter declared once, with unit, default and range.

The declaration feeds validation (:func:`validate`), the defaults of :class:`Params`, the TOML
keys and the ``units`` / ``long_name`` attributes of sweep coordinates. All values are SI.
Where a value is not in the paper, ``source`` says where it comes from (see
``docs/parameters.md`` for every default with its source and confidence, and
``cpd_sweep/presets/*.toml`` for the named parameter sets).
"""
from __future__ import annotations

import dataclasses
import difflib
import math
from dataclasses import dataclass, field
from typing import Any

from cpd_sweep.model.massless import check_given
from cpd_sweep.model.options import (LUMPED_DRAG_KEYS, SECTION_DRAG_KEYS, SHORTCUT_DRAG_FIELDS,
                                     option_fields)

RPM = 2.0 * math.pi / 60.0  # rad/s per rev/min


@dataclass(frozen=True)
class Field:
    """One declared parameter: name, UDUNITS unit, default, description, allowed range/choices."""

    name: str
    units: str
    default: Any
    long_name: str
    low: float | None = None  # allowed range [low, high]; open at an end if *_open
    high: float | None = None
    low_open: bool = False
    high_open: bool = False
    choices: tuple[str, ...] | None = None  # for named options
    integer: bool = False
    source: str = ""

    def range_text(self) -> str:
        if self.choices:
            return "one of " + ", ".join(repr(c) for c in self.choices)
        lo = "(" if self.low_open else "["
        hi = ")" if self.high_open else "]"
        a = "-inf" if self.low is None else f"{self.low:g}"
        b = "inf" if self.high is None else f"{self.high:g}"
        return f"{lo}{a}, {b}{hi} {self.units}".rstrip()


F = Field
SCHEMA: tuple[Field, ...] = (
    # --- operation and top drive (Eq. 1) ---
    F("feed_velocity", "m s-1", 0.00222, "top-drive feed velocity V0", 0.0, 1.0, True,
      source="paper Sec. 4.1.1 (0.00222 m/s = 8 m/h)"),
    F("rotary_speed", "rad s-1", 120 * RPM, "top-drive rotary speed Omega0", 0.0, 100.0, True,
      source="paper Sec. 3 and 4.1.1 (120 rpm)"),
    F("top_axial_stiffness", "N m-1", 1e7, "top-drive axial stiffness k0a", 0.0, 1e13, True,
      source="assumed, about 26x the whole-string axial stiffness"),
    F("top_axial_damping", "N s m-1", 1e4, "top-drive axial damping c0a", 0.0, 1e10,
      source="assumed"),
    F("top_torsional_stiffness", "N m rad-1", 1e4, "top-drive torsional stiffness k0t", 0.0, 1e12,
      True, source="assumed, about 19x the string torsional stiffness"),
    F("top_torsional_damping", "N m s rad-1", 1e3, "top-drive torsional damping c0t", 0.0, 1e10,
      source="assumed"),
    # --- material and fluid ---
    F("youngs_modulus", "Pa", 210e9, "Young's modulus of the string steel E", 1e9, 1e12,
      source="convention"),
    F("poisson_ratio", "1", 0.29, "Poisson ratio of the steel (G = E / 2(1 + nu))", 0.0, 0.5,
      False, True, source="convention"),
    F("steel_density", "kg m-3", 7850.0, "density of the string steel rho_s", 1000.0, 30000.0,
      source="convention"),
    F("mud_density", "kg m-3", 1200.0, "drilling-mud density rho_m (buoyancy f_B = 1 - rho_m/rho_s)",
      0.0, 3000.0, source="Ritto-school convention"),
    F("gravity", "m s-2", 9.81, "acceleration of gravity g", 0.0, 100.0),
    F("rayleigh_alpha", "s-1", 0.1, "Rayleigh damping coefficient alpha (c = alpha m + beta k)",
      0.0, 1e3, source="assumed (docs/parameters.md)"),
    F("rayleigh_beta", "s", 1e-4, "Rayleigh damping coefficient beta", 0.0, 1.0,
      source="assumed (docs/parameters.md)"),
    # --- string geometry (two standard sections, top to bottom: pipe then collars) ---
    F("pipe_length", "m", 1800.0, "total length of drill pipe L_p", 0.0, 2e4, True,
      source="inferred: 1800 m pipe + 200 m collars = 80 elements of 25 m"),
    F("pipe_outer_diameter", "m", 0.127, "drill-pipe outer diameter", 0.01, 1.0,
      source="5 in pipe (assumed)"),
    F("pipe_inner_diameter", "m", 0.1086, "drill-pipe inner diameter", 0.0, 1.0,
      source="5 in, 19.5 lb/ft pipe (assumed)"),
    F("collar_length", "m", 200.0, "total length of drill collars L_c", 0.0, 1e4,
      source="paper Sec. 4.2.5 (fixed 200 m collar section)"),
    F("collar_outer_diameter", "m", 0.1651, "drill-collar outer diameter", 0.01, 1.0,
      source="6.5 in collar (assumed; fits behind an 8.5 in bit)"),
    F("collar_inner_diameter", "m", 0.0714, "drill-collar inner diameter", 0.0, 1.0,
      source="2-13/16 in bore (assumed)"),
    F("element_length", "m", 25.0, "target lumped-element length", 0.01, 1e4, True,
      source="paper Sec. 3 (25 m)"),
    F("bit_mass", "kg", 3416.0, "bit-node mass m_b (the extra node)", 0.0, 1e5, True,
      source="assumed: one 25 m element of the 6.5 in collar, i.e. the bit node lumps the "
             "bit with the collar above it (a physical 100 kg bit gives Sa 21x the paper's "
             "0.079 g in soft-rock CPD and needs dt <= 5e-5 s; see docs/model.md)"),
    F("bit_inertia", "kg m2", 13.8, "bit-node rotational inertia j_b", 0.0, 1e4, True,
      source="assumed: one 25 m element of the 6.5 in collar (see bit_mass)"),
    # --- bit-rock law (Detournay-Defourny, Eq. 8-12) ---
    F("intrinsic_specific_energy", "Pa", 120e6, "rock intrinsic specific energy epsilon", 0.0,
      1e10, True, source="paper Sec. 4.1.2 (hard rock 120 MPa)"),
    F("contact_stress", "Pa", 120e6, "contact stress at the wear-flat/rock interface sigma", 0.0,
      1e10, source="paper Sec. 4.1.2 (= epsilon)"),
    F("bit_radius", "m", 0.108, "bit radius a", 0.01, 1.0, source="8.5 in bit (assumed)"),
    F("blade_count", "1", 5, "number of blades N", 1, 50, integer=True, source="assumed"),
    F("cutter_inclination", "1", 0.6, "cutter-face inclination constant zeta", 0.0, 10.0, True,
      source="Detournay-school standard"),
    F("wear_flat_length", "m", 1.2e-3, "wear-flat length l", 0.0, 0.1,
      source="usual single-flat value (assumed)"),
    F("friction_coefficient", "1", 0.6, "cutter/rock friction coefficient mu", 0.0, 10.0,
      source="Detournay-school standard"),
    F("bit_geometry_factor", "1", 1.0, "bit geometry parameter gamma", 0.0, 10.0,
      source="Detournay-school standard"),
    # --- CPD impact loads at the bit ---
    F("axial_impact_amplitude", "N", 0.0, "axial impact load amplitude Fa", 0.0, 1e8),
    F("torsional_impact_amplitude", "N m", 0.0, "torsional impact load amplitude Ft", 0.0, 1e7),
    F("impact_frequency", "Hz", 20.0, "impact frequency f", 0.0, 1e4, True,
      source="paper Sec. 4.1.1"),
    F("axial_impact_phase", "rad", 0.0, "phase of the axial impact waveform", -100.0, 100.0),
    F("torsional_impact_phase", "rad", 0.0, "phase of the torsional impact waveform", -100.0,
      100.0, source="assumed in phase with the axial impact"),
    F("impact_waveform", "", "sine", "impact waveform w",
      choices=("sine", "rectified_sine", "half_sine"), source="paper Fig. 6: sinusoidal"),
    F("impact_start_time", "s", 0.0, "time at which the CPD tool starts (the amplitudes begin "
      "to rise)", 0.0, 1e7,
      source="0: on from t = 0, as in the paper; later starts let stick-slip develop first"),
    F("impact_ramp_time", "s", 0.0, "duration of the C2 smoothstep ramp of the amplitudes from "
      "0 to 1 at the start (and from 1 to 0 at the stop)", 0.0, 1e6,
      source="0: switched on abruptly, as in the paper; a ramp of a few impact periods removes "
             "the net impulse of the switched-on sine (docs/model.md)"),
    F("impact_stop_time", "s", math.inf, "time at which the CPD tool stops (the amplitudes "
      "begin to fall)", 0.0, None,
      source="inf (the default): never stops; must be >= impact_start_time + "
             "impact_ramp_time"),
    # --- model options ---
    F("bit_rock_law", "", "detournay", "bit-rock interaction law", choices=("detournay", "none")),
    F("axial_motion", "", "simulated", "axial channel: simulated, or imposed at V0",
      choices=("simulated", "imposed")),
    F("torsional_motion", "", "simulated", "torsional channel: simulated, or imposed at Omega0",
      choices=("simulated", "imposed")),
    F("initial_state", "", "steady", "initial state: built (steady, rest, rolling) or the saved "
      "final state of an earlier run (file; the file is named by [initial] from_file)",
      choices=("steady", "rest", "rolling", "file")),
    F("delay_rule", "", "previous_blade", "surface the depth of cut is measured from: the "
      "previous blade's path (the paper's Eq. 13-14) or the deepest of the last passes",
      choices=("previous_blade", "deepest_cut")),
    F("deepest_cut_passes", "1", 4, "blade paths searched by delay_rule = deepest_cut", 2, 50,
      integer=True),
    F("initial_bit_axial_velocity_perturbation", "m s-1", 0.0,
      "perturbation added to the initial bit axial velocity", -10.0, 10.0),
    F("initial_bit_rotary_speed_perturbation", "rad s-1", 0.0,
      "perturbation added to the initial bit rotary speed", -100.0, 100.0),
    F("stick_threshold", "rad s-1", 0.1, "bit rotary speed below which the bit counts as stuck",
      0.0, 100.0),
) + option_fields(F)  # the reference models' options (model/options.py)
FIELDS: dict[str, Field] = {f.name: f for f in SCHEMA}

# The lumped chain may be given directly instead of from geometry (1- or 2-DOF literature models).
LUMPED_KEYS = ("node_mass", "node_inertia", "element_axial_stiffness",
               "element_torsional_stiffness", "element_axial_damping",
               "element_torsional_damping") + LUMPED_DRAG_KEYS
SECTION_KEYS = ("length", "outer_diameter", "inner_diameter")  # required; the drag optional
GEOMETRY_SHORTCUTS = ("pipe_length", "pipe_outer_diameter", "pipe_inner_diameter",
                      "collar_length", "collar_outer_diameter", "collar_inner_diameter"
                      ) + SHORTCUT_DRAG_FIELDS


def _params_fields():
    out = [(f.name, type(f.default), field(default=f.default, metadata={"field": f}))
           for f in SCHEMA]
    out.append(("sections", Any, field(default=None)))  # tuple of dicts, top to bottom
    out.append(("lumped", Any, field(default=None)))  # dict of LUMPED_KEYS -> tuple of floats
    return out


Params = dataclasses.make_dataclass(
    "Params", _params_fields(), frozen=True,
    namespace={"__doc__": "A full parameter set of one run (SI units); see params.SCHEMA.",
               "replace": lambda self, **kw: dataclasses.replace(self, **kw)})


def suggest(name: str, candidates) -> str:
    close = difflib.get_close_matches(name, list(candidates), n=1)
    return f" (did you mean {close[0]!r}?)" if close else ""


def check_table(table, prefix: str, example: str = "key = value") -> None:
    """Raise ValueError naming ``prefix`` (``"params."`` -> ``params``) unless ``table`` is a
    table (a dict), e.g. for a TOML ``params = 5`` where ``[params]`` was meant."""
    if not isinstance(table, dict):
        name = prefix.rstrip(".") or "file"
        section = f" (a [{name}] section)" if name.isidentifier() else ""
        raise ValueError(f"{name} = {table!r}: must be a table of {example}{section}")


def check_keys(table, allowed, prefix: str) -> None:
    """Raise ValueError naming ``prefix + key`` for a key of ``table`` not in ``allowed`` (with
    the closest allowed name), or when ``table`` is not a table at all."""
    check_table(table, prefix)
    for key in table:
        if key not in allowed:
            raise ValueError(f"{prefix}{key}: unknown key{suggest(key, allowed)}; "
                             f"allowed: {', '.join(allowed)}")


def check_value(key_path: str, f: Field, value):
    """Return ``value`` converted to the field's type, or raise ValueError naming the key."""
    if f.choices is not None:
        if value not in f.choices:
            raise ValueError(f"{key_path} = {value!r}: must be {f.range_text()}")
        return value
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"{key_path} = {value!r}: must be a number, {f.range_text()}")
    if f.integer:
        if float(value) != int(value):
            raise ValueError(f"{key_path} = {value!r}: must be a whole number, {f.range_text()}")
        value = int(value)
    else:
        value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{key_path} = {value!r}: must be finite, {f.range_text()}")
    bad_low = f.low is not None and (value <= f.low if f.low_open else value < f.low)
    bad_high = f.high is not None and (value >= f.high if f.high_open else value > f.high)
    if bad_low or bad_high:
        hint = ""
        if f.units == "m" and value > 1 and f.high is not None and f.high <= 1.0:
            hint = " (lengths are in metres: was it given in mm or inches?)"
        raise ValueError(f"{key_path} = {value!r}: out of range, allowed {f.range_text()}{hint}")
    return value


def _check_sections(sections, prefix):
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
        length = check_value(f"{where}.length", FIELDS["pipe_length"], s["length"])
        od = check_value(f"{where}.outer_diameter", FIELDS["pipe_outer_diameter"],
                         s["outer_diameter"])
        idia = check_value(f"{where}.inner_diameter", FIELDS["pipe_inner_diameter"],
                           s["inner_diameter"])
        if idia >= od:
            raise ValueError(f"{where}.inner_diameter = {idia!r}: must be smaller than "
                             f"outer_diameter = {od!r} m")
        out.append({"length": length, "outer_diameter": od, "inner_diameter": idia})
        for key in SECTION_DRAG_KEYS:
            if key in s:
                out[-1][key] = check_value(f"{where}.{key}", FIELDS[f"pipe_{key}"], s[key])
    return tuple(out)


def _check_lumped(lumped, prefix):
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


def make_params(values: dict | None = None, *, prefix: str = "params.") -> Params:
    """Build a validated :class:`Params` from a dict of overrides (TOML ``[params]`` table).

    Accepts ``rotary_speed_rpm`` as an alias of ``rotary_speed``. Raises ``ValueError`` naming
    the key path, the value and the allowed range for anything unknown or out of range.
    """
    check_table({} if values is None else values, prefix, "parameter = value")
    values = dict(values or {})
    if "rotary_speed_rpm" in values:
        if "rotary_speed" in values:
            raise ValueError(f"{prefix}rotary_speed_rpm: give rotary_speed or rotary_speed_rpm, "
                             "not both")
        rpm = check_value(f"{prefix}rotary_speed_rpm",
                          dataclasses.replace(FIELDS["rotary_speed"], units="rpm",
                                              high=100.0 / RPM), values.pop("rotary_speed_rpm"))
        values["rotary_speed"] = rpm * RPM
    kwargs = {}
    for key, val in values.items():
        if key == "sections":
            given = [k for k in GEOMETRY_SHORTCUTS if k in values]
            if given:
                raise ValueError(f"{prefix}sections: cannot be combined with {', '.join(given)}")
            kwargs["sections"] = _check_sections(val, prefix)
        elif key == "lumped":
            kwargs["lumped"] = _check_lumped(val, prefix)
        elif key in FIELDS:
            kwargs[key] = check_value(prefix + key, FIELDS[key], val)
        else:
            allowed = list(FIELDS) + ["rotary_speed_rpm", "sections", "lumped"]
            raise ValueError(f"{prefix}{key}: unknown parameter{suggest(key, allowed)}")
    check_given(values, prefix)
    p = Params(**kwargs)
    validate(p, prefix)
    return p


# Every parameter :func:`validate` reads: a sweep checks each combination of the axes that set
# one of these (grid.validate_points); every other value is checked on its own.
CROSS_FIELD = ("pipe_outer_diameter", "pipe_inner_diameter", "collar_outer_diameter",
               "collar_inner_diameter", "pipe_length", "collar_length", "element_length",
               "sections", "lumped", "impact_start_time", "impact_ramp_time", "impact_stop_time")


def validate(p: Params, prefix: str = "params.") -> None:
    """Cross-field checks (each raises ValueError naming the key); reads only CROSS_FIELD."""
    if p.impact_stop_time < p.impact_start_time + p.impact_ramp_time:
        raise ValueError(f"{prefix}impact_stop_time = {p.impact_stop_time!r}: must be >= "
                         f"impact_start_time + impact_ramp_time = "
                         f"{p.impact_start_time + p.impact_ramp_time!r} s (the ramp up ends "
                         "before the ramp down begins)")
    if p.lumped is not None:
        return
    if p.sections is None:
        for part in ("pipe", "collar"):
            od = getattr(p, f"{part}_outer_diameter")
            idia = getattr(p, f"{part}_inner_diameter")
            if idia >= od:
                raise ValueError(f"{prefix}{part}_inner_diameter = {idia!r}: must be smaller than "
                                 f"{part}_outer_diameter = {od!r} m")
        lengths = {"pipe_length": p.pipe_length, "collar_length": p.collar_length}
    else:
        lengths = {f"sections[{i}].length": s["length"] for i, s in enumerate(p.sections)}
    longest = max(lengths, key=lengths.get)
    if p.element_length > lengths[longest]:  # every section would be a single element
        raise ValueError(f"{prefix}element_length = {p.element_length!r} m: longer than the "
                         f"longest section ({longest} = {lengths[longest]!r} m), which would "
                         f"be a single element; allowed (0, {lengths[longest]:g}] m")
