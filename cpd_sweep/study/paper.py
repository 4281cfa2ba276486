"""The paper's claims against our results: :func:`compare` evaluates the claims
(:mod:`cpd_sweep.study.claims`) of one results file, :func:`report` those of a results folder
as the markdown table of ``docs/validation.md``, after checking that each file is its study's
shipped sweep (:func:`check_study`):

    python -m cpd_sweep compare results/          # every study found in results/
    python -m cpd_sweep compare results/ss --preset paper_stickslip --robust results/ss_dt2

Verdicts (the rules are in :mod:`cpd_sweep.study.verdicts`): ``reproduced`` (within the claim's
tolerance and of the paper's sign, or the same trend word); ``partly`` (within three tolerances
and of the paper's sign; or a trend with the same end-to-end direction, or a shape that holds
the claimed legs among more; or at least half of the points of a band claim); ``not``;
``vacuous`` (a claim that something is removed, where the reference case never has it);
``not run`` when the results file is missing.

Weak evidence is marked per claim (``verdicts.EVIDENCE``): a quantity the calibration aimed at,
a parameter fitted for this very number, or a claim true by construction of the model. With
results of the same studies at other settings (``dt/2``, an earlier window), :func:`report`
marks each verdict ``robust`` or ``not robust`` with the numbers of every setting.
"""
from __future__ import annotations

import dataclasses
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import xarray as xr

from cpd_sweep import io
from cpd_sweep.study.claims import CLAIMS as PAPER_CLAIMS
from cpd_sweep.study.switch_on_claims import SECTION as SWITCH_ON, SWITCH_ON_CLAIMS
from cpd_sweep.study.verdicts import (
    EVIDENCE,
    NOT_RUN,
    REPRODUCED,
    VERDICTS,
    Claim,
)

SWEEPS = Path(__file__).resolve().parents[2] / "sweeps"  # the shipped studies (source checkout)
#: the table's rows: the paper's 65 claims, then the headline re-asked on the switch-on studies
CLAIMS = PAPER_CLAIMS + SWITCH_ON_CLAIMS


# --- claim builders -----------------------------------------------------------------------


# --- bespoke checks -----------------------------------------------------------------------


@dataclass(frozen=True)
class Row:
    claim: Claim
    ours: str
    verdict: str
    #: (setting, ours, verdict) of the same claim on results at other settings
    checks: tuple[tuple[str, str, str], ...] = ()

    @property
    def robust(self) -> str:
        """``robust`` if every other setting gives the same verdict, else ``not robust`` with
        the numbers of each setting that differs; empty if unchecked or not run."""
        if not self.checks or self.verdict == NOT_RUN:
            return ""
        differ = [c for c in self.checks if c[2] != self.verdict]
        if not differ:
            return "robust"
        return "not robust: " + "; ".join(f"{label}: {ours} ({verdict})"
                                          for label, ours, verdict in differ)


def compare(ds: xr.Dataset, study: str | None = None) -> list[Row]:
    """Evaluate every claim whose evidence is in ``ds`` (a results file of ``study``, by
    default its ``sweep_name`` attribute)."""
    study = study or ds.attrs.get("sweep_name", "")
    rows = []
    for claim in CLAIMS:
        if claim.study == study:
            try:
                ours, verdict = claim.evaluate(ds)
            except (KeyError, ValueError, IndexError) as exc:  # a grid without the point
                ours, verdict = f"cannot evaluate on this grid ({exc})", NOT_RUN
            rows.append(Row(claim, ours, verdict))
    return rows


