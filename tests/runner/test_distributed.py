"""A sweep on a real Dask LocalCluster of two worker processes: the same rows as run here, every
variant once, and a worker killed midway loses only its chunk, which runs again elsewhere; on a
real `dask scheduler` with two `dask worker` processes, two sweeps at once each get their own
rows and a worker SIGKILLed under the command loses nothing; workers of other versions are
refused before anything is submitted, and so are scheduler addresses that are malformed, on
another machine without --trust-scheduler, or not answering."""

import json
import os
import signal
import subprocess
import sys
import threading
import time

import pytest

from scotch_yoke_sim.runner import distributed
from scotch_yoke_sim.runner.distributed import VersionMismatch, chunks, run_distributed
from scotch_yoke_sim.runner.sweep import run_batch
from scotch_yoke_sim.config.scenario import from_dict

pytestmark = pytest.mark.slow


def variants(n=4, duration=0.6, mass0=4.0):
    raw = {"scenario": {"name": "dist", "kind": "closed-loop"},
           "run": {"duration": duration, "friction_start": 0.2, "record_rate_hz": False},
           "controller": {"T_P": 0.1, "T_R": 0.1},
           "sweep": {"field": "params.yoke_mass", "values": [mass0 + 0.5 * k for k in range(n)]}}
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
    with pytest.raises(ValueError, match="give one of workers"):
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


def _wait_for(path, proc, what, timeout=120.0):
    deadline = time.monotonic() + timeout
    while not path.exists() or not path.read_text().strip():
        assert proc.poll() is None, f"{what} exited: {proc.stderr.read() if proc.stderr else ''}"
        assert time.monotonic() < deadline, f"{what} did not start"
        time.sleep(0.05)  # polling for the file the process writes, not waiting a fixed time


