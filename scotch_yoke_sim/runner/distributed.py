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
scheduler's address, or a `dask.distributed.Client` of one's own (`client=`). Several sweeps may
share one cluster at once: each call submits its chunks under keys of its own
(`scotch-yoke-<call>-chunk-<k>`), so none gets another's rows. Before anything is submitted the
workers' versions are checked against this process's (Dask's own `get_versions(check=True)`,
then scotch-yoke-sim, MuJoCo and numpy: a worker of another version would compute other
numbers); a mismatch is a VersionMismatch naming the workers and versions. A LocalCluster
started here serves Dask's dashboard, whose address `log` is given.

Dask is optional (the `dask` extra): it is imported only when a run on Dask is asked for, and
where it is not installed that run is refused with DaskMissing (an ImportError) naming the extra.
"""

from __future__ import annotations

import ipaddress
import logging
import os
import socket
import urllib.parse
import uuid
from dataclasses import replace
from typing import Any, Callable, Sequence

import mujoco
import numpy as np

from .. import _version
from ..errors import DASK_EXTRA, Error
from .sweep import run_batch

class DaskMissing(Error, ImportError):
    """A run on Dask (workers or a scheduler) was asked for, and Dask is not installed."""


class VersionMismatch(Error, RuntimeError):
    """A worker runs other versions (of Dask, scotch-yoke-sim, MuJoCo or numpy) than this process."""


class SchedulerError(Error, ValueError):
    """A `--scheduler` address that cannot be used (malformed, not trusted, not answering)."""


def check_scheduler(address: str, trust: bool = False, timeout_s: float = 10.0) -> None:
    """Before anything runs: `address` is tcp://HOST:PORT, on this machine unless `trust`, and a
    Dask scheduler answers there within `timeout_s` [s]; SchedulerError saying which is not so.

    Why trust: Dask's client and scheduler exchange pickles, so a scheduler can run code in
    this process; one on another machine is used only when the user says it is theirs."""
    parts = urllib.parse.urlsplit(address)
    try:
        host, port = parts.hostname, parts.port
    except ValueError:  # a port that is not a number, or out of range
        host = port = None
    if parts.scheme != "tcp" or not host or port is None or parts.path not in ("", "/") or parts.query:
        raise SchedulerError(f"--scheduler {address!r} is not allowed: must be tcp://HOST:PORT (a `dask scheduler`'s "
                             "address, e.g. tcp://127.0.0.1:8786; tls:// and other schemes are not supported)")
    if not trust and not _on_this_machine(host):
        raise SchedulerError(f"--scheduler {address}: {host} is not this machine, and Dask's scheduler can run code "
                             "in this process (client and scheduler exchange pickles): give --trust-scheduler "
                             "(trust_scheduler=True in Python) if the cluster is yours")
    dd = require_dask()
    try:
        with dd.Client(address, timeout=timeout_s):
            pass
    except Exception as exc:  # nothing there (OSError, TimeoutError), or something that is not Dask
        # (seen: a server whose first bytes Dask read as a 3 EiB frame length: MemoryError)
        raise SchedulerError(f"--scheduler {address}: no Dask scheduler answered within {timeout_s:g} s "
                             f"({type(exc).__name__}: {str(exc)[:200]})") from None


def _on_this_machine(host: str) -> bool:
    """Whether every address `host` names is this machine's: loopback (127.0.0.0/8, ::1), or
    one of its interfaces' (a socket can be bound to it here)."""
    try:
        infos = socket.getaddrinfo(host, None, proto=socket.IPPROTO_TCP)
    except OSError:
        return False
    return bool(infos) and all(_is_local(family, str(info[0])) for family, _, _, _, info in infos)


def _is_local(family: int, ip: str) -> bool:
    if ipaddress.ip_address(ip).is_loopback:
        return True
    try:
        with socket.socket(family, socket.SOCK_STREAM) as probe:
            probe.bind((ip, 0))
    except OSError:
        return False
    return True


def versions() -> dict[str, str]:
    """The versions that decide a run's numbers here: scotch-yoke-sim, MuJoCo, numpy."""
    return {"scotch-yoke-sim": _version.__version__, "mujoco": mujoco.__version__, "numpy": np.__version__}


