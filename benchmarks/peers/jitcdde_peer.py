"""JiTCDDE on the same equations: symbolic right-hand side compiled to C, Bogacki-Shampine
RK3(2) with adaptive steps and cubic Hermite history (Thompson-Shampine).

The state-dependent delay enters through an auxiliary state ``tau``: differentiating
``theta_b(t) - theta_b(t - tau) = 2 pi / N`` gives

    dtau/dt = 1 - omega_b(t) / omega_b(t - tau),

and the depth of cut is ``d = u_b(t) - u_b(t - tau)``, read by JiTCDDE from its own history
(``y(i, t - tau)`` with ``max_delay`` given). This needs ``omega_b(t - tau) != 0``: it holds in
both benchmark cases (the bit never sticks), not in stick-slip. The law's ramp, Heaviside and
sign switches are exact ``Piecewise`` expressions (no smoothing). The rock and impact
parameters are control parameters, so one compiled module serves both cases of a chain.
"""
from __future__ import annotations

import time

import numpy as np


def available() -> tuple[bool, str]:
    """``(True, version)`` if jitcdde imports, else ``(False, reason)``."""
    try:
        import jitcdde  # noqa: F401  (the import is the check)
        from importlib.metadata import version
        return True, version("jitcdde")
    except Exception as exc:  # noqa: BLE001 (any failure means: skip and report)
        return False, f"{type(exc).__name__}: {exc}"


def _step(x):
    import symengine as se
    return se.Piecewise((1, x >= 0), (0, True))


def _sign(x):
    import symengine as se
    return se.Piecewise((1, x > 0), (-1, x < 0), (0, True))


def build(prob, max_delay_factor: float = 2.0):
    """Symbolic model and compiled JiTCDDE integrator for ``prob``'s chain (4 n + 1 states).

    Returns ``(dde, compile_seconds)``; compile includes code generation and gcc.
    """
    import symengine as se
    from jitcdde import jitcdde, t, y

    n, r, tab = prob.n, prob.rec, prob.tab
    b = n - 1
    eps, sigma, fa_amp, ft_amp = se.symbols("eps sigma Fa Ft")
    u = [y(i) for i in range(n)]
    v = [y(n + i) for i in range(n)]
    th = [y(2 * n + i) for i in range(n)]
    om = [y(3 * n + i) for i in range(n)]
    tau = y(4 * n)
    a = r["a"]
    nd = r["N"] * (u[b] - y(b, t - tau))
    cut = se.Piecewise((nd, nd >= 0), (0, True)) * _step(om[b])
    contact = _step(nd) * _step(v[b])
    wob = eps * a * r["zeta"] * cut + sigma * a * r["wear"] * contact
    tob = 0.5 * eps * a * a * cut \
        + 0.5 * r["mu"] * r["gamma"] * a * a * sigma * r["wear"] * contact * _sign(om[b])
    if r["waveform"] != 0:
        raise NotImplementedError("the JiTCDDE peer implements the sine waveform only")
    fa = fa_amp * se.sin(r["omega_impact"] * t + r["phase_a"])
    ft = ft_amp * se.sin(r["omega_impact"] * t + r["phase_t"])
    hook = r["k0a"] * (u[0] - r["V0"] * t) + r["c0a"] * (v[0] - r["V0"])
    torque = r["k0t"] * (r["Omega0"] * t - th[0]) + r["c0t"] * (r["Omega0"] - om[0])

    def chain(x, xd, k, c, inv_m, load, top, bit):
        tension = [k[i] * (x[i + 1] - x[i]) + c[i] * (xd[i + 1] - xd[i]) for i in range(n - 1)]
        acc = []
        for i in range(n):
            force = load[i] + (tension[i] if i < n - 1 else 0) - (tension[i - 1] if i else 0)
            force += (top if i == 0 else 0) + (bit if i == b else 0)
            acc.append(inv_m[i] * force)
        return acc

    f = list(v)
    f += chain(u, v, tab[2], tab[4], tab[0], tab[6], -hook, fa - wob)
    f += list(om)
    f += chain(th, om, tab[3], tab[5], tab[1], np.zeros(n), torque, ft - tob)
    f.append(1 - om[b] / y(3 * n + b, t - tau))
    start = time.perf_counter()
    dde = jitcdde(f, n=4 * n + 1, max_delay=max_delay_factor * prob.tau0,
                  control_pars=[eps, sigma, fa_amp, ft_amp], verbose=False)
    dde.compile_C(simplify=False, do_cse=False, verbose=False)
    return dde, time.perf_counter() - start


def run(dde, prob, sample_times, rtol: float, atol: float | None = None,
        min_step: float = 1e-10) -> dict:
    """Integrate ``prob`` (its rock and impact values) through ``sample_times`` (first 0).

    The past is steady drilling (``initial_state`` "steady"): every state linear in time, so
    two anchors with exact slopes carry it, and ``tau = 2 pi / (N Omega0)``. Returns the samples
    ``(t, v_b, omega_b)``, the final state and the wall time of the integration.
    """
    n, r, p = prob.n, prob.rec, prob.params
    if (p.initial_state != "steady" or p.initial_bit_axial_velocity_perturbation
            or p.initial_bit_rotary_speed_perturbation):
        raise NotImplementedError("the JiTCDDE peer starts from unperturbed steady drilling")
    atol = 1e-3 * rtol if atol is None else atol
    rate = np.concatenate([np.full(n, r["V0"]), np.zeros(n), np.full(n, r["Omega0"]),
                           np.zeros(n), [0.0]])
    y0 = np.concatenate([prob.y0, [prob.tau0]])
    dde.purge_past()
    t_past = -dde.max_delay
    dde.add_past_point(t_past, y0 + rate * t_past, rate)
    dde.add_past_point(0.0, y0, rate)
    dde.set_parameters(r["eps"], r["sigma"], r["Fa"], r["Ft"])
    dde.set_integration_parameters(atol=atol, rtol=rtol, first_step=1e-4, min_step=min_step,
                                   max_step=prob.tau0 / 4)
    dde.initial_discontinuities_handled = True  # the steady past satisfies the DDE at t = 0
    samples = []
    start = time.perf_counter()
    for ts in sample_times:
        state = dde.integrate(ts) if ts > 0 else y0
        samples.append((ts, state[2 * n - 1], state[4 * n - 1]))
    seconds = time.perf_counter() - start
    return {"samples": np.array(samples).T, "y": state, "seconds": seconds,
            "tau_end": float(state[4 * n])}
