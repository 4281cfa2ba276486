"""``compare`` and ``plot`` open zarr stores as they open NetCDF files (one loader,
``cpd_sweep.io.open_results``): the same claims table from ``fig11.zarr`` as from
``fig11.nc``, and the same figure from a tiny sweep written both ways."""
import numpy as np
import pytest

pytest.importorskip("matplotlib")
from test_paper_claims import fig11_like  # noqa: E402

from cpd_sweep.cli import main  # noqa: E402
from cpd_sweep.io import open_results, write_zarr  # noqa: E402
from cpd_sweep.model.solver import Solver  # noqa: E402
from cpd_sweep.study import paper  # noqa: E402
from cpd_sweep.sweep.api import run_grid  # noqa: E402

#: three points of 0.3 s with traces (a one-axis sweep: a trace figure)
TINY = dict(axes={"axial_impact_amplitude": [0.0, 5e3, 1e4]},
            params={"element_length": 200.0, "initial_bit_rotary_speed_perturbation": 0.5},
            preset="hard", solver=Solver(dt=2e-4, t_end=0.3, t_transient=0.1),
            output={"traces": ["bit_rotary_speed", "weight_on_bit"], "stride": 25},
            scheduler="synchronous", name="tiny")


def s1(a, t):  # S1 falls, then rises along Fa at Ft = 0.5 kN m, falls at 1, rises at 0
    return {0.0: 0.3 + 0.05 * a, 0.5: 0.1 + 0.01 * (a - 5) ** 2, 1.0: 0.3 - 0.02 * a}[t]


def test_compare_reads_a_zarr_store_as_a_netcdf_file(tmp_path):
    nc, store = tmp_path / "nc", tmp_path / "zarr"
    nc.mkdir(), store.mkdir()
    ds = fig11_like(s1)
    ds.to_netcdf(nc / "fig11.nc")
    write_zarr(ds, store / "fig11.zarr")  # as the sweep writes its store
    tables = []
    for folder in (nc, store):
        out = tmp_path / f"{folder.name}.md"
        assert main(["compare", str(folder), "-o", str(out)]) == 0
        tables.append(out.read_text())
    assert tables[0] == tables[1]
    fig11 = [line for line in tables[1].splitlines() if "fig11.toml" in line]
    assert fig11 and all("not run" not in line for line in fig11)
    rows = paper.report(nc, others=(store,))  # the store as the other setting: all robust
    assert all(r.robust == "robust" for r in rows if r.claim.study == "fig11")


def test_plot_draws_a_zarr_store_as_its_netcdf_file(tmp_path):
    from matplotlib.image import imread
    pngs = []
    for suffix in (".nc", ".zarr"):
        result = tmp_path / f"tiny{suffix}"
        run_grid(**TINY, out=result, quiet=True)
        pngs.append(tmp_path / f"tiny_{suffix[1:]}.png")
        assert main(["plot", str(result), "-o", str(pngs[-1])]) == 0
    assert np.array_equal(imread(pngs[0]), imread(pngs[1]))
    with open_results(tmp_path / "tiny.zarr", lazy=True) as ds:  # opened, not loaded
        assert ds.status.shape == (3,) and (ds.status.values == 0).all()
