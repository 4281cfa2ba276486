"""Small versions of the paper's parameter studies (sweeps/fig11-15.toml) for the trend
regression test (tests/study/test_paper_trends.py): the same preset, parameters and solver, fewer
axis values. Regenerate the golden results after an intended change of the physics with

    python tests/golden/small_studies.py        # rewrites tests/golden/<study>_small.nc

and say in the commit why the numbers moved.
"""
from __future__ import annotations

import sys
import tempfile
import tomllib
from pathlib import Path

from cpd_sweep.study.calibrate import toml_value

ROOT = Path(__file__).resolve().parents[2]
GOLDEN = Path(__file__).resolve().parent
FA, FT = "axial_impact_amplitude", "torsional_impact_amplitude"
#: the summaries kept in the golden files and compared by the test
COMPARED = ("Sa", "S1", "S2", "bit_speed_max_rpm", "bit_speed_min_rpm", "rop", "wob_mean",
            "tob_mean", "status")

#: study -> the axis values kept (other axes, e.g. the none/CPD label axis, stay whole)
SMALL_AXES = {
    "fig11": {FA: [0.0, 5e3, 10e3], FT: [0.0, 1000.0]},
    "fig12": {FT: [0.0, 500.0, 1000.0], FA: [0.0, 10e3]},
    "fig13": {"impact_frequency": [10.0, 20.0, 40.0]},
    "fig14": {"intrinsic_specific_energy": [100e6, 120e6, 140e6]},
    "fig15": {"pipe_length": [800.0, 1800.0, 2800.0]},
}


def _tables(doc: dict, prefix: str = "") -> list[str]:
    """TOML text of a parsed document (tables of tables; values as above)."""
    lines, subtables = [], []
    for k, v in doc.items():
        (subtables if isinstance(v, dict) and not prefix.startswith("axes.") and
         not (prefix == "output." and k == "reference") else lines).append((k, v))
    out = ([f"[{prefix[:-1]}]"] if prefix and lines else []) + \
        [f"{k} = {toml_value(v)}" for k, v in lines]
    for k, v in subtables:
        out += _tables(v, f"{prefix}{k}.")
    return out


def small_sweep_text(study: str) -> str:
    """The sweep file of ``study`` with the axes cut to SMALL_AXES[study]."""
    doc = tomllib.loads((ROOT / "sweeps" / f"{study}.toml").read_text())
    for name, values in SMALL_AXES[study].items():
        spec = doc["axes"][name]
        doc["axes"][name] = ({"values": values, **({"tie": spec["tie"]} if "tie" in spec else {})}
                             if isinstance(spec, dict) else values)
    doc["sweep"]["name"] = study  # paper.compare finds the claims by the sweep name
    return "\n".join(_tables(doc)) + "\n"


def run_small(study: str, out: Path, scheduler: str | None = None):
    """Run the small study into ``out``; returns the Dataset."""
    from cpd_sweep.sweep.engine import execute
    from cpd_sweep.sweep.sweepfile import parse_sweep
    sweep = parse_sweep(small_sweep_text(study), path=f"sweeps/{study}.toml (small)")
    return execute(sweep, out, scheduler=scheduler, quiet=True).dataset


if __name__ == "__main__":
    for name in sys.argv[1:] or SMALL_AXES:
        with tempfile.TemporaryDirectory() as tmp:
            ds = run_small(name, Path(tmp) / f"{name}.nc")[list(COMPARED)]
            ds.attrs = {"source": "python tests/golden/small_studies.py", "study": name}
            ds.to_netcdf(GOLDEN / f"{name}_small.nc")
        print(f"-> {GOLDEN / f'{name}_small.nc'}")
