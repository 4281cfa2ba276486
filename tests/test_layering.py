"""The package's layers, read from the imports themselves (every import statement, the ones
inside functions included), so that the day someone adds an upward import this test fails.

Layers, lowest first; a module may import its own layer and the ones below, with one
exception: the sweep layer reaches the model through ``cpd_sweep.model`` only, never the
kernels (``physics``, ``numerics``, ``kernels``) directly.
"""
import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "cpd_sweep"
LAYERS = (
    ("numerics", ("cpd_sweep.numerics",)),
    ("physics", ("cpd_sweep.physics",)),
    ("kernels", ("cpd_sweep.kernels",)),
    ("model", ("cpd_sweep.model",)),
    ("config and io", ("cpd_sweep.config", "cpd_sweep.io", "cpd_sweep.lock",
                       "cpd_sweep.calendar_time", "cpd_sweep.ncwrite")),
    ("sweep", ("cpd_sweep.sweep",)),
    ("study", ("cpd_sweep.study",)),
    ("interface", ("cpd_sweep.run", "cpd_sweep.cli", "cpd_sweep.__main__", "cpd_sweep")),
)
KERNEL_LAYERS = {"numerics", "physics", "kernels"}


def layer_of(module: str) -> int:
    """Index in LAYERS of a dotted module name (the longest matching prefix decides)."""
    best, best_len = None, -1
    for index, (_, prefixes) in enumerate(LAYERS):
        for prefix in prefixes:
            if (module == prefix or module.startswith(prefix + ".")) and len(prefix) > best_len:
                best, best_len = index, len(prefix)
    assert best is not None, f"{module} belongs to no layer: add it to LAYERS"
    return best


def module_name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def imported_modules(path: Path):
    """(line, dotted name) of every cpd_sweep module the file imports, wherever it imports it."""
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.startswith("cpd_sweep"):
                    yield node.lineno, alias.name
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0 \
                and node.module.startswith("cpd_sweep"):
            if node.module == "cpd_sweep":  # from cpd_sweep import kernels: the submodules
                for alias in node.names:
                    yield node.lineno, f"cpd_sweep.{alias.name}"
            else:
                yield node.lineno, node.module


MODULES = sorted(PACKAGE.rglob("*.py"))


def violations(path: Path) -> list[str]:
    me = module_name(path)
    mine = layer_of(me)
    found = []
    for line, target in imported_modules(path):
        theirs = layer_of(target)
        if theirs > mine:
            found.append(f"{path.name}:{line} ({LAYERS[mine][0]}) imports {target} "
                         f"({LAYERS[theirs][0]}, a higher layer)")
        elif LAYERS[mine][0] == "sweep" and LAYERS[theirs][0] in KERNEL_LAYERS:
            found.append(f"{path.name}:{line} (sweep) imports {target}: reach the kernels "
                         "through cpd_sweep.model")
        elif LAYERS[mine][0] == "numerics" and LAYERS[theirs][0] != "numerics":
            found.append(f"{path.name}:{line} (numerics) imports {target}: numerics is "
                         "physics-free")
    return found


@pytest.mark.parametrize("path", MODULES, ids=lambda p: module_name(p))
def test_imports_point_down_the_layers(path):
    assert violations(path) == []


def test_every_package_says_what_lives_there_and_what_it_may_import():
    for init in PACKAGE.rglob("__init__.py"):
        doc = ast.get_docstring(ast.parse(init.read_text())) or ""
        assert "import" in doc.lower() and len(doc.splitlines()) >= 2, init


def test_an_upward_import_is_caught(tmp_path):
    # the checker itself can fail: a model module importing the sweep layer
    fake = PACKAGE / "model" / "chain.py"
    text = "from cpd_sweep.sweep.engine import run_sweep\nimport cpd_sweep.study.paper\n"
    probe = tmp_path / "chain.py"
    probe.write_text(text)
    found = [f for _, f in imported_modules(probe)]
    assert found == ["cpd_sweep.sweep.engine", "cpd_sweep.study.paper"]
    assert all(layer_of(f) > layer_of(module_name(fake)) for f in found)
