"""Where numba caches the compiled kernels: a folder named by a hash of every kernel source.

Numba checks a cache entry only against the cached function's own file (its modification time
and size), but ``kernels.integrate`` inlines functions of other modules and freezes module
constants (``physics.layout``) into its machine code: after an edit to ``physics/bit_rock.py``
numba would load the previous ``integrate`` from disk and run the old law. With the folder
named by a hash of all the sources the kernels are compiled from, any edit (a ``git pull`` on
an editable install included) starts a fresh folder instead.

The sources are discovered, not listed: every module of the package that imports numba or a
``*jit*`` decorator, plus every package module those import, transitively (so the constants of
``physics.layout`` count), wherever a reorganisation puts them. Folders of earlier sources stay behind (a few MB each); delete them
at will.
"""
from __future__ import annotations

import ast
import hashlib
import os
import sys
from pathlib import Path

PACKAGE_DIR = Path(__file__).resolve().parent.parent
PACKAGE = PACKAGE_DIR.name


def _module_file(module: str, package_dir: Path) -> Path | None:
    """The .py file of dotted in-package ``module`` (a package's __init__), None if not one."""
    parts = module.split(".")
    if parts[0] != package_dir.name:
        return None
    base = package_dir.joinpath(*parts[1:])
    for candidate in (base.with_suffix(".py"), base / "__init__.py"):
        if candidate.is_file():
            return candidate
    return None


def _imports(path: Path, package_dir: Path) -> tuple[set[str], bool]:
    """(dotted modules ``path`` imports, whether it imports numba or a ``*jit*`` decorator)."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    # the package this module's relative imports start from
    package = [package_dir.name, *path.relative_to(package_dir).parent.parts]
    modules, jit = set(), False
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
            modules.update(names)
            jit |= any(name.split(".")[0] == "numba" for name in names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:  # relative: resolve against this module's package
                base = package[:len(package) - node.level + 1]
                module = ".".join(base + ([node.module] if node.module else []))
            else:
                module = node.module or ""
            modules.add(module)
            modules.update(f"{module}.{alias.name}" for alias in node.names)  # submodules
            jit |= module.split(".")[0] == "numba" \
                or any("jit" in alias.name for alias in node.names)
    return modules, jit


def kernel_sources(package_dir: Path = PACKAGE_DIR) -> list[Path]:
    """The package's .py files the compiled kernels are built from (sorted)."""
    parsed = {}

    def imports(path):
        if path not in parsed:
            parsed[path] = _imports(path, package_dir)
        return parsed[path]

    # parse only the files that can be seeds (text test first: parsing every file is slow)
    todo = [path for path in package_dir.rglob("*.py")
            if any(word in path.read_text(encoding="utf-8") for word in ("numba", "jit"))
            and imports(path)[1]]
    found = set()
    while todo:
        path = todo.pop()
        if path in found:
            continue
        found.add(path)
        for module in imports(path)[0]:
            target = _module_file(module, package_dir)
            if target is not None:
                todo.append(target)
    return sorted(found)


def sources_digest(package_dir: Path = PACKAGE_DIR) -> str:
    """sha256 (hex, 16 digits) over the kernel sources' paths and contents."""
    digest = hashlib.sha256()
    for path in kernel_sources(package_dir):
        digest.update(path.relative_to(package_dir).as_posix().encode() + b"\0")
        digest.update(path.read_bytes() + b"\0")
    return digest.hexdigest()[:16]


def user_cache_root() -> Path:
    """This user's cache folder for the package (XDG / macOS / Windows convention)."""
    if sys.platform == "win32":
        base = os.environ.get("LOCALAPPDATA") or Path.home() / "AppData" / "Local"
    elif sys.platform == "darwin":
        base = Path.home() / "Library" / "Caches"
    else:
        base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / PACKAGE / "numba"


def kernel_cache_dir(numba_cache_dir: str = "") -> Path:
    """The folder for this package's compiled kernels: ``<root>/kernels-<sources digest>``, the
    root being ``numba_cache_dir/<package>`` when the user set one (``NUMBA_CACHE_DIR``),
    else :func:`user_cache_root`."""
    root = Path(numba_cache_dir) / PACKAGE if numba_cache_dir else user_cache_root()
    return root / f"kernels-{sources_digest()}"
