"""A sweep on a real Dask LocalCluster of two worker processes: the same rows as run here, every
variant once, and a worker killed midway loses only its chunk, which runs again elsewhere."""

import os
import signal
import threading
import time

import pytest

from scotch_yoke_sim.runner.distributed import chunks, run_distributed
from scotch_yoke_sim.runner.sweep import run_batch
from scotch_yoke_sim.config.scenario import from_dict

pytestmark = pytest.mark.slow


def variants(n=4, duration=0.6):
    raw = {"scenario": {"name": "dist", "kind": "closed-loop"},
           "run": {"duration": duration, "friction_start": 0.2, "record_rate_hz": False},
           "controller": {"T_P": 0.1, "T_R": 0.1},
           "sweep": {"field": "params.yoke_mass", "values": [4.0 + 0.5 * k for k in range(n)]}}
    return from_dict(raw).variants()


def test_chunks_cover_every_item_once():
    assert chunks(list(range(7)), 3) == [[0, 1, 2], [3, 4, 5], [6]]
    with pytest.raises(ValueError, match="chunk size"):
        chunks([1], 0)


def test_a_local_cluster_gives_the_same_table_as_this_process():
    vs = variants()
    here = run_batch(vs, nthread=1)
    rows = run_distributed(vs, chunk_size=1, workers=2)  # the batched runner on each worker
    assert [r.name for r in rows] == [name for name, _ in vs]  # in order, each once
    assert [r.figures for r in rows] == [r.figures for r in here]  # bit for bit
    assert len({r.extra["worker"] for r in rows}) == 2  # both worker processes took chunks
    assert sorted(r.extra["chunk"] for r in rows) == list(range(len(vs)))
    with pytest.raises(ValueError, match="either workers"):
        run_distributed(vs, workers=2, scheduler="tcp://127.0.0.1:1")


def test_a_killed_worker_loses_only_its_chunk():
    """Kill the worker process that holds a running task (SIGKILL, as the OOM killer would);
    its chunk is retried on a worker that lives, and the table still has every variant once."""
    from dask.distributed import Client, LocalCluster

    vs = variants(n=4, duration=1.5)
    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None)
    killed = []

    def killer():
        with Client(cluster.scheduler_address, timeout=60) as watcher:
            deadline = time.monotonic() + 120
            while time.monotonic() < deadline and not killed:
                busy = {w: tasks for w, tasks in watcher.processing().items() if tasks}
                if busy:
                    addr = next(iter(busy))
                    pid = watcher.run(os.getpid, workers=[addr])[addr]
                    os.kill(pid, signal.SIGKILL)
                    killed.append(pid)
                    return
                time.sleep(0.05)  # polling the scheduler's state, not waiting for a fixed time

    try:
        t = threading.Thread(target=killer)
        t.start()
        rows = run_distributed(vs, chunk_size=1, scheduler=cluster.scheduler_address, retries=3)
        t.join()
    finally:
        cluster.close()
    assert killed, "no worker was seen running a task"
    assert [r.name for r in rows] == [name for name, _ in vs]
    assert all(r.complete and r.verdict != "incomplete" for r in rows)
    assert all(not r.extra["worker"].endswith(f":{killed[0]}") for r in rows)  # nothing came back from the dead one
