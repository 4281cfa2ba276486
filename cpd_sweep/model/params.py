"""The parameter schema: every model parameter declared once, with unit, default and range.

The declaration feeds validation (:func:`validate`), the defaults of :class:`Params`, the TOML
keys and the ``units`` / ``long_name`` attributes of sweep coordinates. All values are SI.
Where a value is not in the paper, ``source`` says where it comes from (see
``docs/parameters.md`` for every default with its source and confidence, and
``cpd_sweep/presets/*.toml`` for the named parameter sets).
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

# the key-path checks (model.checks) and the string given as sections or lumped
# (model.layout_input); the checks are imported from here too, so that one import of
# params serves a caller (config, sweep, study)
from cpd_sweep.model.checks import check_keys, check_table, check_value, suggest  # noqa: F401
from cpd_sweep.model.layout_input import GEOMETRY_SHORTCUTS, check_lumped, check_sections
from cpd_sweep.model.massless import check_given
from cpd_sweep.model.options import option_fields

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
            kwargs["sections"] = check_sections(val, prefix, FIELDS)
        elif key == "lumped":
            kwargs["lumped"] = check_lumped(val, prefix)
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
