"""The notebooks run top to bottom on small results files, without a Jupyter kernel.

The code cells of each ``notebooks/*.ipynb`` are executed in order in one fresh namespace,
with ``CPD_SWEEP_RESULTS`` pointing at results made here from the real sweep files with a
1 s run (``t_end``/``t_transient`` shortened; axes and sweep names kept, so that
:func:`cpd_sweep.study.paper.compare` finds the claims). Each notebook must draw one PNG per study
and print one claims table per study; without results files it must only print the commands.
"""
from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

pytest.importorskip("matplotlib")
from shipped_sweeps import run_shortened  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))
EXPECTED = {  # notebook -> the studies (sweeps/<study>.toml) it shows
    "fig05_field_validation.ipynb": ("fig05",),
    "fig07_10_time_series.ipynb": ("fig07_08", "fig09_10"),
    "fig11_15_parameter_studies.ipynb": ("fig11", "fig12", "fig13", "fig14", "fig15"),
}
STUDIES = tuple(s for studies in EXPECTED.values() for s in studies)
TINY_SOLVER = {"t_end": 1.0, "t_transient": 0.5}  # s: a few ms of compute per point
TABLE_HEADER = "| § | claim |"
SIMULATION_CALLS = ("run_point", "simulate", "execute", "run_sweep")


def load(path: Path) -> dict:
    return json.loads(path.read_text(encoding="utf-8"))


def code_cells(nb: dict) -> list[str]:
    return ["".join(c["source"]) for c in nb["cells"] if c["cell_type"] == "code"]


def studies_of(nb: dict) -> tuple[str, ...]:
    """The studies a notebook opens, in order (``open_study("figNN")`` calls)."""
    return tuple(re.findall(r'open_study\("(\w+)"\)', "\n".join(code_cells(nb))))


@pytest.fixture(scope="module")
def tiny_results(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("results")
    for study in STUDIES:
        run_shortened(study, out / f"{study}.nc", **TINY_SOLVER)
    return out


def run_notebook(path: Path, results: Path, figures: Path, monkeypatch) -> None:
    import matplotlib
    matplotlib.use("Agg")
    monkeypatch.setenv("CPD_SWEEP_RESULTS", str(results))
    monkeypatch.setenv("CPD_SWEEP_FIGURES", str(figures))
    monkeypatch.chdir(figures.parent)  # the default ../results etc. never touch the repo
    namespace = {"__name__": "__main__"}
    for i, source in enumerate(code_cells(load(path))):
        exec(compile(source, f"{path.name} (code cell {i})", "exec"), namespace)


def test_the_three_notebooks_show_every_study():
    assert {p.name for p in NOTEBOOKS} == set(EXPECTED)
    for path in NOTEBOOKS:
        assert studies_of(load(path)) == EXPECTED[path.name], path.name


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_notebook_runs_on_results(path, tiny_results, tmp_path, monkeypatch, capsys):
    figures = tmp_path / "figures"
    run_notebook(path, tiny_results, figures, monkeypatch)
    out = capsys.readouterr().out
    studies = EXPECTED[path.name]
    for study in studies:
        pngs = sorted(figures.glob(f"{study}*.png"))
        assert pngs, f"{study}: no PNG in {figures}"
        assert all(p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for p in pngs)
        # claim rows of this study were found (sweep_name kept) and evaluated on the grid
        rows = [line for line in out.splitlines()
                if line.startswith("| ") and f"sweeps/{study}.toml`" in line]
        assert rows, f"{study}: no claim rows printed"
        assert not [r for r in rows if "cannot evaluate" in r], rows
        assert f"{study}: " in out  # the summary's title line
    assert out.count(TABLE_HEADER) == len(studies)
    assert out.count("Sa [g]") == len(studies)  # one summary per study, with units
    assert "not found" not in out


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_notebook_without_results_prints_the_commands(path, tmp_path, monkeypatch, capsys):
    empty, figures = tmp_path / "results", tmp_path / "figures"
    empty.mkdir()
    run_notebook(path, empty, figures, monkeypatch)
    out = capsys.readouterr().out
    for study in EXPECTED[path.name]:
        assert f"python -m cpd_sweep sweeps/{study}.toml" in out
    assert TABLE_HEADER not in out
    assert not list(figures.glob("*.png"))


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_notebook_is_thin(path):
    """nbformat 4 with a python3 kernel, no stored outputs, environment-driven paths, and no
    simulation: the notebooks only read, draw and compare."""
    nb = load(path)
    assert nb["nbformat"] == 4
    assert nb["metadata"]["kernelspec"]["name"] == "python3"
    assert nb["cells"][0]["cell_type"] == "markdown"
    code = code_cells(nb)
    for cell in nb["cells"]:
        if cell["cell_type"] == "code":
            assert cell["outputs"] == [] and cell["execution_count"] is None, cell["source"]
    for source in code:
        for name in SIMULATION_CALLS:
            assert not re.search(rf"\b{name}\b", source), f"{name} in:\n{source}"
    text = "\n".join(code)
    assert 'os.environ.get("CPD_SWEEP_RESULTS", "../results")' in text
    assert 'os.environ.get("CPD_SWEEP_FIGURES", "../figures")' in text