def _sweep_difference(got, want) -> str:
    """The first way sweep ``got`` differs from ``want`` in what the claims read (preset,
    ``[params]``, axes, solver), as "<theirs>, not <ours>", or "" if it does not."""
    def grid(sweep):
        return " x ".join(f"{a.name} {len(a)}" for a in sweep.grid.axes)

    def grading(sweep):  # the thresholds, whatever the table's description
        t = sweep.severity
        return None if t is None else (t.Sa, t.S1, t.S2, t.bands)
    if got.preset != want.preset:
        return f"preset {got.preset!r}, not {want.preset!r}"
    if got.grid.base != want.grid.base:
        keys = sorted(set(got.grid.base) ^ set(want.grid.base) | {
            k for k in got.grid.base if got.grid.base.get(k) != want.grid.base.get(k)})
        return f"[params] differ in {', '.join(keys)}"
    if [(a.name, a.values, a.sets) for a in got.grid.axes] != \
            [(a.name, a.values, a.sets) for a in want.grid.axes]:
        return f"a grid of {grid(got)}, not the shipped {grid(want)} or other values"
    for key in ("dt", "t_end", "t_transient", "dt_safety", "history_resolution",
                "history_sectors"):
        theirs, ours = getattr(got.solver, key), getattr(want.solver, key)
        if theirs != ours:
            return f"solver.{key} = {theirs!r}, not {ours!r}"
    if grading(got) != grading(want):
        return "graded with another [severity] table"
    return ""


def check_study(ds: xr.Dataset, study: str, path: str | Path = "",
                preset: str | None = None) -> None:
    """Raise ValueError (the message starts with ``path``) unless ``ds`` holds the results of
    the study's shipped sweep: its ``sweep_name``, and, where ``sweeps/<study>.toml`` is at
    hand (a source checkout), the same preset, ``[params]``, axes and solver as that file.
    With ``preset``, the shipped sweep run on that preset instead of its own (a rival preset,
    e.g. ``paper_stickslip``: everything else must still be the shipped sweep's)."""
    from cpd_sweep.sweep.sweepfile import load_sweep, parse_sweep
    run = f"; run python -m cpd_sweep sweeps/{study}.toml"
    name = ds.attrs.get("sweep_name")
    if name != study:
        if name:
            it = f"the {name} sweep"
        elif "case_toml" in ds.attrs:
            it = f"a single case run, {ds.attrs.get('title', '')!r}"
        else:
            it = "not a sweep results file of cpd_sweep: no sweep_name attribute"
        raise ValueError(f"{path}: not the {study} sweep (it is {it}){run}")
    shipped = SWEEPS / f"{study}.toml"
    if not shipped.exists():  # an installed package without the sweep files: the name must do
        return
    try:
        got = parse_sweep(ds.attrs["sweep_toml"], max_points=10 ** 9)
    except (KeyError, ValueError) as exc:
        raise ValueError(f"{path}: not the {study} sweep (its sweep_toml attribute is missing "
                         f"or not a valid sweep file: {exc}){run}") from None
    want = load_sweep(shipped)
    if preset is not None:
        want = dataclasses.replace(want, preset=preset)
    diff = _sweep_difference(got, want)
    if diff:
        on = f" on preset {preset!r}" if preset is not None else ""
        raise ValueError(f"{path}: not the {study} sweep of {shipped}{on} (it has {diff}){run}")


def open_results(path: str | Path) -> xr.Dataset:
    """A results file or zarr store read whole into memory (:func:`cpd_sweep.io.open_results`);
    ValueError naming the path if it cannot be read (truncated, damaged, not NetCDF or
    zarr)."""
    try:
        return io.open_results(path)
    except (OSError, RuntimeError, ValueError, KeyError) as exc:
        kind = "zarr results store" if Path(path).suffix.lower() == ".zarr" else \
            "NetCDF results file"
        raise ValueError(f"{path}: cannot be read as a {kind} (truncated or "
                         f"damaged? {type(exc).__name__}: {exc})") from None


def results_path(folder: str | Path, study: str) -> Path:
    """The results of ``study`` in ``folder``: ``<study>.nc``, else the zarr store
    ``<study>.zarr`` if only that exists (the path of the former when neither does)."""
    nc = Path(folder) / f"{study}.nc"
    store = nc.with_suffix(".zarr")
    return store if store.exists() and not nc.exists() else nc


def setting(ds: xr.Dataset) -> str:
    """The numerical setting of a results file: time step and analysis window."""
    t_end = re.search(r"t_end=([0-9.eE+-]+)", ds.attrs.get("solver", ""))
    dt = float(np.nanmax(ds["dt"].values)) if "dt" in ds else float("nan")
    window = f"{float(ds.attrs['t_transient']):g}-{float(t_end.group(1)):g} s" \
        if t_end and "t_transient" in ds.attrs else "?"
    return f"dt {dt:g} s, window {window}"


