"""The campaign case of ``lvhinf bench``: the same campaign in this process
and on a 2-worker Dask LocalCluster, the Dask overhead, and the projected
wall time of a million flights."""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

__all__ = ["run_campaign_benchmark"]


def _kernel_alone(n: int) -> float:
    """Wall seconds of n flights of the campaign's law on its step and span through simulate alone."""
    import numpy as np

    from lvhinf.sim import SimulationConfig, simulate
    from lvhinf.studies.laws import built_in_law
    from lvhinf.vehicle.disturbances import PaperDisturbance
    from lvhinf.vehicle.reference import reference_vehicle

    table = reference_vehicle()
    law = built_in_law("ltv", table)[0]
    config = SimulationConfig(record_flights=0)
    scale = np.ones((n, 2))
    start = time.perf_counter()
    simulate(table, law, disturbance=PaperDisturbance(), disturbance_scale=scale, config=config)
    return time.perf_counter() - start


def run_campaign_benchmark(*, quick: bool = False) -> dict:
    from lvhinf.studies.campaign import CampaignSpec, fly_chunk, run_campaign

    n, chunk = (128, 32) if quick else (1024, 128)
    spec = CampaignSpec(controller="ltv", n=n, seed=0, chunk=chunk)
    fly_chunk(spec.to_json(), 0, 1)  # the vehicle, the law and the kernel loaded before timing
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        run_campaign(spec, Path(tmp) / "local")
        local_s = time.perf_counter() - start
        kernel_s = _kernel_alone(n)
        start = time.perf_counter()
        from distributed import Client, LocalCluster

        cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None)
        client = Client(cluster)
        client.run(fly_chunk, spec.to_json(), 0, 1, single_thread=True)  # warm each worker (imports, cache)
        startup_s = time.perf_counter() - start
        address = cluster.scheduler_address
        start = time.perf_counter()
        run_campaign(spec, Path(tmp) / "dask", scheduler=address)
        dask_s = time.perf_counter() - start
        client.close()
        cluster.close()
    return {
        "campaign_flights": n,
        "campaign_chunk": chunk,
        "in_process_flights_per_s": n / local_s,
        # The campaign's in-process rate over the kernel's on as many flights
        # of the same law, step and span with one common disturbance (no
        # per-flight sampling, winds, turbulence or storage).
        "kernel_alone_flights_per_s": n / kernel_s,
        "campaign_vs_kernel": kernel_s / local_s,
        "dask_2_workers_flights_per_s": n / dask_s,
        "dask_overhead": dask_s / local_s - 1.0,
        "dask_cluster_startup_s": startup_s,
        "projected_million_flights_h": 1e6 / max(n / local_s, n / dask_s) / 3600.0,
    }