@pytest.fixture
def real_cluster(tmp_path):
    """A real `dask scheduler` and two `dask worker` processes (each with its nanny); the
    scheduler's address."""
    from dask.distributed import Client

    file = tmp_path / "scheduler.json"
    dask_cli = [sys.executable, "-m", "distributed.cli.dask_scheduler"]
    procs = [subprocess.Popen([*dask_cli, "--scheduler-file", str(file), "--port", "0", "--dashboard-address", ":0"],
                              stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)]
    try:
        _wait_for(file, procs[0], "dask scheduler")
        address = json.loads(file.read_text())["address"]
        for _ in range(2):
            procs.append(subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_worker", address, "--nthreads", "1",
                                           "--no-dashboard"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        with Client(address, timeout=60) as c:
            c.wait_for_workers(2, timeout=120)
        yield address
    finally:
        for p in procs:
            p.terminate()
        for p in procs:
            p.wait(timeout=60)


def test_two_sweeps_at_once_on_one_scheduler_each_get_their_own_rows(real_cluster):
    """Two sweeps submitted at the same time by two clients to one real scheduler (their chunks
    have the same numbers: chunk-0, chunk-1, ...)."""
    a, b = variants(n=3, duration=0.3, mass0=4.0), variants(n=3, duration=0.3, mass0=7.0)
    got: dict[str, list] = {}
    threads = [threading.Thread(target=lambda k, vs: got.__setitem__(k, run_distributed(vs, chunk_size=1, scheduler=real_cluster)),
                                args=(k, vs)) for k, vs in (("a", a), ("b", b))]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for k, vs in (("a", a), ("b", b)):
        here = run_batch(vs, nthread=1)
        assert [r.name for r in got[k]] == [name for name, _ in vs]
        assert [r.figures for r in got[k]] == [r.figures for r in here]  # its own variants' numbers, bit for bit
    assert got["a"][0].figures != got["b"][0].figures


def test_a_worker_killed_mid_sweep_on_a_real_cluster_loses_nothing(real_cluster, tmp_path):
    """`scotch-yoke run SWEEP --scheduler` on a real scheduler; one `dask worker` process is
    SIGKILLed while it runs a chunk: its chunk runs again, and the table has every variant once,
    equal to the sweep run here."""
    from dask.distributed import Client

    from scotch_yoke_sim.cli.main import main
    from scotch_yoke_sim.reports import sweep_table as tables

    f = tmp_path / "dist.toml"
    f.write_text(KILL_SWEEP)
    killed: list[int] = []
    over = threading.Event()

    def killer():
        with Client(real_cluster, timeout=60) as watcher:
            while not over.is_set() and not killed:
                busy = [w for w, tasks in watcher.processing().items() if tasks]
                if busy:
                    pid = watcher.run(os.getpid, workers=[busy[0]])[busy[0]]
                    os.kill(pid, signal.SIGKILL)
                    killed.append(pid)
                    return
                time.sleep(0.05)  # polling the scheduler's state, not waiting for a fixed time

    t = threading.Thread(target=killer)
    t.start()
    try:
        code = main(["run", str(f), "--scheduler", real_cluster, "--chunk-size", "1", "--out", str(tmp_path / "out")])
    finally:
        over.set()
        t.join()
    assert killed, "no worker was seen running a task"
    table = tables.read_table(tmp_path / "out" / "dist" / "dist.parquet")
    assert code in (0, 1) and table.column("variant").to_pylist() == [n for n, _ in _kill_variants()]  # each once
    assert not any(w.endswith(f":{killed[0]}") for w in table.column("worker").to_pylist())
    here = tables.to_arrow(run_batch(_kill_variants(), nthread=1))
    assert table.drop_columns(["chunk", "worker"]).equals(here)


KILL_SWEEP = """
[scenario]
name = "dist"
kind = "closed-loop"
[run]
duration = 1.5
friction_start = 0.2
record_rate_hz = false
[controller]
T_P = 0.1
T_R = 0.1
[sweep]
field = "params.yoke_mass"
values = [4.0, 4.5, 5.0, 5.5]
"""


def _kill_variants():
    import tomllib

    return from_dict(tomllib.loads(KILL_SWEEP), batched=True).variants()


@pytest.mark.parametrize("address, match", [
    ("not-an-address", "must be tcp://HOST:PORT"), ("tls://127.0.0.1:8786", "must be tcp://HOST:PORT"),
    ("tcp://127.0.0.1:99999", "must be tcp://HOST:PORT"), ("tcp://127.0.0.1:port", "must be tcp://HOST:PORT"),
    ("tcp://:8786", "must be tcp://HOST:PORT"), ("tcp://10.1.2.3:8786", "is not this machine"),
    ("tcp://example.invalid:8786", "is not this machine"),
])
def test_scheduler_addresses_are_checked_before_anything_runs(tmp_path, capsys, address, match):
    from scotch_yoke_sim.cli.main import main

    f = tmp_path / "dist.toml"
    f.write_text(KILL_SWEEP)
    out = tmp_path / "out"
    assert main(["run", str(f), "--scheduler", address, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert match in err and "Traceback" not in err and not out.exists()


def test_a_scheduler_that_does_not_answer_is_refused_within_the_timeout():
    with pytest.raises(distributed.SchedulerError, match="no Dask scheduler answered within 1 s"):
        distributed.check_scheduler("tcp://127.0.0.1:1", timeout_s=1.0)
    with pytest.raises(distributed.SchedulerError, match="not this machine"):
        distributed.check_scheduler("tcp://10.1.2.3:1")


GARBAGE_SERVER = """
import socket, sys, threading
from scotch_yoke_sim.runner.distributed import SchedulerError, check_scheduler
srv = socket.create_server(("127.0.0.1", 0))
def serve():
    while True:
        conn, _ = srv.accept()
        conn.sendall(bytes(range(256)) * 64)  # not Dask: its first 8 bytes read as an absurd frame length
threading.Thread(target=serve, daemon=True).start()
try:
    check_scheduler(f"tcp://127.0.0.1:{srv.getsockname()[1]}", timeout_s=5.0)
except SchedulerError as exc:
    print(exc)
"""


def test_something_else_than_a_scheduler_at_the_address_is_refused():
    """Another program at the address (here a server of garbage bytes): the probe's error, not
    Dask's MemoryError or a hang. In a process of its own: a failed client may leave Dask's
    state behind."""
    res = subprocess.run([sys.executable, "-c", GARBAGE_SERVER], capture_output=True, text=True, timeout=120)
    assert "no Dask scheduler answered within 5 s" in res.stdout and "Traceback" not in res.stderr, res.stderr


def test_workers_of_other_versions_are_refused_and_a_local_clusters_dashboard_is_said(monkeypatch):
    lines: list[str] = []
    vs = variants(n=1, duration=0.3)
    rows = run_distributed(vs, workers=1, log=lines.append)
    assert len(rows) == 1 and any("dashboard: http://127.0.0.1:" in line for line in lines)
    import scotch_yoke_sim._version as version

    real = distributed.versions()["scotch-yoke-sim"]
    monkeypatch.setattr(version, "__version__", "0.0.1")  # this process only: the workers import the real one
    with pytest.raises(VersionMismatch, match=rf"other versions than this process's \(scotch-yoke-sim 0.0.1, .*: "
                                              rf"tcp://.*: scotch-yoke-sim {real}; install the same"):
        run_distributed(vs, workers=1)
