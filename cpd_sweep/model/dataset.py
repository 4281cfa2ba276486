"""Label run results as xarray Datasets: units, long names, CF status flags, provenance."""
from __future__ import annotations

import datetime
import functools
import os
import platform
import subprocess
from importlib import metadata
from pathlib import Path

import numpy as np
import xarray as xr

from cpd_sweep.model.chatter import CHATTER_ATTRS, chatter_flag
from cpd_sweep.model.grading import GRADE_VARS, LEVEL_FLAGS, grade, load_table
from cpd_sweep.model.metrics import SUMMARY_NAMES, SUMMARY_VARS, var_attrs, window_coords
from cpd_sweep.model.outputs import TRACE_VARS
from cpd_sweep.model.regime import regime_variables
from cpd_sweep.model.solver import Status
from cpd_sweep.model.state import state_coords, state_variables

STATUS_ATTRS = {
    "long_name": "run status",
    "flag_values": np.array([s.value for s in Status], dtype=np.int8),
    "flag_meanings": " ".join(s.name for s in Status),
}


REFERENCES = ("Investigation of Axial-Torsional Vibration Characteristics and Vibration "
              "Mitigation Mechanism in Compound Percussive Drilling, Applied Sciences (MDPI), "
              "5 January 2026 (Beijing University of Technology; China University of "
              "Petroleum-Beijing): the model (Eq. 1-14) this package implements")
COMMENT = ("Simulated drill-string axial-torsional vibration (cpd_sweep). Summaries are over the "
           "analysis window (the analysis_time coordinate and its bounds, and the window "
           "attribute); Sa is in units of standard "
           "gravity; the severity levels and bands use a reconstructed table "
           "(severity_table attribute, docs/metrics.md); parameter defaults and their sources: "
           "docs/parameters.md.")
TIME_ATTRS = {"units": "s", "long_name": "simulated time since the start of the run"}
"""The ``time`` coordinate: elapsed model time, not a calendar time (so no CF standard_name
``time`` and no epoch; on a continued run it counts from the first run's start)."""


@functools.lru_cache(maxsize=1)
def package_versions() -> str:
    """``name=version`` of the packages a result depends on (read once per process: the
    modules imported are the ones that ran)."""
    names = ("cpd_sweep", "numpy", "numba", "xarray", "netCDF4", "dask", "distributed")
    out = []
    for name in names:
        try:
            out.append(f"{name}={metadata.version(name)}")
        except metadata.PackageNotFoundError:
            out.append(f"{name}=absent")
    return " ".join(out)


@functools.lru_cache(maxsize=1)
def _version() -> str:
    """The installed cpd_sweep's version, read once per process (1-2 ms a metadata read)."""
    try:
        return metadata.version("cpd_sweep")
    except metadata.PackageNotFoundError:
        return "unknown"


class GitQuery:
    """The source tree's git commit and whether tracked files have uncommitted changes, asked
    of git in one subprocess (``status --porcelain=v2 --branch``: the commit in its header,
    the changed tracked files after it) started in the background: :meth:`result` waits for
    it (once). A sweep starts it first and reads it when it writes, so the git call (30-60 ms
    of wall time on a loaded machine) overlaps its set-up and its points; one process, not
    two: each start costs the caller 3 ms (benchmarks/README.md, "Short sweeps, round 2")."""

    COMMAND = ("status", "--porcelain=v2", "--branch", "--untracked-files=no")

    def __init__(self):
        here = str(Path(__file__).resolve().parent)
        try:
            self._proc = subprocess.Popen(["git", "-C", here, *self.COMMAND],
                                          stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
                                          text=True)
        except OSError:  # no git: "unknown"
            self._proc = None
        self._result = None

    def result(self) -> tuple[str, str]:
        """``(commit, dirty)``: the commit hash or "unknown" outside a checkout (or before its
        first commit), and "true", "false" or "unknown". Both come from the one ``git status``
        call: if it fails or takes over 5 s (killed), the commit is lost too, and both are
        "unknown" (:func:`parse_status` reads its text)."""
        if self._result is None:
            self._result = ("unknown", "unknown")
            if self._proc is not None:
                try:
                    out, _ = self._proc.communicate(timeout=5)
                except subprocess.TimeoutExpired:
                    self._proc.kill()
                    self._proc.communicate()
                    out = None
                if out is not None and self._proc.returncode == 0:
                    self._result = parse_status(out)
        return self._result


def parse_status(text: str) -> tuple[str, str]:
    """``(commit, dirty)`` from the text of ``git status --porcelain=v2 --branch``: the
    commit of its ``# branch.oid`` header ("unknown" before the first commit: "(initial)"),
    and "true" if any tracked file is changed (an entry line other than untracked ``?`` or
    ignored ``!``), else "false"."""
    lines = text.splitlines()
    oid = [ln.split()[2] for ln in lines if ln.startswith("# branch.oid ")]
    commit = oid[0] if oid and oid[0] != "(initial)" else "unknown"
    changed = any(ln and ln[0] not in "#?!" for ln in lines)
    return commit, "true" if changed else "false"


