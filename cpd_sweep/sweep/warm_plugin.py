"""The kernels' warm-up on every worker of a distributed cluster, as a dask ``WorkerPlugin``
(its own module: importing ``distributed`` costs about a second, paid only by distributed
runs)."""
from __future__ import annotations

import asyncio

from distributed.diagnostics.plugin import WorkerPlugin

from cpd_sweep.sweep.tasks import warm_up


class WarmUp(WorkerPlugin):
    """Warm-up of every worker, the ones that join later included (adaptive clusters,
    dask-jobqueue): ``setup`` runs :func:`~cpd_sweep.sweep.tasks.warm_up` (in a thread, so the
    worker keeps answering its scheduler) when the plugin is registered and when a worker
    joins, before it takes tasks. The seconds taken stay on the worker as
    ``cpd_sweep_warm_up_s``."""

    name = "cpd_sweep-warm-up"

    async def setup(self, worker):
        seconds = await asyncio.get_running_loop().run_in_executor(None, warm_up)
        worker.cpd_sweep_warm_up_s = seconds