def check_versions(client: Any) -> None:
    """VersionMismatch unless every worker of `client` has this process's versions (Dask's own
    check first: `Client.get_versions(check=True)`)."""
    try:
        client.get_versions(check=True)
    except ValueError as exc:  # Dask's own mismatch (python, dask, distributed, msgpack, ...)
        raise VersionMismatch(" ".join(str(exc).split())) from None
    here = versions()
    other = {w: v for w, v in client.run(versions).items() if v != here}
    if other:
        said = "; ".join(f"{w}: {', '.join(f'{k} {v[k]}' for k in here if v.get(k) != here[k])}"
                         for w, v in sorted(other.items()))
        raise VersionMismatch(f"workers with other versions than this process's ({', '.join(f'{k} {v}' for k, v in here.items())}): "
                              f"{said}; install the same scotch-yoke-sim on every worker")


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
                    workers: int | None = None, scheduler: str | None = None, client: Any = None, retries: int = 2,
                    on_chunk: Callable[[int, int], None] | None = None,
                    log: Callable[[str], None] | None = None,
                    on_rows: Callable[[list], None] | None = None) -> list:
    """Rows (tables.Row) of every variant, in order, computed on a Dask cluster; `run_chunk`
    is the task body (default `batch_task`, the batched runner).

    `scheduler`: the address of a running scheduler (tcp://host:8786); `workers`: start a
    LocalCluster of that many worker processes (one thread each) on this machine for the call
    (its dashboard's address goes to `log`); `client`: a dask.distributed.Client of the caller's
    (left open). Exactly one of the three is required (none runs in this process).
    `on_chunk(done, total)` is called as chunks come back (progress), after `on_rows(rows)` with the
    chunk's rows (what a checkpoint keeps: runner.sweep_folder). A chunk's task is retried
    `retries` times on failure (a dead worker included) before the call fails. DaskMissing (an
    ImportError) when Dask is not installed; VersionMismatch when a worker's versions differ.
    """
    if sum(x is not None for x in (workers, scheduler, client)) != 1:
        raise ValueError("give one of workers (a LocalCluster on this machine), scheduler (an address) or client")
    if workers is not None and workers < 1:
        raise ValueError(f"workers = {workers!r} is not allowed: must be at least 1")
    dd = require_dask()
    run_chunk = run_chunk or batch_task
    parts = chunks(variants, chunk_size)
    cluster = None
    if workers is not None:
        # silence_logs: the workers' and scheduler's own log lines (a heartbeat to a scheduler that is
        # closing, cancelled tasks) would be printed into the command's output when a sweep is
        # interrupted; what goes wrong in a chunk reaches this process as the task's error
        cluster = dd.LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address="127.0.0.1:0",
                                  silence_logs=logging.CRITICAL)
    try:
        if client is not None:
            return _submit(dd, client, run_chunk, parts, retries, on_chunk, on_rows)
        with dd.Client(cluster if cluster is not None else scheduler) as own:
            if cluster is not None and log is not None:
                log(f"Dask LocalCluster of {workers} workers; its dashboard: {own.dashboard_link}")
            return _submit(dd, own, run_chunk, parts, retries, on_chunk, on_rows)
    finally:
        if cluster is not None:
            cluster.close()


def _submit(dd: Any, client: Any, run_chunk: Callable[[list], list], parts: list[list], retries: int,
            on_chunk: Callable[[int, int], None] | None, on_rows: Callable[[list], None] | None) -> list:
    """Every chunk a task under this call's own keys; the rows in the chunks' order."""
    check_versions(client)
    call = uuid.uuid4().hex[:12]  # one sweep's keys: two sweeps on one scheduler never share a task
    futures = [client.submit(_task, run_chunk, k, part, retries=retries, pure=False, key=f"scotch-yoke-{call}-chunk-{k}")
               for k, part in enumerate(parts)]
    results: dict[int, list] = {}
    for done, future in enumerate(dd.as_completed(futures), start=1):
        k = futures.index(future)
        results[k] = future.result()
        if on_rows is not None:
            on_rows(results[k])
        if on_chunk is not None:
            on_chunk(done, len(parts))
    return [row for k in range(len(parts)) for row in results[k]]


def batch_task(variants: Sequence[tuple[str, Any]]) -> list[Any]:
    """The task body: a chunk of variants through the batched runner (scotch_yoke_sim.runner.sweep),
    on one thread (a worker process is one thread; the cluster gives the parallelism)."""

    return run_batch(variants, nthread=1)
