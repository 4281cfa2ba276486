"""The schema's fields for the options of the field's reference models (issue 13), kept apart
from ``params.py`` so that the paper's own parameters stay in one list and these in another.

Every option is off by default, and off gives the paper's model bit for bit
(``docs/model.md``, "Options of the reference models"):

- absolute (mud) damping: viscous drag on each node's absolute velocity, per metre of string
  for each section (``pipe_*``, ``collar_*`` or a section's own ``axial_drag`` /
  ``torsional_drag``) and per node at the bit (``bit_*_drag``);
- ``contact_switch``: when the wear-flat force acts (the paper's ``H(N d) H(v_b)``, or the
  reference code's "whenever the bit moves down");
- ``static_friction``: a Karnopp stick law at the bit;
- ``axial_contact``: the wear-flat contact as a set-valued force (a bit at rest axially is
  held while the force on it stays inside the contact's range);
- ``bit_model``: the bit a node with mass and inertia (the paper), or massless (its balances
  algebraic, as at the boundary of the distributed models; ``model.massless``).

:func:`option_fields` is called by ``params.py`` with its ``Field`` class (this module imports
nothing from it, so there is no import cycle).
"""
from __future__ import annotations

# per-section drag keys: the pipe and collar shortcuts' fields, and the optional keys of a
# ``sections`` entry (which take the pipe field's unit and range)
SECTION_DRAG_KEYS = ("axial_drag", "torsional_drag")
SHORTCUT_DRAG_FIELDS = ("pipe_axial_drag", "pipe_torsional_drag", "collar_axial_drag",
                        "collar_torsional_drag")
LUMPED_DRAG_KEYS = ("node_axial_drag", "node_torsional_drag")
CONTACT_SWITCHES = ("paper", "moving_down")
STATIC_FRICTION_LAWS = ("none", "karnopp")
AXIAL_CONTACT_LAWS = ("paper", "set_valued")
BIT_MODELS = ("massive", "massless")

_DRAG_SOURCE = ("0: the paper has no absolute damping; viscous mud drag of the reference "
                "models (Aarsnes and van de Wouw 2019)")


def option_fields(F) -> tuple:
    """The option fields, made with the schema's ``Field`` class ``F``."""
    drag = []
    for part, what in (("pipe", "drill pipe"), ("collar", "drill collars")):
        drag.append(F(f"{part}_axial_drag", "N s m-2", 0.0,
                      f"axial viscous drag on the absolute velocity, per metre of {what} "
                      "(N s/m per m)", 0.0, 1e6, source=_DRAG_SOURCE))
        drag.append(F(f"{part}_torsional_drag", "N s rad-1", 0.0,
                      f"torsional viscous drag on the absolute rotary speed, per metre of {what} "
                      "(N m s/rad per m)", 0.0, 1e6, source=_DRAG_SOURCE))
    return tuple(drag) + (
        F("bit_axial_drag", "N s m-1", 0.0, "axial viscous drag on the bit node's absolute "
          "velocity", 0.0, 1e9, source=_DRAG_SOURCE),
        F("bit_torsional_drag", "N m s rad-1", 0.0, "torsional viscous drag on the bit node's "
          "absolute rotary speed", 0.0, 1e9, source=_DRAG_SOURCE),
        F("contact_switch", "", "paper", "when the wear-flat contact force acts: paper = "
          "H(N d) H(v_b) (Eq. 11), moving_down = H(v_b) whatever the depth of cut",
          choices=CONTACT_SWITCHES,
          source="moving_down: the reference code of Aarsnes and van de Wouw (2019)"),
        F("static_friction", "", "none", "stick law at the bit: none (the paper: sgn(0) = 0) "
          "or karnopp (held below static_friction_speed while the torque on it stays inside "
          "the breakaway range)", choices=STATIC_FRICTION_LAWS,
          source="karnopp: Karnopp (1985), as in the reference models"),
        F("static_friction_speed", "rad s-1", 0.05, "Karnopp band: bit rotary speeds below "
          "this may stick (must exceed the speed change of one step)", 0.0, 10.0, True),
        F("static_friction_ratio", "1", 1.0, "static over dynamic wear-flat friction torque "
          "(breakaway torque = cutting torque + ratio x friction torque)", 1.0, 100.0),
        F("axial_contact", "", "paper", "wear-flat contact of a bit at rest axially: paper = "
          "the switch H(v_b) with H(0) = 1, set_valued = held while the force on it stays "
          "inside [0, sigma a l] (caught within one step)", choices=AXIAL_CONTACT_LAWS,
          source="set_valued: the reference code of Aarsnes and van de Wouw (2019) clamps "
                 "W_f to the force balance at rest"),
        F("bit_model", "", "massive", "the bit: massive = a node of bit_mass and bit_inertia "
          "(the paper), massless = no mass or inertia, its balances solved as constraints "
          "(needs axial_contact = set_valued, static_friction = karnopp at ratio 1 and damping "
          "across the last element or at the bit)", choices=BIT_MODELS,
          source="massless: the bit boundary of the distributed models (Aarsnes and van de "
                 "Wouw 2019; Germay et al. 2009)"),
    )


def has_drag(p) -> bool:
    """True if any absolute drag coefficient of ``p`` is non-zero (the run record's flag)."""
    values = [getattr(p, name) for name in SHORTCUT_DRAG_FIELDS] if p.sections is None else [
        s.get(key, 0.0) for s in p.sections for key in SECTION_DRAG_KEYS]
    if p.lumped is not None:
        values = [v for key in LUMPED_DRAG_KEYS for v in p.lumped.get(key, ())]
    return any(v != 0.0 for v in values + [p.bit_axial_drag, p.bit_torsional_drag])
