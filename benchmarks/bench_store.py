"""Results stores: the zarr store's write per finished chunk against NetCDF's final write.

    python benchmarks/bench_store.py [--quick] [--fig11-t-end 60] [--scheduler threads]

Two sweeps, each run twice in this process (``engine.execute``), once to ``.nc`` and once to
``.zarr``:

* ``fig11``: ``sweeps/fig11.toml`` (15 points, 81-node string) with ``solver.t_end`` shortened
  to ``--fig11-t-end`` (the last half analysed);
* ``grid1e4``: a 100 x 100 grid (10^4 points) of short runs (11-node string, 0.2 s simulated).

Reported: the zarr store's live writes (count, points per write, median and total seconds;
they run in a background thread, beside the compute), its allocation and final write (the
``setup`` and ``write`` phases), the NetCDF final write, the total wall time of each run, and
the time from the call to the first point that a plain ``xr.open_zarr`` shows as ok (polled
every 20 ms from another thread), with the two times before it: the first task's points
reaching the driver (``first_result_s``: start-up plus one task) and their region write
ending (``first_written_s``). Prints a markdown table and writes JSON to
benchmarks/results/ (git-ignored).
"""
from __future__ import annotations

import argparse
import json
import re
import statistics
import sys
import tempfile
import threading
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
GRID_1E4 = """
[sweep]
name = "grid1e4"
description = "10^4 short runs (benchmark)"
preset = "hard"
[params]
element_length = 200.0
initial_bit_rotary_speed_perturbation = 0.5
[axes]
axial_impact_amplitude = {{start = 0.0, stop = 5e3, num = {n}}}
torsional_impact_amplitude = {{start = 0.0, stop = 1000.0, num = {n}}}
[solver]
dt = 2e-4
t_end = 0.2
t_transient = 0.1
"""


def fig11_text(t_end: float) -> str:
    text = (ROOT / "sweeps" / "fig11.toml").read_text()
    text = re.sub(r"(?m)^t_end = .*$", f"t_end = {t_end}", text)
    return re.sub(r"(?m)^t_transient = .*$", f"t_transient = {t_end / 2}", text)


def first_visible(out: Path, t0: float, stop: threading.Event, found: list) -> None:
    """Poll ``xr.open_zarr(out)`` until a point reads ok; append the delay after ``t0``."""
    import xarray as xr
    while not stop.is_set():
        try:
            with xr.open_zarr(out) as ds:
                if (ds.status.values == 0).any():
                    found.append(time.perf_counter() - t0)
                    return
        except Exception:  # noqa: BLE001 (not allocated yet, or being swapped in)
            pass
        time.sleep(0.02)


def measure(name: str, text: str, scheduler: str, folder: Path) -> dict:
    from cpd_sweep.sweep.engine import execute
    from cpd_sweep.sweep.sweepfile import parse_sweep
    sweep = parse_sweep(text, f"{name}.toml", max_points=10**6)
    row = {"sweep": name, "points": sweep.grid.size}
    nc = execute(sweep, folder / f"{name}.nc", scheduler=scheduler, quiet=True)
    row.update(nc_write_s=nc.timings["write"], nc_total_s=nc.timings["total"],
               nc_bytes=(folder / f"{name}.nc").stat().st_size)
    out, stop, found = folder / f"{name}.zarr", threading.Event(), []
    t0 = time.perf_counter()
    poll = threading.Thread(target=first_visible, args=(out, t0, stop, found), daemon=True)
    poll.start()
    z = execute(sweep, out, scheduler=scheduler, quiet=True)
    stop.set()
    poll.join()
    writes = z.timings["live_writes"]
    row.update(
        zarr_setup_s=z.timings["setup"], zarr_final_write_s=z.timings["write"],
        zarr_total_s=z.timings["total"], chunk_size=z.timings["chunk_size"],
        live_writes=len(writes),
        points_per_write=statistics.median([w[0] for w in writes]) if writes else 0,
        live_write_median_s=statistics.median([w[1] for w in writes]) if writes else 0.0,
        live_write_total_s=sum(w[1] for w in writes),
        first_result_s=(z.timings["live_first_queued"] or t0) - t0,
        first_written_s=writes[0][2] - t0 if writes else float("nan"),
        first_ok_visible_s=found[0] if found else float("nan"),
        zarr_bytes=sum(p.stat().st_size for p in out.rglob("*") if p.is_file()))
    return row


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fig11 at 10 s, a 30 x 30 grid")
    ap.add_argument("--fig11-t-end", type=float, default=60.0)
    ap.add_argument("--scheduler", default="threads")
    args = ap.parse_args(argv)
    t_end, n = (10.0, 30) if args.quick else (args.fig11_t_end, 100)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for name, text in (("fig11", fig11_text(t_end)), ("grid1e4", GRID_1E4.format(n=n))):
            rows.append(measure(name, text, args.scheduler, Path(tmp)))
            print(json.dumps(rows[-1]), file=sys.stderr)
    keys = list(rows[0])
    print("| " + " | ".join(keys) + " |\n|" + "---|" * len(keys))
    for r in rows:
        print("| " + " | ".join(f"{v:.3g}" if isinstance(v, float) else str(v)
                                for v in r.values()) + " |")
    results = ROOT / "benchmarks" / "results"
    results.mkdir(exist_ok=True)
    stamp = time.strftime("%Y%m%d-%H%M%S")
    (results / f"store-{stamp}.json").write_text(json.dumps(
        {"args": vars(args), "fig11_t_end": t_end, "rows": rows}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
