"""Live viewing: a run streamed to a Rerun server while it runs is received, entity for entity,
by a Rerun client in another process; the files are those of the same run without --live; bad
addresses are refused (exit 2) before anything is written. Real Rerun processes on loopback,
each waited for by a condition with a deadline and stopped at the end."""

from __future__ import annotations

import contextlib
import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from scotch_yoke_sim.cli.main import main
from scotch_yoke_sim.recording.live import (LiveError, choose, listening, parse_address, rerun_binary, speaks_rerun,
                                            start_live)
from scotch_yoke_sim.config.scenario import from_dict
from scotch_yoke_sim.runner.folders import run_into_folders
from support import Rrd

DEADLINE_S = 120.0  # a loaded 2-core machine: Rerun's processes start in seconds, given that long
HEADLESS = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
SCENARIO = """
[scenario]
name = "live"
kind = "closed-loop"
[run]
duration = 0.5
friction_start = 0.2
[controller]
T_P = 0.1
T_R = 0.1
"""


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_for(condition, what: str, timeout_s: float = DEADLINE_S) -> None:
    deadline = time.monotonic() + timeout_s
    while not condition():
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out after {timeout_s:g} s waiting for {what}")
        time.sleep(0.05)


@contextlib.contextmanager
def stopped_at_end(*pids: int):
    """Each process is sent SIGTERM at the end and, one it started, reaped."""
    try:
        yield
    finally:
        for pid in pids:
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGTERM)
            with contextlib.suppress(ChildProcessError):
                os.waitpid(pid, 0)


def client(url: str, save: Path) -> subprocess.Popen:
    """A Rerun client in its own process: connects to `url`, saves what it receives to `save`,
    exits when the stream ends (its own server bound to a free loopback port)."""
    return subprocess.Popen([rerun_binary(), url, "--save", str(save), "--bind", "127.0.0.1",
                             "--port", str(free_port())], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            env=HEADLESS, start_new_session=True)


def receives(path: Path, entity: str) -> bool:
    """Whether the client's file so far holds `entity` (its last message may be half-written)."""
    if not path.is_file() or path.stat().st_size == 0:
        return False
    try:
        rrd = Rrd(path)
    except Exception:
        return False
    return entity in rrd.static or entity in rrd.rows


def same_recording(a: Rrd, b: Rrd, same_run: bool = True) -> None:
    """Every entity's rows and static data equal, and the blueprint's views; two runs of the
    same scenario differ only in their start time (wall clock)."""
    assert set(a.rows) == set(b.rows) and a.rows, (sorted(a.rows), sorted(b.rows))
    for entity in b.rows:
        assert a.rows[entity] == b.rows[entity], entity
    assert set(a.static) == set(b.static)
    for entity in b.static:
        sa, sb = dict(a.static[entity]), dict(b.static[entity])
        if not same_run and entity == "/__properties":
            assert sa.pop("RecordingInfo:start_time") and sb.pop("RecordingInfo:start_time")
        assert sa == sb, entity
    assert a.view_names == b.view_names and "Crank speed φ' [rad/s] (Fig. 8)" in a.view_names


def test_addresses_parsed_or_refused_saying_what_is_allowed() -> None:
    assert parse_address("rerun+http://127.0.0.1:9877/proxy") == ("rerun+http", "127.0.0.1", 9877)
    assert parse_address("localhost:9000") == ("rerun+http", "localhost", 9000)
    assert parse_address("9001") == ("rerun+http", "127.0.0.1", 9001)
    for bad, why in (("http://host:1/proxy", "scheme"), ("rerun+http://host:1/other", "path must be /proxy"),
                     ("host:99999", "port"), ("rerun+http://:5/proxy", "names no host"), ("0", "not in 1..65535")):
        with pytest.raises(LiveError, match=why):
            parse_address(bad)


def test_mode_follows_the_display_and_the_viewer() -> None:
    assert choose({"DISPLAY": ":0"}, "linux", viewer=True) == "viewer"
    assert choose({"WAYLAND_DISPLAY": "wayland-0"}, "linux", viewer=True) == "viewer"
    assert choose({}, "linux", viewer=True) == "served"
    assert choose({"DISPLAY": ":0"}, "linux", viewer=False) == "served"