@functools.lru_cache(maxsize=1)
def host_cpu() -> str:
    """The CPU model and logical CPU count of this machine."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return f"{line.split(':', 1)[1].strip()}, {os.cpu_count()} logical CPUs"
    except OSError:
        pass
    return f"{platform.processor() or platform.machine()}, {os.cpu_count()} logical CPUs"


def provenance_attrs(git: GitQuery | None = None) -> dict:
    """Global attributes every result file carries; ``git``: a :class:`GitQuery` started
    earlier (else git is asked now)."""
    commit, dirty = (git or GitQuery()).result()
    return {
        "Conventions": "CF-1.10",
        "source": "cpd_sweep drill-string model (lumped chain, Detournay-Defourny law, RK4)",
        "package_versions": package_versions(),
        "cpd_sweep_version": _version(),
        "git_commit": commit,
        "git_dirty": dirty,  # "true": the numbers may come from uncommitted code
        "host": f"{platform.node()} {platform.machine()}",
        "host_cpu": host_cpu(),
        "created": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "references": REFERENCES,
        "comment": COMMENT,
    }


def step_choice_variables(choice, solver) -> dict:
    """0-d variables of how ``dt = "auto"`` chose the step (``model.autodt``; none for a fixed
    or "stable" step, so those files are unchanged): the step [s] and its estimated largest
    relative summary error [1], with the tolerance, the limiting summary and the pilot."""
    if choice is None:
        return {}
    text = choice.describe(solver.tolerance)
    return {
        "time_step": ((), choice.dt, {"units": "s", "long_name": "RK4 time step chosen by "
                                      "dt = auto", "comment": text}),
        "time_step_error_estimate": ((), choice.estimate, {
            "units": "1", "long_name": "estimated largest relative error of the judged "
                      "summaries at the chosen time step (pilot, Richardson)",
            "tolerance": solver.tolerance, "limiting_summary": choice.limiting,
            "accuracy_summaries": " ".join(solver.accuracy_summaries),
            "observed_order": choice.order, "tolerance_met": int(choice.met)}),
    }


def run_dataset(result, params, solver, output, *, title: str = "cpd_sweep run",
                case_text: str = "", severity=None, start_source: str = "",
                history: str = "") -> xr.Dataset:
    """One run as a Dataset: traces over ``time``, summaries and their severity grades (from
    ``severity``, a ``grading.SeverityTable``; default the shipped reconstruction) and the
    regime flags (``model.regime``) as 0-d variables, ``status``, and the final state
    (``state_*`` over ``node`` and ``history_slot``, see ``cpd_sweep.model.state``) that a
    later run can start from; ``start_source`` names the state this run started from, if
    any; ``history`` is the command that made it (the CF ``history`` attribute gets
    "<created>: <history>"; default "cpd_sweep.simulate")."""
    time = result.traces[0]
    data = {}
    for i, var in enumerate(TRACE_VARS[1:], start=1):
        data[var.name] = ("time", result.traces[i], {"units": var.units,
                                                       "long_name": var.long_name})
    for i, var in enumerate(SUMMARY_VARS):
        data[var.name] = ((), result.summary[i],
                          var_attrs(var, window=f"t >= {solver.t_transient} s"))
    table = severity or load_table()
    grades = grade(dict(zip(SUMMARY_NAMES, result.summary)), table)
    for var in GRADE_VARS:
        value = grades[var.name]
        value = np.int8(value) if var.name.endswith("_level") else str(value)
        data[var.name] = ((), value, var_attrs(var, **LEVEL_FLAGS)
                          if var.name.endswith("_level") else var_attrs(var))
    for name, (value, attrs) in regime_variables(grades).items():
        data[name] = ((), np.int8(value), attrs)
    data["status"] = ((), np.int8(result.status), STATUS_ATTRS)
    data["numerical_chatter"] = ((), np.int8(chatter_flag(result)), CHATTER_ATTRS)
    data.update(step_choice_variables(result.step_choice, solver))
    coords = {"time": ("time", time, TIME_ATTRS),
              **window_coords(float(solver.t_transient), float(solver.t_end))}
    if result.final_state is not None:
        data.update(state_variables(result.final_state))
        coords.update(state_coords(result.final_state))
    ds = xr.Dataset(data, coords=coords)
    ds.attrs.update(provenance_attrs())
    ds.attrs["history"] = f"{ds.attrs['created']}: {history or 'cpd_sweep.simulate'}"
    ds.attrs.update({
        "title": title,
        "case_toml": case_text,
        "parameters": repr(params),
        "solver": (f"RK4 fixed step dt={result.dt!r} s (requested {solver.dt!r}), "
                   f"n_steps={result.n_steps}, t_end={solver.t_end} s, "
                   f"t_transient={solver.t_transient} s, output stride={output.stride}, "
                   f"history_resolution={solver.history_resolution}, "
                   f"history_sectors={solver.history_sectors}"),
        "t_transient": float(solver.t_transient),  # s: start of the summaries' window
        "dt": result.dt,
        "n_nodes": result.n_nodes,
        "history_out_of_range": result.history_out_of_range,
        "severity_table": table.description,
        "initial_state_source": start_source or params.initial_state,
        "warnings": "; ".join(result.warnings),
    })
    return ds
