"""Mutation score of the fast tests: apply each deliberate bug to a temporary copy of the
repository (never to the working tree), run the fast tests against the copy and count the
mutants that some test kills.

    python tests/mutation/run_mutants.py                  # every mutant, tests of this tree
    python tests/mutation/run_mutants.py -k rayleigh -k crc
    python tests/mutation/run_mutants.py --tests-rev c839be3   # the tests of an older commit

Run on demand, not by pytest (no ``test_`` prefix). Each mutant gets its own copy in a new
temporary directory and its own fresh ``NUMBA_CACHE_DIR``: numba's ``cache=True`` keys an entry
on the cached function's own file (its path and time stamp), not on the modules it inlines, so
only a new path and an empty cache guarantee that the mutated code is what runs.

"Fast tests" are the default pytest run without the studies that take minutes or only draw:
``test_paper_trends.py`` (the 600 s golden snapshots), ``test_notebooks.py``, ``test_plots.py``
and ``benchmarks_smoke``. Each mutant runs its relevant test files first, then the rest of the
fast set, with ``-x``: the first failing test kills it. Exit status 0 if every mutant is
killed, 1 if some survive, 2 if a mutant no longer applies (the code it edits has changed) or
the unmutated copy fails its tests.
"""
from __future__ import annotations

import argparse
import io
import os
import shutil
import subprocess
import sys
import tarfile
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

#: test files left out of the fast set (minutes each, or figures only)
SLOW = ("test_paper_trends.py", "test_notebooks.py", "test_plots.py", "test_trace_plots.py",
        "benchmarks_smoke")

PHYSICS = ("test_bit_rock.py", "test_chain.py", "test_damping.py", "test_convergence.py",
           "test_convergence_stickslip.py", "test_kernel_physics.py", "test_history.py",
           "test_kernel_metrics.py", "test_stability.py")
METRICS = ("test_metrics.py", "test_kernel_metrics.py")
SLOW_METRICS = ("test_slow_metrics.py", "test_regime.py", "test_growth_rate.py")
JOURNAL = ("test_journal.py", "test_sweep_resume.py", "test_sweep_run.py")


@dataclass(frozen=True)
class Mutant:
    name: str
    path: str       # file inside the repository
    old: str        # must occur exactly once in the file
    new: str
    first: tuple    # test files (under tests/) to run first


MUTANTS = (
    Mutant("bit-rock torque sign (friction torque subtracted)", "cpd_sweep/physics/bit_rock.py",
           "t = 0.5 * eps * a * a * cutting + 0.5 * mu",
           "t = 0.5 * eps * a * a * cutting - 0.5 * mu", PHYSICS),
    Mutant("blade count N dropped from the law (N d -> d)", "cpd_sweep/physics/rhs.py",
           "nd = p.N * doc", "nd = doc", PHYSICS),
    Mutant("RK4 weights (2 k1 + k2 + 2 k3 + k4, velocity rows)", "cpd_sweep/numerics/rk4.py",
           "axd[i] = axd[i] + 2.0 * (bxd[i] + a_i)",
           "axd[i] = 2.0 * axd[i] + bxd[i] + 2.0 * a_i", PHYSICS),
    Mutant("Rayleigh term: mass instead of inertia in c_it", "cpd_sweep/model/chain.py",
           "torsional_damping=p.rayleigh_alpha * inertia[:-1]",
           "torsional_damping=p.rayleigh_alpha * mass[:-1]", PHYSICS),
    Mutant("S1 factor (max - min) / Omega0", "cpd_sweep/numerics/accumulate.py",
           "(acc[_W_MAX] - acc[_W_MIN]) / (2.0 * rotary_speed_ref)",
           "(acc[_W_MAX] - acc[_W_MIN]) / rotary_speed_ref", METRICS),
    Mutant("buoyancy ignored (f_B = 1)", "cpd_sweep/model/chain.py",
           "return 1.0 - p.mud_density / p.steel_density", "return 1.0", PHYSICS),
    Mutant("delay lookup sector 2 pi / (N + 1)", "cpd_sweep/physics/rhs.py",
           "return 2.0 * math.pi / p.N", "return 2.0 * math.pi / (p.N + 1.0)", PHYSICS),
    Mutant("deepest cut skips the oldest pass", "cpd_sweep/numerics/history.py",
           "for k in range(2, passes + 1):", "for k in range(2, passes):", PHYSICS),
    Mutant("journal CRC not checked", "cpd_sweep/sweep/journal.py",
           " or zlib.crc32(payload) != crc:", ":", JOURNAL),
    Mutant("Hermite slope limiter off", "cpd_sweep/numerics/history.py",
           "if abs(dy0) * dphi > 3.0 * rise or abs(dy1) * dphi > 3.0 * rise:", "if False:",
           PHYSICS),
    Mutant("stick threshold inclusive (|w| <= threshold)", "cpd_sweep/numerics/accumulate.py",
           "if abs(w) < stick_threshold:", "if abs(w) <= stick_threshold:", METRICS),
    Mutant("slow filter drops the fraction of the first interval", "cpd_sweep/numerics/slow.py",
           "+ r * ((1.0 - 0.5 * r) * x_l + 0.5 * r * x_out)) / m",
           "+ 0.0 * r * ((1.0 - 0.5 * r) * x_l + 0.5 * r * x_out)) / m", SLOW_METRICS),
    Mutant("growth fit: block RMS about the first sample", "cpd_sweep/numerics/slow.py",
           "var = comp_total(acc, b + 3) / block - m1 * m1",
           "var = comp_total(acc, b + 3) / block", SLOW_METRICS),
    Mutant("regime from the raw S1", "cpd_sweep/model/regime.py",
           's1_slow = np.asarray(summary["S1_slow"], dtype=np.float64)',
           's1_slow = np.asarray(summary["S1"], dtype=np.float64)', SLOW_METRICS),
)


