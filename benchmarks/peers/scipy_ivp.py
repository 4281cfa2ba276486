"""``scipy.integrate.solve_ivp`` on the same equations, with the delay read from the solver's
own dense output of the bit states, searched by angle.

``solve_ivp`` has no step callback, so the method is passed as a subclass of the scipy solver
(``RK45`` by default) whose ``step`` hands each accepted step's ``dense_output()`` to the
history; everything else is stock ``solve_ivp``.
"""
from __future__ import annotations

import math
import time

import numpy as np
from scipy import integrate as si

from peers.equations import Equations
from peers.history import AngleHistory, DenseSegment


def _recording(base, hist, i_theta, i_u, counter):
    class Recording(base):
        def step(self):
            msg = super().step()
            if self.status != "failed" and self.t_old is not None:
                counter[0] += 1
                hist.add(float(self.y[i_theta]),
                         DenseSegment(self.dense_output(), i_theta, i_u))
            return msg
    Recording.__name__ = f"Recording{base.__name__}"
    return Recording


def integrate(prob, t_end: float, rtol: float, atol: float | None = None,
              method: str = "RK45", t_eval=None) -> dict:
    """Integrate to ``t_end``; ``atol`` defaults to ``1e-3 rtol`` (the bit axial velocity is
    of order 1e-3 m/s). Returns samples ``(t, v_b, omega_b)`` at ``t_eval``, the final state,
    steps, right-hand-side calls and the wall time."""
    eq = Equations(prob)
    n = prob.n
    i_theta, i_u = 3 * n - 1, n - 1
    hist = AngleHistory(prob.hist0, prob.y0[i_theta], span=2.0 * 2.0 * math.pi / prob.rec["N"])
    counter = [0]
    cls = _recording(getattr(si, method), hist, i_theta, i_u, counter)
    atol = 1e-3 * rtol if atol is None else atol
    start = time.perf_counter()
    sol = si.solve_ivp(lambda t, y: eq(t, y, hist), (0.0, t_end), prob.y0, method=cls,
                       rtol=rtol, atol=atol, t_eval=t_eval)
    seconds = time.perf_counter() - start
    if sol.status != 0:
        raise RuntimeError(f"solve_ivp failed: {sol.message}")
    samples = None
    if t_eval is not None:
        samples = np.vstack([sol.t, sol.y[2 * n - 1], sol.y[4 * n - 1]])
    return {"y": sol.y[:, -1], "samples": samples, "seconds": seconds, "steps": counter[0],
            "nfev": sol.nfev, "history_out_of_range": hist.out_of_range}
