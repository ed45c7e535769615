"""rundir.lock: one command at a time in an output folder, with real processes.

A holder process takes the lock and keeps it until its stdin closes; the tests then try the
folder from here and from the real command line while it holds, after it ends, and after it is
killed outright (SIGKILL: the kernel releases a flock, so the lock it leaves is stale).
"""

from __future__ import annotations

import signal
import subprocess
import sys
import threading
from pathlib import Path

import pytest

from scotch_yoke_sim.cli.main import main
from scotch_yoke_sim.reports import sweep_table as tables
from scotch_yoke_sim.rundir.lock import LOCK_NAME, FolderRefused, FolderTaken, OutputLock, claim

HOLDER = """
import sys
from pathlib import Path
from scotch_yoke_sim.rundir.lock import OutputLock
lock = OutputLock(Path(sys.argv[1]), "the test's holder")
lock.acquire()
print("held", flush=True)
sys.stdin.read()  # until the test closes it
lock.release()
"""


def hold(out: Path) -> subprocess.Popen:
    """A process that holds the lock of `out` once it has printed "held"."""
    proc = subprocess.Popen([sys.executable, "-c", HOLDER, str(out)], stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert proc.stdout is not None and proc.stdout.readline().strip() == "held", proc.stderr.read()
    return proc


def test_a_held_folder_is_refused_naming_the_holder_and_taken_once_it_ends(tmp_path: Path) -> None:
    out = tmp_path / "out"
    holder = hold(out)
    try:
        with pytest.raises(FolderTaken) as err:
            claim(out, ["x"], "test")
        assert f"pid {holder.pid}" in str(err.value) and "the test's holder" in str(err.value)
    finally:
        holder.communicate("", timeout=60)
    assert holder.returncode == 0
    assert not out.exists()  # the holder made the folder and left nothing in it: it is gone
    with claim(out, ["x"], "test"):
        assert (out / LOCK_NAME).is_file()
    assert not out.exists()


def test_the_lock_of_a_killed_holder_is_stale_and_taken(tmp_path: Path) -> None:
    out = tmp_path / "out"
    holder = hold(out)
    holder.send_signal(signal.SIGKILL)
    holder.wait(timeout=60)
    assert (out / LOCK_NAME).is_file()  # what the killed process left
    lock = claim(out, ["x"], "test")  # recognised as stale: the kernel released the flock
    try:
        assert f'"pid": {holder.pid}' not in (out / LOCK_NAME).read_text()
    finally:
        lock.release()


def test_a_folder_with_files_stays_and_a_lock_is_not_taken_twice_in_one_process(tmp_path: Path) -> None:
    out = tmp_path / "out"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    lock = OutputLock(out, "first")
    lock.acquire()
    with pytest.raises(FolderTaken):
        OutputLock(out, "second").acquire()
    lock.release()
    lock.release()  # idempotent
    assert sorted(p.name for p in out.iterdir()) == ["notes.txt"]


def test_a_folder_that_cannot_be_made_is_refused(tmp_path: Path) -> None:
    (tmp_path / "file").write_text("")
    with pytest.raises(FolderRefused, match="not a folder"):
        claim(tmp_path / "file" / "out", ["x"], "test")


SWEEP = """
[scenario]
name = "held"
kind = "closed-loop"
[run]
duration = 0.2
friction_start = 0.1
record_rate_hz = false
[sweep]
field = "params.yoke_mass"
values = [4.0, 5.0]
"""


def test_a_command_on_a_held_folder_exits_2_naming_the_holder_and_writes_nothing(tmp_path: Path, capsys) -> None:
    f = tmp_path / "held.toml"
    f.write_text(SWEEP)
    out = tmp_path / "out"
    holder = hold(out)
    try:
        assert main(["run", str(f), "--out", str(out)]) == 2
        err = capsys.readouterr().err
        assert f"in use by another scotch-yoke command (pid {holder.pid}" in err and "Traceback" not in err
        assert main(["run", "paper_closed_loop", "--out", str(out)]) == 2
        assert sorted(p.name for p in out.iterdir()) == [LOCK_NAME]  # nothing written beside the lock
    finally:
        holder.communicate("", timeout=60)


@pytest.mark.slow
def test_two_commands_started_at_once_on_one_folder_one_runs_the_other_exits_2(tmp_path: Path) -> None:
    """The real command twice at the same moment on one --out and one scenario: exactly one runs;
    the other exits 2 (the folder taken, or, if the first ended already, holding its scenario),
    and the table the first wrote is the one there."""
    f = tmp_path / "held.toml"
    f.write_text(SWEEP)
    out = tmp_path / "out"
    go = threading.Barrier(2)
    results: list[tuple[int, str]] = []

    def command() -> None:
        go.wait()
        res = subprocess.run([sys.executable, "-m", "scotch_yoke_sim", "run", str(f), "--threads", "1", "--out", str(out)],
                             capture_output=True, text=True, timeout=600)
        results.append((res.returncode, res.stdout + res.stderr))

    threads = [threading.Thread(target=command) for _ in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    codes = sorted(code for code, _ in results)
    assert codes[0] in (0, 1) and codes[1] == 2, results
    refused = next(text for code, text in results if code == 2)
    assert "in use by another scotch-yoke command" in refused or "already holds held/" in refused, refused
    assert "Traceback" not in refused
    table = tables.read_table(out / "held" / "held.parquet")
    assert table.num_rows == 2 and not (out / LOCK_NAME).exists()
