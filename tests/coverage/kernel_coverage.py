"""Line coverage of the numba kernels, run on demand and by ``.ci/run``.

Coverage tools cannot see inside compiled numba code, so this runs the kernel and model tests
with ``NUMBA_DISABLE_JIT=1`` (every ``@njit`` function is then the plain Python function it
decorates) and measures the lines of ``cpd_sweep/numerics``, ``cpd_sweep/physics`` and
``cpd_sweep/kernels.py`` they execute. Tests marked ``needs_jit`` (minutes each in pure Python)
are skipped there by ``tests/conftest.py``; the others run unchanged, so a kernel branch that
only those skipped tests reach shows up here as missed.

    python tests/coverage/kernel_coverage.py            # report, fail below FAIL_UNDER percent
    python tests/coverage/kernel_coverage.py --html DIR # also an annotated HTML report

The floor is what the suite reached when the check was added; raise it when tests are added,
never lower it to let a change land.
"""
from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
# the @njit code; numerics/jit.py (the decorators, bypassed in pure Python) and
# numerics/kernel_cache.py (plain Python, covered by the ordinary run) are left out
INCLUDE = ["*/cpd_sweep/numerics/*", "*/cpd_sweep/physics/*", "*/cpd_sweep/kernels.py"]
OMIT = ["*/cpd_sweep/numerics/jit.py", "*/cpd_sweep/numerics/kernel_cache.py"]
TESTS = ["tests/kernels", "tests/model"]
FAIL_UNDER = 97.0  # percent of kernel lines and branches; 98-99 % reached when added


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--html", metavar="DIR", help="write an annotated HTML report to DIR")
    ap.add_argument("--fail-under", type=float, default=FAIL_UNDER,
                    help=f"least total coverage in percent (default {FAIL_UNDER})")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        data = str(Path(tmp) / ".coverage")
        env = dict(os.environ, NUMBA_DISABLE_JIT="1", COVERAGE_FILE=data)
        run = subprocess.run([sys.executable, "-m", "coverage", "run", "--branch",
                              f"--include={','.join(INCLUDE)}", f"--omit={','.join(OMIT)}",
                              "-m", "pytest", "-q", "-p",
                              "no:cacheprovider", *TESTS], cwd=ROOT, env=env)
        if run.returncode != 0:
            print(f"kernel coverage: the tests failed in pure Python (exit {run.returncode})")
            return run.returncode
        report = [sys.executable, "-m", "coverage", "report", "--show-missing",
                  f"--fail-under={args.fail_under}"]
        status = subprocess.run(report, cwd=ROOT, env=env).returncode
        if args.html:
            subprocess.run([sys.executable, "-m", "coverage", "html", "-d", args.html],
                           cwd=ROOT, env=env, check=True)
    if status:
        print(f"kernel coverage: below the floor of {args.fail_under} %")
    return status


if __name__ == "__main__":
    sys.exit(main())
