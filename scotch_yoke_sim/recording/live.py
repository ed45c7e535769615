"""Where a live run streams to: a Rerun viewer spawned here, a server on loopback, or an address.

`scotch-yoke run ... --live` (and `scotch_yoke_sim.sim.loop(..., live=True)`) streams every run's Rerun
recording, while it runs, to a Rerun gRPC server, besides writing it to `run.rrd`
(`RerunRecorder(live_url=...)` adds a gRPC sink beside its file sink: the same entities and
blueprint). `start_live` finds or starts that server, before anything runs:

- `connect` given (`--connect ADDRESS`): a viewer or server that is already running. ADDRESS is a
  Rerun proxy URL (`rerun+http://HOST:PORT/proxy`, also `rerun://` and `rerun+https://`), or
  `HOST:PORT`, or a port (loopback). Something must listen there, else LiveError.
- a display (DISPLAY or WAYLAND_DISPLAY on Linux) and the Rerun viewer of this environment
  (rerun-sdk's `rerun` binary): the native viewer is spawned, listening on 127.0.0.1:`grpc_port`.
- otherwise: a Rerun gRPC server with the web viewer is started on loopback (`rerun --serve-web
  --bind 127.0.0.1`), gRPC on `grpc_port`, the web viewer on `web_port`; open the printed
  address in a browser (through an SSH tunnel from another machine).

The viewer or server is a process of its own, detached, and is left running after the command,
like Rerun's own `rr.spawn()`: it keeps the runs for a viewer that connects late (up to its
memory limit). A port that already has a listener is reused if it answers as a Rerun viewer or
server (`speaks_rerun`: a gRPC-web call of Rerun's message proxy), as `rr.spawn()` reuses one, and
refused (LiveError, before anything runs) if another program holds it. `LiveTarget.pid` is the process started (None when reused).
"""

from __future__ import annotations

import os
import socket
import subprocess
import tempfile
import time
import warnings
from dataclasses import dataclass
from typing import Mapping
from urllib.parse import quote, urlsplit

from .rerun_tool import rerun_binary
from .viewer import has_display
from ..errors import Error

DEFAULT_GRPC_PORT = 9876
"""Rerun's default gRPC port."""
DEFAULT_WEB_PORT = 9090
"""Rerun's default web viewer port."""
SERVER_MEMORY_LIMIT = "1GiB"
"""What the started server keeps for viewers that connect late (Rerun's default)."""
SCHEMES = ("rerun", "rerun+http", "rerun+https")


class LiveError(Error, ValueError):
    """A live target that cannot be used: a malformed or unreachable address, a server that did
    not start. Nothing has run or been written when it is raised."""


@dataclass(frozen=True)
class LiveTarget:
    """Where live runs stream to.

    Attributes:
        url: the Rerun gRPC proxy URL the recordings connect to (rerun+http://HOST:PORT/proxy).
        how: "connected" (an address given), "viewer" (a native viewer spawned or reused) or
            "served" (the gRPC server and the web viewer on loopback, started or reused).
        web_url: the web viewer's address with the stream selected ("served" only).
        pid: the process started for it, None when an address was given or a listener reused.
    """

    url: str
    how: str
    web_url: str | None = None
    pid: int | None = None

    def describe(self) -> str:
        """One line for the console: what streams where, and what was started."""
        started = f" (started, pid {self.pid}; it keeps running after the runs: stop it with kill {self.pid})" \
            if self.pid else ""
        if self.how == "served":
            return f"live: serving the runs at {self.url}; open the web viewer at {self.web_url}{started}"
        if self.how == "viewer":
            return f"live: streaming to the Rerun viewer at {self.url}{started}"
        return f"live: streaming to {self.url}"


@dataclass(frozen=True)
class LiveRequest:
    """What `--live` / `--connect ADDRESS` (or the API's `live=`) asks for; `start()` makes it a
    LiveTarget. `connect`: an address of a running viewer, None to spawn or serve one here with
    gRPC on `grpc_port` and the web viewer on `web_port`."""

    connect: str | None = None
    grpc_port: int = DEFAULT_GRPC_PORT
    web_port: int = DEFAULT_WEB_PORT

    def check(self) -> None:
        """LiveError for an address or port that can never work (nothing is contacted)."""
        if self.connect is not None:
            parse_address(self.connect)
        for name, port in (("--live-port", self.grpc_port), ("--web-port", self.web_port)):
            if not (isinstance(port, int) and not isinstance(port, bool) and 1 <= port <= 65535):
                raise LiveError(f"{name} {port!r} is not allowed: must be a port number in 1..65535")

    def start(self, env: Mapping[str, str] | None = None) -> LiveTarget:
        """The target: connected, spawned or served (start_live)."""
        self.check()
        return start_live(self.connect, grpc_port=self.grpc_port, web_port=self.web_port, env=env)


