"""The numba disk cache can never run stale physics (the kernel inlines other modules)."""
import math
import os
import shutil
import subprocess
import sys
from pathlib import Path

import cpd_sweep
from cpd_sweep.model.params import make_params
from cpd_sweep.numerics import kernel_cache

PACKAGE = Path(cpd_sweep.__file__).resolve().parent

# torque on bit at t = 0 of a 10 ms run of the default parameters, in a fresh process
TOB_AT_0 = """
from cpd_sweep.model.solver import Output, Solver
from cpd_sweep.model.point import run_point
from cpd_sweep.model.params import make_params
from cpd_sweep.physics.layout import TRACE_NAMES
r = run_point(make_params({}), Solver(t_end=0.01), Output(stride=1))
print(repr(float(r.traces[TRACE_NAMES.index("torque_on_bit"), 0])))
"""


def _tob_at_0(src: Path, cache_root: Path) -> float:
    env = dict(os.environ, PYTHONPATH=str(src), NUMBA_CACHE_DIR=str(cache_root))
    out = subprocess.run([sys.executable, "-c", TOB_AT_0], cwd=src, env=env,
                         capture_output=True, text=True, check=True)
    return float(out.stdout.strip().splitlines()[-1])


def _steady_tob_parts(p):
    """(cutting, friction) torque [N m] of the steady state, by hand (Eq. 11, both H = 1)."""
    d = p.feed_velocity * 2 * math.pi / (p.blade_count * p.rotary_speed)
    a = p.bit_radius
    cutting = 0.5 * p.intrinsic_specific_energy * a ** 2 * p.blade_count * d
    friction = 0.5 * p.friction_coefficient * p.bit_geometry_factor * a ** 2 \
        * p.contact_stress * p.wear_flat_length
    return cutting, friction


def test_an_edited_physics_file_is_compiled_afresh(tmp_path):
    """Edit a copied package's bit-rock law between two runs sharing one cache root: the second
    run must use the new law (numba alone would load the old ``integrate``: issue 16)."""
    src = tmp_path / "src"
    shutil.copytree(PACKAGE, src / "cpd_sweep", ignore=shutil.ignore_patterns("__pycache__"))
    cache = tmp_path / "cache"
    cutting, friction = _steady_tob_parts(make_params({}))
    assert math.isclose(_tob_at_0(src, cache), cutting + friction, rel_tol=1e-9)

    law = src / "cpd_sweep" / "physics" / "bit_rock.py"
    text = law.read_text()
    assert text.count("cutting + 0.5 * mu") == 1
    law.write_text(text.replace("cutting + 0.5 * mu", "cutting - 0.5 * mu"))  # friction sign
    assert math.isclose(_tob_at_0(src, cache), cutting - friction, rel_tol=1e-9)


def test_kernel_sources_are_found_not_listed():
    """Every module with njit code and what it imports (the layout constants) is hashed."""
    names = {p.relative_to(PACKAGE).as_posix() for p in kernel_cache.kernel_sources()}
    assert {"kernels.py", "numerics/jit.py", "numerics/kernel_cache.py", "numerics/rk4.py",
            "numerics/history.py", "numerics/accumulate.py", "physics/rhs.py",
            "physics/bit_rock.py", "physics/impact.py", "physics/layout.py"} <= names
    assert "cli.py" not in names and "sweep.py" not in names  # an I/O edit keeps the cache


def test_cache_folder_follows_numba_cache_dir(tmp_path):
    folder = kernel_cache.kernel_cache_dir(str(tmp_path))
    assert folder.parent == tmp_path / "cpd_sweep"
    assert folder.name == f"kernels-{kernel_cache.sources_digest()}"
    assert kernel_cache.kernel_cache_dir("").parent == kernel_cache.user_cache_root()


def test_discovery_follows_relative_imports_into_any_folder(tmp_path):
    """A reorganised package: kernel modules in new folders, relative imports, a constants
    module without numba; the I/O module and the package's __init__ stay out."""
    files = {"__init__.py": "from pkg import io\n", "io.py": "import json\n",
             "core/__init__.py": "", "core/consts.py": "G = 9.81\n",
             "core/law.py": "from .consts import G\nfrom ..tools.jit import jit\n",
             "tools/__init__.py": "", "tools/jit.py": "import numba\n"}
    for name, text in files.items():
        (tmp_path / "pkg" / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / "pkg" / name).write_text(text)
    found = {p.relative_to(tmp_path / "pkg").as_posix()
             for p in kernel_cache.kernel_sources(tmp_path / "pkg")}
    assert found == {"core/law.py", "core/consts.py", "tools/jit.py"}
