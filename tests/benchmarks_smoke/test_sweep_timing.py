"""The server of ``bench_sweep.py --against`` (benchmarks/sweep_timing.py): its replies stay
apart from what jobs print, from Python and from child processes (which inherit fd 1); and
its jobs start from the model's memos emptied, as in a fresh process. No timing."""
import json
import os
import subprocess
import sys

BENCH = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..", "benchmarks"))
sys.path.insert(0, BENCH)

import sweep_timing  # noqa: E402

NOISY_SERVER = f"""
import os, sys
sys.path.insert(0, {BENCH!r})
import sweep_timing
def job(cmd):
    os.system("echo from-a-child")
    print("from-python")
    return {{"done": cmd["do"]}}
sweep_timing.job = job
sweep_timing.serve()
"""


def test_replies_apart_from_what_jobs_and_their_children_print():
    proc = subprocess.run([sys.executable, "-c", NOISY_SERVER], input='{"do": "a"}\n' * 2,
                          capture_output=True, text=True, timeout=60)
    assert [json.loads(ln) for ln in proc.stdout.splitlines()] == [{"done": "a"}] * 2
    assert proc.stderr.split() == ["from-a-child", "from-python"] * 2


def test_memos_forgotten():
    from cpd_sweep.model import chatter, linear, stability
    memos = [getattr(m, n) for m, n in ((stability, "_CACHE"), (chatter, "_CACHE"),
                                        (linear, "_POLE_CACHE"))]
    for memo in memos:
        memo[b"key"] = None
    sweep_timing.forget_memos()
    assert memos == [{}, {}, {}]