def parse_address(address: str) -> tuple[str, str, int]:
    """(scheme, host, port) of a `--connect` ADDRESS: rerun+http://HOST:PORT/proxy (or rerun://,
    rerun+https://), HOST:PORT, or a port on 127.0.0.1. LiveError saying what is allowed."""
    allowed = ("allowed: rerun+http://HOST:PORT/proxy (also rerun:// and rerun+https://), HOST:PORT, "
               "or a port number (on 127.0.0.1)")
    text = str(address).strip()
    if text.isdigit():
        return "rerun+http", "127.0.0.1", _port(int(text), address, allowed)
    if "://" not in text:
        text = f"rerun+http://{text}/proxy"
    try:
        parts = urlsplit(text)
        port = parts.port
    except ValueError as exc:
        raise LiveError(f"--connect {address!r} is not an address: {exc}; {allowed}") from None
    if parts.scheme not in SCHEMES:
        raise LiveError(f"--connect {address!r}: the scheme must be one of {', '.join(s + '://' for s in SCHEMES)}; {allowed}")
    if not parts.hostname:
        raise LiveError(f"--connect {address!r} names no host; {allowed}")
    if parts.path.rstrip("/") != "/proxy" or parts.query or parts.fragment:
        raise LiveError(f"--connect {address!r}: the path must be /proxy; {allowed}")
    if port is None:
        port = 443 if parts.scheme == "rerun+https" else DEFAULT_GRPC_PORT
    return parts.scheme, parts.hostname, _port(port, address, allowed)


def _port(port: int, address: str, allowed: str) -> int:
    if not 1 <= port <= 65535:
        raise LiveError(f"--connect {address!r}: port {port} is not in 1..65535; {allowed}")
    return port


def proxy_url(host: str, port: int, scheme: str = "rerun+http") -> str:
    """The Rerun gRPC proxy URL of host:port."""
    host = f"[{host}]" if ":" in host else host
    return f"{scheme}://{host}:{port}/proxy"


def listening(host: str, port: int, timeout_s: float = 1.0) -> bool:
    """Whether something accepts TCP connections at host:port."""
    try:
        with socket.create_connection((host, port), timeout=timeout_s):
            return True
    except OSError:
        return False


PROBE_METHOD = "/rerun.sdk_comms.v1alpha1.MessageProxyService/ReadTables"
"""A method of Rerun's message proxy (every viewer and server of rerun-sdk 0.46 serves it)."""


def speaks_rerun(host: str, port: int, timeout_s: float = 2.0) -> bool:
    """Whether the listener at host:port answers as a Rerun viewer or server: a gRPC-web call of
    PROBE_METHOD (HTTP/1.1, an empty request) gets 200, a grpc-web body and no error status
    (another gRPC server says grpc-status 12, unimplemented; an HTTP server something else)."""
    body = b"\x00\x00\x00\x00\x00"  # one gRPC frame: uncompressed, zero bytes
    request = (f"POST {PROBE_METHOD} HTTP/1.1\r\nHost: {host}:{port}\r\ncontent-type: application/grpc-web+proto\r\n"
               f"x-grpc-web: 1\r\ncontent-length: {len(body)}\r\nconnection: close\r\n\r\n").encode() + body
    head = b""
    try:
        with socket.create_connection((host, port), timeout=timeout_s) as conn:
            conn.sendall(request)
            while b"\r\n\r\n" not in head and len(head) < 8192:
                data = conn.recv(4096)
                if not data:
                    break
                head += data
    except OSError:
        return False
    lines = head.split(b"\r\n\r\n")[0].decode("latin-1").lower().split("\r\n")
    headers = dict(line.split(":", 1) for line in lines[1:] if ":" in line)
    return (lines[0].startswith("http/1.1 200") and headers.get("content-type", "").strip().startswith("application/grpc-web")
            and headers.get("grpc-status", "0").strip() == "0")


def viewer_available() -> bool:
    """Whether this environment has the Rerun viewer binary (rerun_binary)."""
    return rerun_binary() is not None