def copy_repository(dest: Path, tests_rev: str | None) -> None:
    """The working tree (without caches and git data) into ``dest``; with ``tests_rev`` its
    ``tests/`` directory comes from that git revision instead."""
    skip = shutil.ignore_patterns(".git", "__pycache__", ".pytest_cache", "*.egg-info",
                                  "results", "figures", ".numba_cache")
    shutil.copytree(ROOT, dest, ignore=skip)
    if tests_rev:
        shutil.rmtree(dest / "tests")
        tar = subprocess.run(["git", "-C", str(ROOT), "archive", tests_rev, "tests"],
                             check=True, capture_output=True).stdout
        with tarfile.open(fileobj=io.BytesIO(tar)) as tf:
            tf.extractall(dest, filter="data")


def fast_test_files(tests: Path) -> list[str]:
    """Paths (relative to ``tests``) of the fast test files, in every folder of the tests."""
    return sorted(str(p.relative_to(tests)) for p in tests.rglob("test_*.py")
                  if p.name not in SLOW and not set(p.relative_to(tests).parts) & set(SLOW))


def run_tests(copy: Path, first: tuple, timeout: float) -> tuple[str, str, float]:
    """``(outcome, first failing test or note, seconds)`` for the tests of ``copy``."""
    files = fast_test_files(copy / "tests")
    first_paths = [f for name in first for f in files if Path(f).name == name]
    order = first_paths + [f for f in files if f not in first_paths]
    env = dict(os.environ, PYTHONPATH=str(copy), NUMBA_CACHE_DIR=str(copy / ".numba_cache"),
               PYTHONDONTWRITEBYTECODE="1")
    cmd = [sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider",
           *[f"tests/{f}" for f in order]]
    start = time.monotonic()
    try:
        proc = subprocess.run(cmd, cwd=copy, env=env, capture_output=True, text=True,
                              timeout=timeout)
    except subprocess.TimeoutExpired:
        return "killed", f"timeout after {timeout:.0f} s", time.monotonic() - start
    seconds = time.monotonic() - start
    failed = [line.split(" ", 1)[1].split(" - ")[0] for line in proc.stdout.splitlines()
              if line.startswith(("FAILED ", "ERROR "))]
    if proc.returncode == 0:
        return "survived", "", seconds
    if proc.returncode == 1 and failed:
        return "killed", failed[0], seconds
    return "error", f"pytest exit {proc.returncode}: {proc.stdout[-400:]}{proc.stderr[-400:]}", \
        seconds


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("-k", action="append", default=[],
                    help="run only mutants whose name contains this text (repeatable)")
    ap.add_argument("--tests-rev", help="take tests/ from this git revision")
    ap.add_argument("--no-baseline", action="store_true",
                    help="skip the check that the unmutated copy passes")
    ap.add_argument("--timeout", type=float, default=1200.0, help="s per mutant")
    args = ap.parse_args(argv)
    chosen = [m for m in MUTANTS if not args.k or any(k.lower() in m.name.lower() for k in args.k)]
    tmp_root = Path(tempfile.mkdtemp(prefix="cpd_mutants_"))
    print(f"tests: {'revision ' + args.tests_rev if args.tests_rev else 'working tree'}; "
          f"copies under {tmp_root}", flush=True)
    status = 0
    try:
        if not args.no_baseline:
            copy = tmp_root / "baseline"
            copy_repository(copy, args.tests_rev)
            outcome, note, sec = run_tests(copy, (), args.timeout)
            print(f"baseline (no mutant): {'passes' if outcome == 'survived' else 'FAILS'} "
                  f"({sec:.0f} s) {note}", flush=True)
            if outcome != "survived":
                return 2
            shutil.rmtree(copy)
        results = []
        for i, m in enumerate(chosen):
            copy = tmp_root / f"mutant_{i}"
            copy_repository(copy, args.tests_rev)
            target = copy / m.path
            text = target.read_text()
            if text.count(m.old) != 1:
                results.append((m, "stale", f"{m.old!r} occurs {text.count(m.old)} times", 0.0))
                status = 2
            else:
                target.write_text(text.replace(m.old, m.new))
                results.append((m, *run_tests(copy, m.first, args.timeout)))
            r = results[-1]
            print(f"{r[1]:8s} {r[3]:5.0f} s  {m.name}  {r[2]}", flush=True)
            shutil.rmtree(copy)
        killed = sum(r[1] == "killed" for r in results)
        scored = sum(r[1] in ("killed", "survived") for r in results)
        print(f"\nmutation score: {killed} of {scored} killed"
              + (f" ({100.0 * killed / scored:.0f} %)" if scored else ""))
        for m, outcome, _, _ in results:
            if outcome != "killed":
                print(f"  {outcome}: {m.name}")
        if any(r[1] == "survived" for r in results):
            status = max(status, 1)
        if any(r[1] == "error" for r in results):
            status = 2
        return status
    finally:
        shutil.rmtree(tmp_root, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
