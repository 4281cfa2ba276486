"""Sweeps on an existing dask cluster: `dask scheduler` and `dask worker` processes started here
on 127.0.0.1 (free ports, cleaned up). The numbers equal the local run's, the chunks follow the
cluster's real size (not `workers=`), every worker warms up by the WorkerPlugin, one that joins
later too, and two local clusters at once each print their own dashboard link, no port
warning."""
import os
import signal
import socket
import subprocess
import sys
import time
import warnings
from pathlib import Path

import pytest
import xarray as xr
from test_grid_api import TINY_ARGS

from cpd_sweep.sweep.api import run_grid
from cpd_sweep.sweep.schedule import scheduler_client
from cpd_sweep.sweep.sweepfile import Compute

ROOT = Path(__file__).resolve().parents[2]
DASK = str(Path(sys.executable).parent / "dask")


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def start(*args, cwd):
    env = dict(os.environ, PYTHONPATH=str(ROOT))  # the workers import this checkout
    return subprocess.Popen([DASK, *args], cwd=cwd, env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)


def stop(proc):
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGTERM)
        try:
            proc.wait(timeout=15)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()


def wait_for_workers(address, n, timeout=90):
    from distributed import Client
    with Client(address, timeout=timeout) as client:
        client.wait_for_workers(n, timeout=timeout)


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("cluster")
    address = f"tcp://127.0.0.1:{free_port()}"
    procs = [start("scheduler", "--host", "127.0.0.1", "--port", address.rsplit(":", 1)[1],
                   "--dashboard-address", "127.0.0.1:0", cwd=tmp)]
    try:
        procs.append(start("worker", address, "--nworkers", "2", "--nthreads", "1",
                           "--host", "127.0.0.1", "--no-dashboard", "--local-directory",
                           str(tmp), cwd=tmp))
        wait_for_workers(address, 2)
        yield address, tmp, procs
    finally:
        for proc in reversed(procs):
            stop(proc)


def test_a_cluster_by_address_gives_the_local_numbers_and_chunks_by_its_size(cluster):
    address, _, _ = cluster
    local = run_grid(**TINY_ARGS, quiet=True)  # synchronous
    remote = run_grid(**dict(TINY_ARGS, scheduler=address), workers=7, quiet=True)
    xr.testing.assert_identical(remote.drop_attrs(deep=False), local.drop_attrs(deep=False))
    # 4 points on the cluster's 2 threads: 2 per task, whatever workers= says (7: 1 per task)
    assert f"({address}, 2 workers, chunk_size 2)" in remote.attrs["history"]


def test_every_worker_warms_up_by_the_plugin_one_that_joins_later_too(cluster):
    address, tmp, procs = cluster
    with scheduler_client(Compute(address)) as client:
        warmed = client.run(lambda dask_worker: dask_worker.cpd_sweep_warm_up_s)
        assert len(warmed) == 2 and all(s > 0 for s in warmed.values())
        procs.append(start("worker", address, "--nthreads", "1", "--name", "late", "--host",
                           "127.0.0.1", "--no-dashboard", "--local-directory", str(tmp),
                           cwd=tmp))
        client.wait_for_workers(3, timeout=90)
        deadline = time.monotonic() + 60  # the late worker's warm-up runs as it registers
        while time.monotonic() < deadline:
            warmed = client.run(lambda dask_worker: getattr(dask_worker,
                                                            "cpd_sweep_warm_up_s", None))
            if len(warmed) == 3 and None not in warmed.values():
                break
            time.sleep(0.5)
        assert len(warmed) == 3 and all(s is not None and s > 0 for s in warmed.values())
    stop(procs.pop())


def test_two_local_clusters_at_once_each_print_their_dashboard(capfd):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        with scheduler_client(Compute("distributed", workers=1), warm=False, quiet=False), \
                scheduler_client(Compute("distributed", workers=1), warm=False, quiet=False):
            pass
    err = capfd.readouterr().err
    links = [line for line in err.splitlines() if line.startswith("dask dashboard: http")]
    assert len(links) == 2 and links[0] != links[1], err
    assert "already in use" not in err
    assert not [w for w in caught if "already in use" in str(w.message)]
