"""The shipped sweep files (sweeps/figNN.toml) cut to short runs, for tests that need real
result files of the figure studies (plots, notebooks): same preset, parameters, axes and
sweep name; only [solver] t_end / t_transient (and, if asked, the trace list) replaced."""
from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def shortened_text(study: str, t_end: float, t_transient: float, traces=None) -> str:
    """The text of ``sweeps/<study>.toml`` with a ``t_end`` s run (each key appears once)."""
    text = (ROOT / "sweeps" / f"{study}.toml").read_text()
    subs = {"t_end": f"{t_end!r}", "t_transient": f"{t_transient!r}"}
    if traces is not None:
        subs["traces"] = "[" + ", ".join(f'"{t}"' for t in traces) + "]"
    for key, value in subs.items():
        text, n = re.subn(rf"(?m)^{key}\s*=.*$", f"{key} = {value}", text)
        assert n == 1, f"{study}: {key} found {n} times"
    return text


def run_shortened(study: str, out: Path, t_end: float, t_transient: float,
                  traces=None) -> Path:
    """Run the shortened study (synchronous scheduler) into ``out``; returns ``out``."""
    from cpd_sweep.sweep.engine import execute
    from cpd_sweep.sweep.sweepfile import parse_sweep
    path = ROOT / "sweeps" / f"{study}.toml"
    sweep = parse_sweep(shortened_text(study, t_end, t_transient, traces), str(path))
    assert sweep.name == study  # paper.compare looks the claims up by sweep_name
    execute(sweep, out, scheduler="synchronous", quiet=True)
    return out
