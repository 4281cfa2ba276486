"""The light bit with and without the set-valued axial contact, as dt halves (docs/
validation.md, "Light bit").

    python tests/kernels/light_bit_convergence.py [set_valued|paper|heavy|lighter ...]
    # all four groups (the default): about 40 min on one core

Not a test module. The 14 kg bit node of ``light_bit_chatter.py`` (the reference code's main
case), 20 s from the steady start with the 0.5 rad/s seed, summaries over 10-20 s: ROP,
stick fraction, Sa, bounce fraction, the bit speed's range, and the reversals of the bit's
axial speed per second (the summary ``bit_axial_reversal_rate``). ROP is the penetration over
the window's time; the mean of the step-point velocities (the summary ``rop``) is shown beside
it: under chatter the two differ (the step-point samples do not represent the motion).
"""
import sys

from light_bit_chatter import reference_case

from cpd_sweep.model.metrics import SUMMARY_NAMES
from cpd_sweep.model.point import run_point
from cpd_sweep.model.solver import Output, Solver

RPM = 60 / 6.283185307179586


def row(contact, dt, fraction=0.02, t_end=20.0, **overrides):
    p = reference_case(fraction, axial_contact=contact, **overrides)
    r = run_point(p, Solver(dt=dt, t_end=t_end, t_transient=t_end / 2), Output(stride=0))
    s = dict(zip(SUMMARY_NAMES, r.summary))
    rop = s["penetration"] / (t_end / 2) * 3600
    law = contact + (" + karnopp" if p.static_friction == "karnopp" else "")
    print(f"| {p.bit_mass:.2f} | {law} | {dt:g} | {rop:.4f} | {s['rop_m_per_h']:.4f} "
          f"| {s['stick_fraction']:.4f} | {s['Sa']:.5f} | {s['bounce_fraction']:.4f} "
          f"| {s['bit_speed_min'] * RPM:.2f} - {s['bit_speed_max'] * RPM:.2f} "
          f"| {s['bit_axial_reversal_rate']:.0f} |", flush=True)


if __name__ == "__main__":
    print("| bit kg | axial_contact | dt s | ROP m/h | mean v_b m/h | stick fraction | Sa "
          "| bounce fraction | bit rpm | v_b reversals per s |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    which = sys.argv[1:] or ["set_valued", "paper", "heavy", "lighter"]
    for contact in which:
        if contact == "lighter":  # 1.4 kg alone, then 1.4 and 14 kg with the Karnopp hold
            row("set_valued", 1e-5, 0.002)
            for fraction in (0.002, 0.02):
                for dt in (1e-5, 5e-6):
                    row("set_valued", dt, fraction, static_friction="karnopp")
            continue
        if contact == "heavy":  # the bit node of one element (701 kg), both laws
            for law in ("paper", "set_valued"):
                for dt in (1e-5, 5e-6):
                    row(law, dt, fraction=1.0)
            continue
        for dt in (1e-5, 5e-6, 2.5e-6) + ((1.25e-6,) if contact == "set_valued" else ()):
            row(contact, dt)
