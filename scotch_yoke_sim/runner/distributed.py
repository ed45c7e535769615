"""A sweep beyond one machine: its variants in chunks, each chunk a task on a Dask cluster.

A task is a pure function of its chunk, `run_chunk(variants) -> rows` (variants in, table rows
out, no files written on the worker); the client gathers the rows, in the variants' order, and
writes the results. A worker that dies loses only the chunk it was running: Dask runs that task
again on another worker (`retries`), and every row says which chunk it came from and on which
worker it ran, so the table shows that no variant was lost or counted twice.

    rows = run_distributed(variants, workers=2)                      # a LocalCluster here
    rows = run_distributed(variants, scheduler="tcp://host:8786")     # an existing one

Pointing it at a cluster: start `dask scheduler` on one machine and `dask worker tcp://host:8786`
on each of the others (the same scotch-yoke-sim installed on all of them), then pass the
scheduler's address.

Dask is optional (the `dask` extra): it is imported only when a run on Dask is asked for, and
where it is not installed that run is refused with DaskMissing (an ImportError) naming the extra.
"""

from __future__ import annotations

import os
import socket
from dataclasses import replace
from typing import Any, Callable, Sequence

from .sweep import run_batch

DASK_EXTRA = "pip install 'scotch-yoke-sim[dask]'"
"""How to install what a run on Dask needs (dask and distributed)."""


class DaskMissing(ImportError):
    """A run on Dask (workers or a scheduler) was asked for, and Dask is not installed."""


def require_dask() -> Any:
    """The dask.distributed module, imported now; DaskMissing, naming the extra to install, when
    Dask (dask or distributed) is not installed."""
    try:
        import dask.distributed
    except ImportError as exc:
        raise DaskMissing(f"running on Dask (workers or a scheduler) needs dask and distributed, which are not "
                          f"installed ({exc}): install them with {DASK_EXTRA}", name=exc.name) from exc
    return dask.distributed


def chunks(items: Sequence[Any], size: int) -> list[list[Any]]:
    """`items` cut into consecutive chunks of at most `size` (>= 1)."""
    if size < 1:
        raise ValueError(f"chunk size = {size!r} is not allowed: must be at least 1")
    return [list(items[i:i + size]) for i in range(0, len(items), size)]


def _task(run_chunk: Callable[[list], list], chunk_id: int, chunk: list) -> list:
    """One chunk on a worker: its rows (tables.Row), each told where it ran (pure: nothing written)."""
    rows = run_chunk(chunk)
    if len(rows) != len(chunk):
        raise RuntimeError(f"chunk {chunk_id}: {len(rows)} rows for {len(chunk)} variants")
    where = f"{socket.gethostname()}:{os.getpid()}"
    return [replace(row, extra={**row.extra, "chunk": chunk_id, "worker": where}) for row in rows]


def run_distributed(variants: Sequence[Any], run_chunk: Callable[[list], list] | None = None, *, chunk_size: int = 64,
                    workers: int | None = None, scheduler: str | None = None, retries: int = 2,
                    on_chunk: Callable[[int, int], None] | None = None) -> list:
    """Rows (tables.Row) of every variant, in order, computed on a Dask cluster; `run_chunk`
    is the task body (default `batch_task`, the batched runner).

    `scheduler`: the address of a running scheduler (tcp://host:8786); `workers`: start a
    LocalCluster of that many worker processes (one thread each) on this machine for the call;
    one of the two is required (neither runs in this process). `on_chunk(done, total)` is called
    as chunks come back (progress). A chunk's task is retried `retries` times on failure (a dead
    worker included) before the call fails. DaskMissing (an ImportError) when Dask is not installed.
    """
    if (workers is None) == (scheduler is None):
        raise ValueError("give either workers (a LocalCluster on this machine) or scheduler (an address), not both")
    if workers is not None and workers < 1:
        raise ValueError(f"workers = {workers!r} is not allowed: must be at least 1")
    dd = require_dask()
    run_chunk = run_chunk or batch_task
    parts = chunks(variants, chunk_size)
    cluster = None
    if workers is not None:
        cluster = dd.LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None)
    try:
        with dd.Client(cluster if cluster is not None else scheduler) as client:
            futures = [client.submit(_task, run_chunk, k, part, retries=retries, pure=False, key=f"chunk-{k}")
                       for k, part in enumerate(parts)]
            results: dict[int, list] = {}
            for done, future in enumerate(dd.as_completed(futures), start=1):
                results[futures.index(future)] = future.result()
                if on_chunk is not None:
                    on_chunk(done, len(parts))
    finally:
        if cluster is not None:
            cluster.close()
    return [row for k in range(len(parts)) for row in results[k]]


def batch_task(variants: Sequence[tuple[str, Any]]) -> list[Any]:
    """The task body: a chunk of variants through the batched runner (scotch_yoke_sim.runner.sweep),
    on one thread (a worker process is one thread; the cluster gives the parallelism)."""

    return run_batch(variants, nthread=1)
