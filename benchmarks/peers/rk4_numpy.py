"""Fixed-step classical RK4 in numpy: one vectorised right-hand side per stage, a Python loop
over the steps, the bit's past as cubic Hermite step segments searched by angle."""
from __future__ import annotations

import math
import time

import numpy as np

from peers.equations import Equations
from peers.history import AngleHistory, HermiteSegment


def integrate(prob, dt: float, n_steps: int, stride: int = 0) -> dict:
    """Integrate ``n_steps`` steps of ``dt`` from ``prob.y0``.

    Returns the final state, the samples ``(t, v_b, omega_b)`` every ``stride`` steps (from
    step 0; none if ``stride == 0``) and the wall time of the loop in seconds.
    """
    eq = Equations(prob)
    n = prob.n
    iu, iv, ith, iom = n - 1, 2 * n - 1, 3 * n - 1, 4 * n - 1
    y = prob.y0.copy()
    hist = AngleHistory(prob.hist0, y[ith], span=2.0 * 2.0 * math.pi / prob.rec["N"])
    k1, k2, k3, k4 = (np.empty(4 * n) for _ in range(4))
    samples = []
    start = time.perf_counter()
    for step in range(n_steps + 1):
        t = step * dt
        if stride and step % stride == 0:
            samples.append((t, y[iv], y[iom]))
        if step == n_steps:
            break
        eq(t, y, hist, k1)
        eq(t + 0.5 * dt, y + (0.5 * dt) * k1, hist, k2)
        eq(t + 0.5 * dt, y + (0.5 * dt) * k2, hist, k3)
        eq(t + dt, y + dt * k3, hist, k4)
        y_new = y + (dt / 6.0) * (k1 + 2.0 * (k2 + k3) + k4)
        if not np.isfinite(y_new[[iu, iv, ith, iom]]).all():
            raise FloatingPointError(f"non-finite state at t = {t + dt}")
        hist.add(y_new[ith], HermiteSegment(t, dt, y[ith], y[iom], y[iu], y[iv],
                                            y_new[ith], y_new[iom], y_new[iu], y_new[iv]))
        y = y_new
    seconds = time.perf_counter() - start
    return {"y": y, "samples": np.array(samples).T if samples else None, "seconds": seconds,
            "steps": n_steps, "history_out_of_range": hist.out_of_range}