def _study_rows(folder: Path, study: str, shipped: bool = True,
                preset: str | None = None) -> tuple[list[Row], str]:
    """The study's rows from ``folder/<study>.nc`` (or ``.zarr``, :func:`results_path`) and its
    setting; ``shipped``: the file must be the shipped sweep (:func:`check_study`, on
    ``preset`` if given), else only a sweep of that name (a variant at another dt or
    window)."""
    path = results_path(folder, study)
    if not path.exists():
        return [Row(c, "-", NOT_RUN) for c in CLAIMS if c.study == study], ""
    ds = open_results(path)
    if shipped:
        check_study(ds, study, path, preset)
    elif ds.attrs.get("sweep_name") != study:
        raise ValueError(f"{path}: not a variant of the {study} sweep (its sweep_name is "
                         f"{ds.attrs.get('sweep_name')!r})")
    return compare(ds, study), setting(ds)


def report(results_dir: str | Path = "results", others: tuple = (),
           preset: str | None = None) -> list[Row]:
    """Every claim, evaluated on ``results_dir/<study>.nc`` (or ``<study>.zarr``) where that
    file exists; with
    ``others``, folders of the same studies at other settings (dt/2, an earlier window), each
    row also carries their verdicts for :attr:`Row.robust`; with ``preset``, the results are
    the shipped sweeps run on that preset instead of their own. Raises ValueError naming the
    file for one that is not the study's sweep (:func:`check_study`) or cannot be read."""
    rows = []
    for study in dict.fromkeys(c.study for c in CLAIMS):
        base, _ = _study_rows(results_dir, study, preset=preset)
        checks: list[list[tuple[str, str, str]]] = [[] for _ in base]
        for folder in others:
            other, label = _study_rows(folder, study, shipped=False)
            for k, r in enumerate(other):
                if r.verdict != NOT_RUN:
                    checks[k].append((label, r.ours, r.verdict))
        rows += [Row(r.claim, r.ours, r.verdict, tuple(c)) for r, c in zip(base, checks)]
    return rows


def summary(rows: list[Row]) -> str:
    """The count of verdicts, of weak evidence among the reproduced, and of robust verdicts,
    over the paper's claims; then the verdicts of the switch-on rows apart."""
    switch_on = [r for r in rows if r.claim.section == SWITCH_ON]
    text = _paper_summary([r for r in rows if r.claim.section != SWITCH_ON])
    if switch_on:
        text += "\nswitch-on (the headline asked from a developed stick-slip): " + ", ".join(
            f"{v} {sum(r.verdict == v for r in switch_on)}" for v in VERDICTS) + \
            f" (of {len(switch_on)})"
    return text


def _paper_summary(rows: list[Row]) -> str:
    counts = ", ".join(f"{v} {sum(r.verdict == v for r in rows)}" for v in VERDICTS)
    weak = [r for r in rows if r.verdict == REPRODUCED and r.claim.evidence]
    kinds = {k: sum(k in r.claim.evidence for r in weak) for k in EVIDENCE}
    text = f"{counts} (of {len(rows)}); weak evidence among the reproduced: {len(weak)} (" + \
        ", ".join(f"{k} {n}" for k, n in kinds.items()) + ")"
    checked = [r for r in rows if r.robust]
    if checked:
        shaky = [r for r in checked if r.robust != "robust"]
        text += f"; not robust: {len(shaky)} of {len(checked)} checked"
        solid = [r for r in checked if r.robust == "robust" and r.verdict == REPRODUCED
                 and not r.claim.evidence]
        text += f"; reproduced, robust and not weak: {len(solid)}"
    return text


def markdown(rows: list[Row]) -> str:
    """The rows as a markdown table (section, claim, paper, ours, verdict, evidence, robust,
    command) and the :func:`summary` line."""
    lines = ["| § | claim | paper | ours | verdict | weak evidence | robust | command |",
             "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        c = r.claim
        lines.append(f"| {c.section} | {c.text} | {c.paper} | {r.ours} | {r.verdict} | "
                     f"{', '.join(c.evidence)} | {r.robust or '-'} | `{c.command}` |")
    lines += ["", summary(rows)]
    return "\n".join(lines)
