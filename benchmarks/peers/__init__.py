"""Peer implementations of the same drill-string equations, for the benchmark comparison.

Each is a plain, honest implementation of what a user would otherwise write: a vectorised
numpy right-hand side (``equations``), an angle-searched history of the bit (``history``), and
three integrators around them: fixed-step RK4 in numpy (``rk4_numpy``), scipy's ``solve_ivp``
(``scipy_ivp``) and JiTCDDE (``jitcdde_peer``).
"""
