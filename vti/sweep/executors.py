"""The engines behind one interface: a serial executor, a local process pool, or a Dask cluster's executor.

Every worker process loads the compiled kernels once (`engine.warm_up`) and keeps them for all its batches.
A Dask `LocalCluster` binds 127.0.0.1 on ports the OS chooses, without a dashboard.
"""

from __future__ import annotations

import os
from concurrent.futures import ProcessPoolExecutor
from contextlib import contextmanager

from vti.model.errors import ParameterError

from .engine import BATCHES_IN_FLIGHT_PER_WORKER, SerialExecutor, warm_up


def default_workers() -> int:
    return os.cpu_count() or 1


@contextmanager
def open_executor(workers: int, dask: str | None = None, processes: bool = True):
    """Yield (executor, slots, description); `dask` is None, "local" or a scheduler address."""
    if dask is None:
        if workers == 1:
            yield SerialExecutor(), 1, "1 worker (this process)"
            return
        pool = ProcessPoolExecutor(max_workers=workers, initializer=warm_up)
        completed = False
        try:
            yield pool, workers * BATCHES_IN_FLIGHT_PER_WORKER, f"{workers} local worker processes"
            completed = True
        finally:  # an interrupted sweep does not wait for the batches still queued
            pool.shutdown(wait=completed, cancel_futures=not completed)
        return
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise ParameterError("--dask is invalid: expected the sweep extra, pip install 'vti-explorer[sweep]'") from None
    if dask == "local":
        import dask as dask_config

        network = {"host": "127.0.0.1", "scheduler_port": 0} if processes else {}  # threads talk in-process
        # Dask's workers start with MALLOC_TRIM_THRESHOLD_=65536: glibc then returns every freed block
        # above 64 kB to the system, and each run's result arrays come back as fresh pages to fault in
        # (the runs took 30 % longer than in local processes); and their statistical profiler samples
        # their threads every 10 ms, CPU taken from the runs for profiles nothing here reads
        environ = dict(dask_config.config.get("distributed.nanny.pre-spawn-environ", {}))
        environ.pop("MALLOC_TRIM_THRESHOLD_", None)
        with dask_config.config.set(
            {"distributed.worker.profile.enabled": False, "distributed.nanny.pre-spawn-environ": environ}
        ):
            cluster = LocalCluster(
                n_workers=workers, threads_per_worker=1, processes=processes, dashboard_address=None, **network
            )
        description = f"a Dask LocalCluster of {workers} workers"
    else:
        cluster = None
        description = f"the Dask scheduler at {dask}"
    try:
        client = Client(cluster if cluster is not None else dask, timeout="30s")
    except (OSError, TimeoutError) as error:
        if cluster is not None:
            cluster.close()
        raise ParameterError(f"--dask = {dask!r} is invalid: expected a reachable scheduler ({error})") from None
    try:
        try:
            client.run(warm_up)
        except Exception as error:  # e.g. workers without vti installed
            raise ParameterError(
                f"--dask = {dask!r} is invalid: expected workers that can import and run vti "
                f"({type(error).__name__}: {error})"
            ) from None
        slots = sum(client.nthreads().values())
        # pure=False: every batch is distinct, so Dask need not hash the tasks to deduplicate them
        yield client.get_executor(pure=False), max(1, slots) * BATCHES_IN_FLIGHT_PER_WORKER, description
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