@pytest.mark.parametrize("address, message", [
    ("ftp://127.0.0.1:1/proxy", "the scheme must be one of"),
    ("127.0.0.1:{port}", "nothing listens at 127.0.0.1:{port}"),
])
def test_bad_connect_address_exits_2_with_nothing_written(tmp_path: Path, capsys, address: str, message: str) -> None:
    port = free_port()
    (tmp_path / "live.toml").write_text(SCENARIO, encoding="utf-8")
    code = main(["run", str(tmp_path / "live.toml"), "--connect", address.format(port=port), "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert code == 2, err
    assert message.format(port=port) in err and "--connect" in err
    assert not (tmp_path / "out").exists()


def test_live_needs_the_recording(tmp_path: Path, capsys) -> None:
    (tmp_path / "live.toml").write_text(SCENARIO, encoding="utf-8")
    assert main(["run", str(tmp_path / "live.toml"), "--live", "--no-record", "--out", str(tmp_path / "o")]) == 2
    assert "cannot go with --no-record" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_served_run_is_received_by_a_client_connected_during_the_run(tmp_path: Path) -> None:
    target = start_live(grpc_port=free_port(), web_port=free_port(), env=HEADLESS, timeout_s=DEADLINE_S)
    assert target.how == "served" and target.pid and target.web_url.startswith("http://127.0.0.1:")
    save = tmp_path / "client.rrd"
    with stopped_at_end(target.pid):
        viewer = client(target.url, save)
        with stopped_at_end(viewer.pid):
            held = []

            def hold_until_received(step: int) -> None:
                # the run stops at its first step until the client has the static entities and the
                # blueprint that open() streamed: the client is connected while the run goes on
                if not held:
                    held.append(step)
                    wait_for(lambda: receives(save, "/mechanism/crank/arm"), "the client to receive the mechanism")

            scenario = from_dict(__import__("tomllib").loads(SCENARIO), source="live.toml")
            outcome = run_into_folders(scenario, tmp_path / "out", record=True, log=lambda _: None,
                                   on_step=hold_until_received, live=target.url)
            assert held == [0] and outcome.runs[0].complete
            os.kill(target.pid, signal.SIGTERM)  # the server goes; the client saves what it got and ends
            viewer.wait(timeout=DEADLINE_S)
    written = Rrd(outcome.runs[0].dir / "run.rrd")
    received = Rrd(save)
    assert received.recordings == written.recordings  # the same recording (its id), not a copy
    same_recording(received, written)
    [(_, status)] = received.rows["/events"]
    assert status["TextLog:text"][0].startswith("run complete: 100 rows")


def test_files_with_connect_equal_those_without(tmp_path: Path) -> None:
    port = free_port()
    save = tmp_path / "viewer.rrd"
    server = subprocess.Popen([rerun_binary(), "--serve-grpc", "--bind", "127.0.0.1", "--port",
                               str(port), "--save", str(save)], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                              env=HEADLESS, start_new_session=True)
    (tmp_path / "live.toml").write_text(SCENARIO, encoding="utf-8")
    with stopped_at_end(server.pid):
        wait_for(lambda: listening("127.0.0.1", port), "the Rerun server to listen")
        assert main(["run", str(tmp_path / "live.toml"), "--connect", f"127.0.0.1:{port}", "-q",
                     "--out", str(tmp_path / "live")]) == 1  # 0.5 s: not settled yet, as without --live
        assert main(["run", str(tmp_path / "live.toml"), "-q", "--out", str(tmp_path / "plain")]) == 1
        wait_for(lambda: receives(save, "/events"), "the server to have the run's status")
    live, plain = tmp_path / "live", tmp_path / "plain"
    files = sorted(p.relative_to(live).as_posix() for p in live.rglob("*") if p.is_file())
    assert files == sorted(p.relative_to(plain).as_posix() for p in plain.rglob("*") if p.is_file())
    for name in files:
        a, b = (live / name).read_bytes(), (plain / name).read_bytes()
        if name.endswith("summary.json"):
            a, b = (json.loads(x) for x in (a, b))
            for s in (a, b):
                s.pop("wall_seconds", None)
                for run in s.get("runs", {}).values():
                    run.pop("wall_seconds", None)
        if name.endswith(".rrd"):
            same_recording(Rrd(live / name), Rrd(plain / name), same_run=False)
        elif not name.endswith((".png", ".html")):  # images and their page carry matplotlib's metadata
            assert a == b, name
    same_recording(Rrd(save), Rrd(live / "run.rrd"))  # one run: in --out itself


# --- a port held by another program (issue 18, defect 8) ---------------------------------------


@pytest.fixture
def held_port():
    """A loopback port held by a program that is not Rerun (Python's HTTP server)."""
    port = free_port()
    proc = subprocess.Popen([sys.executable, "-m", "http.server", str(port), "--bind", "127.0.0.1"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    with stopped_at_end(proc.pid):
        wait_for(lambda: listening("127.0.0.1", port), "the HTTP server to listen")
        yield port


def command(tmp_path: Path, *args: str) -> subprocess.CompletedProcess:
    (tmp_path / "live.toml").write_text(SCENARIO, encoding="utf-8")
    return subprocess.run([sys.executable, "-m", "scotch_yoke_sim", "run", str(tmp_path / "live.toml"), *args,
                           "--out", str(tmp_path / "out")], cwd=tmp_path, capture_output=True, text=True,
                          timeout=300, env=HEADLESS)


def test_live_on_a_port_held_by_another_program_is_refused_before_the_run(tmp_path, held_port):
    assert not speaks_rerun("127.0.0.1", held_port)
    res = command(tmp_path, "--live", "--live-port", str(held_port), "--web-port", str(free_port()))
    assert res.returncode == 2, res.stderr[-3000:]
    assert "Traceback" not in res.stderr and "live:" not in res.stdout, res.stdout + res.stderr
    [line] = [x for x in res.stderr.splitlines() if x.startswith("scotch-yoke: error:")]
    assert f"--live-port {held_port}" in line and "in use by another program" in line, line
    assert not (tmp_path / "out").exists()


def test_rerun_log_lines_are_not_coloured_without_a_terminal(tmp_path, held_port):
    """--connect only checks that something listens (a viewer may be remote, or behind TLS): a
    program that is not Rerun breaks the stream at t = 0, and Rerun logs why, in plain text."""
    started = time.monotonic()
    res = command(tmp_path, "--connect", f"127.0.0.1:{held_port}")
    assert res.returncode == 1, (time.monotonic() - started, res.stderr[-3000:])
    assert "re_grpc_client" in res.stderr or "re_sdk" in res.stderr, res.stderr[-3000:]  # Rerun's own lines
    assert "\x1b[" not in res.stdout and "\x1b[" not in res.stderr, res.stderr[-3000:]
