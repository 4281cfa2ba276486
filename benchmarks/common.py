"""Shared pieces of the benchmark suite: the two cases, the prepared model inputs that every
method starts from, and the machine description.

Every method (our kernel and each peer) starts from the same chain table, initial state and
initial delay history, built by the package's own set-up code (``cpd_sweep.model.point``); the
peers implement only the right-hand side and the integration.
"""
from __future__ import annotations

import json
import math
import os
import platform
import statistics
import subprocess
import sys
import time
from dataclasses import dataclass

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
if HERE not in sys.path:
    sys.path.insert(0, HERE)

from bench_kernel import CASE, ELEMENT_LENGTHS  # noqa: E402  (one definition of the full case)

# Smooth case for the accuracy study: the CASE's string and bit on soft rock with small
# impacts, so that no switch of the bit-rock law fires within 1 s (checked by smooth_margins):
# depth of cut, bit axial velocity and bit rotary speed stay positive throughout.
SMOOTH_CASE = dict(CASE, intrinsic_specific_energy=50e6, contact_stress=50e6,
                   axial_impact_amplitude=300.0, torsional_impact_amplitude=30.0)


@dataclass(frozen=True)
class Problem:
    """Inputs shared by every method for one case and chain size (SI units).

    ``tab`` is the kernel's chain table (``physics.layout.ROW_*``), ``rec`` the run record as a
    dict of floats, ``y0`` the initial state ``(u, v, theta, omega)`` blocks, and ``hist0`` the
    linear initial delay history ``(theta_ref, u_ref, du_dphi, t_ref, dt_dphi)``.
    """

    params: object
    n: int
    tab: np.ndarray
    rec: dict
    y0: np.ndarray
    hist0: tuple

    @property
    def tau0(self) -> float:
        """Steady blade-passing delay 2 pi / (N Omega0) [s]."""
        return 2.0 * math.pi / (self.rec["N"] * self.rec["Omega0"])


def make_problem(case: dict, n_nodes: int, dt: float = 1e-4, t_end: float = 1.0) -> Problem:
    """Build the shared inputs for ``case`` at ``n_nodes`` (81, 161 or 321)."""
    from cpd_sweep.model.chain import build_chain
    from cpd_sweep.model.initial import initial_state
    from cpd_sweep.model.params import make_params
    from cpd_sweep.model.point import chain_table, run_record
    from cpd_sweep.model.solver import Output, Solver

    p = make_params(dict(case, element_length=ELEMENT_LENGTHS[n_nodes]))
    chain = build_chain(p)
    assert chain.n_nodes == n_nodes, chain.n_nodes
    rec = run_record(p, dt, Solver(dt=dt, t_end=t_end), Output(stride=0))[0]
    rec = {name: rec[name].item() for name in rec.dtype.names}
    y0, hist0 = initial_state(p, chain)
    return Problem(p, n_nodes, chain_table(p, chain), rec, y0, tuple(hist0))


def median(xs):
    """Median of a list of timings."""
    return statistics.median(xs)


def machine_info() -> dict:
    """CPU model, cores, cache sizes, library versions and the date."""
    info = {"date": time.strftime("%Y-%m-%d %H:%M %Z"), "python": platform.python_version(),
            "platform": platform.platform(), "cores": os.cpu_count()}
    try:
        out = subprocess.run(["lscpu"], capture_output=True, text=True, check=True).stdout
        for line in out.splitlines():
            key, _, val = line.partition(":")
            if key.strip() in ("Model name", "L1d cache", "L2 cache", "L3 cache",
                               "Core(s) per socket", "Thread(s) per core", "Hypervisor vendor"):
                info[key.strip()] = val.strip()
    except (OSError, subprocess.CalledProcessError):
        pass
    import numba
    import scipy
    info.update(numpy=np.__version__, numba=numba.__version__, scipy=scipy.__version__)
    try:
        import llvmlite.binding as llvm
        info["llvm_target_cpu"] = llvm.get_host_cpu_name()
    except Exception:  # noqa: BLE001 (informational only)
        pass
    try:
        from importlib.metadata import version
        info["jitcdde"] = version("jitcdde")
    except Exception:  # noqa: BLE001
        info["jitcdde"] = None
    try:
        info["gcc"] = subprocess.run(["gcc", "--version"], capture_output=True, text=True,
                                     check=True).stdout.splitlines()[0]
    except (OSError, subprocess.CalledProcessError):
        info["gcc"] = None
    try:
        info["load_average"] = os.getloadavg()
    except OSError:
        pass
    return info

