"""The notebooks run top to bottom in a real Jupyter kernel (nbclient, the ``python3`` kernel
of this interpreter) on small results files.

``CPD_SWEEP_RESULTS`` points at results made here from the real sweep files with a 1 s run
(``t_end``/``t_transient`` shortened; axes and sweep names kept, so that
:func:`cpd_sweep.study.paper.compare` finds the claims); the kernel inherits it, as it would
from a user's shell. Each notebook must draw one PNG per study, show it inline and print one
claims table per study; without results files it must only print the commands. Their text
must start with the commands that make the results, and the simulated time it states must be
the sweep files'.
"""
from __future__ import annotations

import copy
import json
import re
import tomllib
from pathlib import Path

import pytest

pytest.importorskip("matplotlib")
nbclient = pytest.importorskip("nbclient")
nbformat = pytest.importorskip("nbformat")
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
CELL_TIMEOUT = 600  # s per cell: the first import compiles nothing, but the machine is shared


def load(path: Path) -> dict:
    return json.loads(path.read_text(encoding="utf-8"))


def code_cells(nb: dict) -> list[str]:
    return ["".join(c["source"]) for c in nb["cells"] if c["cell_type"] == "code"]


def markdown_cells(nb: dict) -> list[str]:
    return ["".join(c["source"]) for c in nb["cells"] if c["cell_type"] == "markdown"]


def studies_of(nb: dict) -> tuple[str, ...]:
    """The studies a notebook opens, in order (``open_study("figNN")`` calls)."""
    return tuple(re.findall(r'open_study\("(\w+)"\)', "\n".join(code_cells(nb))))


def solver(study: str) -> dict:
    return tomllib.loads((ROOT / "sweeps" / f"{study}.toml").read_text())["solver"]


@pytest.fixture(scope="module")
def tiny_results(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("results")
    for study in STUDIES:
        run_shortened(study, out / f"{study}.nc", **TINY_SOLVER)
    return out


def printed(cells) -> str:
    return "".join(out.get("text", "") for cell in cells if cell.cell_type == "code"
                   for out in cell.outputs if out.output_type == "stream" and out.name == "stdout")


def inline_images(cells) -> int:
    return sum("image/png" in out.get("data", {}) for cell in cells
               if cell.cell_type == "code" for out in cell.outputs)


def run_twice_in_a_kernel(path: Path, first: tuple[Path, Path], second: tuple[Path, Path],
                          monkeypatch):
    """Execute the notebook top to bottom in one fresh ``python3`` kernel, started in a
    scratch folder (its default ../results never touches the repository) with
    ``CPD_SWEEP_RESULTS, CPD_SWEEP_FIGURES = first`` in its environment, then once more with
    them set to ``second`` (a cell setting the variables, as a parameter cell would): one
    kernel start for both cases. Returns the executed cells of each pass."""
    monkeypatch.setenv("CPD_SWEEP_RESULTS", str(first[0]))
    monkeypatch.setenv("CPD_SWEEP_FIGURES", str(first[1]))
    cwd = first[1].parent / "cwd"
    cwd.mkdir(parents=True, exist_ok=True)
    nb = nbformat.read(path, as_version=4)
    client = nbclient.NotebookClient(nb, timeout=CELL_TIMEOUT, kernel_name="python3",
                                     resources={"metadata": {"path": str(cwd)}})
    switch = nbformat.v4.new_code_cell(
        f"import os\nos.environ['CPD_SWEEP_RESULTS'] = {str(second[0])!r}\n"
        f"os.environ['CPD_SWEEP_FIGURES'] = {str(second[1])!r}")
    passes = [copy.deepcopy(nb.cells), [switch] + copy.deepcopy(nb.cells)]
    with client.setup_kernel():
        for cells in passes:
            nb.cells = cells  # the client records outputs by index into nb.cells
            for i, cell in enumerate(cells):
                client.execute_cell(cell, i)
    return passes[0], passes[1][1:]


@pytest.fixture(scope="module")
def executed(tiny_results, tmp_path_factory) -> dict:
    """Per notebook: (cells, figures folder) without results, then with the tiny ones."""
    out = {}
    with pytest.MonkeyPatch.context() as mp:
        for path in NOTEBOOKS:
            base = tmp_path_factory.mktemp(path.stem)
            empty, figures_empty, figures = base / "empty", base / "fig0", base / "figures"
            empty.mkdir()
            without, with_results = run_twice_in_a_kernel(
                path, (empty, figures_empty), (tiny_results, figures), mp)
            out[path.name] = (without, sorted(figures_empty.glob("*.png")), with_results,
                              figures)
    return out


def test_the_three_notebooks_show_every_study():
    assert {p.name for p in NOTEBOOKS} == set(EXPECTED)
    for path in NOTEBOOKS:
        assert studies_of(load(path)) == EXPECTED[path.name], path.name


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_notebook_runs_in_a_kernel_on_results(path, executed):
    _, _, cells, figures = executed[path.name]
    out = printed(cells)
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
    assert inline_images(cells) == len(studies)  # shown inside Jupyter, one per study
    assert out.count(TABLE_HEADER) == len(studies)
    assert out.count("Sa [g]") == len(studies)  # one summary per study, with units
    assert "not found" not in out


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_notebook_without_results_prints_the_commands(path, executed):
    cells, pngs, _, _ = executed[path.name]
    out = printed(cells)
    for study in EXPECTED[path.name]:
        assert f"python -m cpd_sweep sweeps/{study}.toml" in out
    assert TABLE_HEADER not in out
    assert not pngs and inline_images(cells) == 0


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_notebook_starts_with_the_commands_and_states_the_sweeps_times(path):
    """The first cell: the title, then the commands that make every result the notebook
    reads; every 'N s simulated' beside a sweep file is that file's t_end, every 'the last
    N s' its window."""
    nb = load(path)
    first = markdown_cells(nb)[0]
    title, _, rest = first.partition("\n\n")
    assert title.startswith("# ")
    paragraphs = rest.split("\n\n")
    assert paragraphs[0].startswith("Make the results first")
    assert paragraphs[1].startswith("```bash\n")  # the commands come right after
    block = re.match(r"```bash\n(.*?)```", paragraphs[1], re.S)
    for study in EXPECTED[path.name]:
        assert f"python -m cpd_sweep sweeps/{study}.toml" in block.group(1), study
    stated = 0
    for text in markdown_cells(nb):
        named = set(re.findall(r"sweeps/(\w+)\.toml", text)) & set(STUDIES)
        for seconds in re.findall(r"(\d+(?:\.\d+)?) s simulated", text):
            assert named, text
            for study in named:
                assert float(seconds) == solver(study)["t_end"], (study, text)
            stated += 1
        for seconds in re.findall(r"the last (\d+(?:\.\d+)?) s", text):
            for study in named:
                s = solver(study)
                assert float(seconds) == s["t_end"] - s["t_transient"], (study, text)
    assert stated >= len(EXPECTED[path.name])  # the first cell and one per study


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