def choose(env: Mapping[str, str] | None = None, platform: str | None = None,
           viewer: bool | None = None) -> str:
    """"viewer" where a native viewer can open a window (a display and the viewer binary),
    else "served"."""
    viewer = viewer_available() if viewer is None else viewer
    return "viewer" if viewer and has_display(env, platform) else "served"


def start_live(connect: str | None = None, *, grpc_port: int = DEFAULT_GRPC_PORT, web_port: int = DEFAULT_WEB_PORT,
               env: Mapping[str, str] | None = None, timeout_s: float = 60.0) -> LiveTarget:
    """The live target (see the module's docstring); LiveError when it cannot be used.

    `timeout_s`: how long a started viewer or server may take to listen (a loaded machine)."""
    if connect is not None:
        scheme, host, port = parse_address(connect)
        if not listening(host, port, timeout_s=min(timeout_s, 5.0)):
            raise LiveError(f"--connect {connect!r}: nothing listens at {host}:{port}: start the Rerun viewer "
                            f"there first (`rerun --port {port}`, or `rerun --serve-web --port {port}` headless)")
        return LiveTarget(proxy_url(host, port, scheme), "connected")
    LiveRequest(None, grpc_port, web_port).check()
    env = dict(os.environ if env is None else env)
    how = choose(env)
    url = proxy_url("127.0.0.1", grpc_port)
    web_url = f"http://127.0.0.1:{web_port}/?url={quote(url, safe='')}" if how == "served" else None
    if listening("127.0.0.1", grpc_port):
        if not speaks_rerun("127.0.0.1", grpc_port):
            raise LiveError(f"--live-port {grpc_port} on 127.0.0.1 is in use by another program (it does not answer "
                            "as a Rerun viewer or server): choose another port (--live-port), or stop that program")
        return LiveTarget(url, how, web_url)
    exe = rerun_binary()
    if exe is None:
        raise LiveError("the Rerun viewer (rerun_cli, part of rerun-sdk) is not installed here: "
                        "reinstall rerun-sdk, or give --connect ADDRESS of a running viewer")
    command = [exe, "--bind", "127.0.0.1", "--port", str(grpc_port)]
    if how == "served":
        if listening("127.0.0.1", web_port):
            raise LiveError(f"web_port {web_port} on 127.0.0.1 is taken by another program: choose another "
                            "(--web-port)")
        command += ["--serve-web", "--web-viewer-port", str(web_port), "--server-memory-limit", SERVER_MEMORY_LIMIT]
    else:
        command += ["--expect-data-soon"]
    pid = _spawn(command, env, [grpc_port] + ([web_port] if how == "served" else []), timeout_s)
    return LiveTarget(url, how, web_url, pid)


def _spawn(command: list[str], env: dict[str, str], ports: list[int], timeout_s: float) -> int:
    """Start `command` detached (own session); return its pid once every port listens.
    LiveError with its last error lines if it exits or does not listen within `timeout_s`."""
    with tempfile.TemporaryFile(mode="w+b") as log:
        try:
            proc = subprocess.Popen(command, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=log,
                                    env=env, start_new_session=True)
        except OSError as exc:
            raise LiveError(f"could not start the Rerun viewer ({' '.join(command)}): {exc}") from None
        deadline = time.monotonic() + timeout_s
        while proc.poll() is None and time.monotonic() < deadline:
            if all(listening("127.0.0.1", p, timeout_s=0.5) for p in ports):
                pid = proc.pid
                with warnings.catch_warnings():  # left running on purpose (detached, like rr.spawn)
                    warnings.simplefilter("ignore", ResourceWarning)
                    del proc
                return pid
            time.sleep(0.05)  # polling a condition (the ports), with a deadline
        if proc.poll() is None:
            proc.kill()
            proc.wait()
            why = f"it did not listen on port {', '.join(map(str, ports))} within {timeout_s:g} s"
        else:
            why = f"it exited with code {proc.returncode}"
        log.seek(0)
        lines = [ln for ln in log.read().decode("utf-8", "replace").splitlines() if ln.strip()][-5:]
    detail = "".join(f"\n  {ln}" for ln in lines)
    raise LiveError(f"the Rerun viewer did not start ({' '.join(command[1:])}): {why}{detail}")


__all__ = ["DEFAULT_GRPC_PORT", "DEFAULT_WEB_PORT", "LiveError", "LiveRequest", "LiveTarget", "choose", "listening",
           "parse_address", "proxy_url", "rerun_binary", "speaks_rerun", "start_live", "viewer_available"]
