"""Open a run's `run.rrd` in the Rerun viewer, or say how to view it when that cannot work.

`view(run_dir)` spawns the Rerun CLI of this environment (`python -m rerun_cli
run.rrd`, the same binary as the installed rerun-sdk) and returns once the
viewer is up (or has handed the file to an already running viewer). A run whose
`run.rrd` was never finished (killed outright) has its whole segments in
`run.rrd.part/` (`recording.rrd_segments`): the viewer opens that folder instead,
after a note that says so. It never waits on a viewer that cannot start: on Linux
without DISPLAY and without WAYLAND_DISPLAY it does not spawn at all and prints how
to look at the files elsewhere.

Exit codes: 0 viewer started; 1 no display (headless); 2 no run folder or no
run.rrd; 3 the viewer could not be started or failed at start-up.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Mapping, TextIO

from ..rundir.run_folder import MCAP_NAME, RRD_NAME
from .rrd_segments import segment_files, segments_folder

EXIT_OK = 0
EXIT_HEADLESS = 1
EXIT_MISSING = 2
EXIT_VIEWER_FAILED = 3


def has_display(env: Mapping[str, str] | None = None, platform: str | None = None) -> bool:
    """Whether a native window can be opened: on Linux/BSD, DISPLAY or WAYLAND_DISPLAY is set."""
    env = os.environ if env is None else env
    platform = sys.platform if platform is None else platform
    if platform.startswith(("linux", "freebsd", "openbsd", "netbsd")):
        return bool(env.get("DISPLAY") or env.get("WAYLAND_DISPLAY"))
    return True


NO_DISPLAY = "No display here (neither DISPLAY nor WAYLAND_DISPLAY is set): the Rerun viewer cannot open a window."


def elsewhere_message(run_dir: Path, rrd: Path | None = None) -> str:
    """How to look at the run's files (`rrd`: run.rrd or its segments folder) without a local
    viewer window."""
    rrd = run_dir / RRD_NAME if rrd is None else rrd
    name = rrd.name + ("/" if rrd.is_dir() else "")
    mcap = run_dir / MCAP_NAME
    return "\n".join(
        [
            "To look at this run:",
            f"  - copy {rrd} to a machine with a display and run:  rerun {name}",
            f"    (pip install rerun-sdk=={_rerun_version()} gives the matching viewer)",
            f"  - or serve the web viewer from here:  rerun --web-viewer {rrd}",
            "    and open the printed URL in a browser (through an SSH tunnel: ssh -L 9090:localhost:9090 -L 9876:localhost:9876 ...)",
            f"  - the MCAP {mcap} opens in Foxglove (https://app.foxglove.dev or the desktop app), or with: rerun {mcap}",
        ]
    )


def _rerun_version() -> str:
    try:
        import rerun

        return str(rerun.__version__)
    except Exception:  # pragma: no cover - rerun is a dependency
        return "<the version that wrote it>"


def viewer_command(rrd: Path) -> list[str]:
    """The command that opens `rrd` in the Rerun viewer of this Python environment."""
    return [sys.executable, "-m", "rerun_cli", str(rrd)]


def view(
    run_dir: Path | str,
    *,
    env: Mapping[str, str] | None = None,
    startup_wait_s: float = 3.0,
    out: TextIO | None = None,
    spawn: bool = True,
) -> int:
    """Open `run_dir/run.rrd` (or, if it was never finished, its segments) in the Rerun viewer;
    returns an exit code (0 = viewer started).

    Messages go to `out` (default stderr). `env` defaults to os.environ; it is
    both what the display check reads and the viewer's environment. The
    viewer is detached (own session) and left running; this call waits at most
    `startup_wait_s` to catch a viewer that fails at start-up. `spawn` False: the
    recording is found and how to open it said, no viewer started (EXIT_OK).
    """
    out = sys.stderr if out is None else out
    env = dict(os.environ if env is None else env)
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        print(f"No run folder at {run_dir}.", file=out)
        return EXIT_MISSING
    rrd = run_dir / RRD_NAME
    target = rrd if rrd.is_file() else _unfinished(run_dir, rrd, out)
    if target is None:
        return EXIT_MISSING
    if not spawn:
        print(elsewhere_message(run_dir, target), file=out)
        print(f"The recording is {target} (no viewer started: --no-spawn).", file=out)
        return EXIT_OK
    if not has_display(env):
        print(NO_DISPLAY, file=out)
        print(elsewhere_message(run_dir, target), file=out)
        return EXIT_HEADLESS

    return _launch(run_dir, target, env, startup_wait_s, out)


def _unfinished(run_dir: Path, rrd: Path, out: TextIO) -> Path | None:
    """The segments folder of a run.rrd that was never finished, after a note saying so; None
    (after saying why) when there are no segments either."""
    part = segments_folder(rrd)
    segments = segment_files(part)
    if segments:
        print(
            f"{run_dir} has no {RRD_NAME}, only {part.name}/ with {len(segments)} segments: the run's Rerun recording "
            f"was never finished (the run was killed, or writing it failed); they hold it up to its last batch. "
            f"`scotch-yoke recover {run_dir}` rebuilds {RRD_NAME} from the MCAP of a killed run.",
            file=out,
        )
        return part
    _say_missing(run_dir, rrd, out)
    return None


def _say_missing(run_dir: Path, rrd: Path, out: TextIO) -> None:
    """Why there is no run.rrd to open, and what there is instead."""
    part = segments_folder(rrd)
    if part.exists():
        print(
            f"{run_dir} has no {RRD_NAME}, only {part.name} without a whole segment: the run's Rerun recording "
            f"was never finished (the run was killed, or writing it failed). `scotch-yoke recover {run_dir}` "
            f"rebuilds {RRD_NAME} from the MCAP of a killed run.",
            file=out,
        )
    else:
        print(f"{run_dir} has no {RRD_NAME} (was the run recorded with Rerun?).", file=out)
    mcap = run_dir / MCAP_NAME
    if mcap.is_file():
        print(f"The MCAP {mcap} is there: open it in Foxglove or with `rerun {mcap}`.", file=out)


def _launch(run_dir: Path, rrd: Path, env: dict[str, str], startup_wait_s: float, out: TextIO) -> int:
    """Start the viewer on `rrd`, detached; wait up to `startup_wait_s` for a failure at start-up."""
    with tempfile.TemporaryFile(mode="w+b") as log:
        try:
            proc = subprocess.Popen(
                viewer_command(rrd),
                stdin=subprocess.DEVNULL,
                stdout=subprocess.DEVNULL,
                stderr=log,
                env=env,
                start_new_session=True,
            )
        except OSError as exc:
            print(f"Could not start the Rerun viewer ({' '.join(viewer_command(rrd))}): {exc}", file=out)
            return EXIT_VIEWER_FAILED
        deadline = time.monotonic() + startup_wait_s
        while time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.05)
        if proc.poll() is None:
            print(f"Rerun viewer started (pid {proc.pid}) on {rrd}.", file=out)
            return EXIT_OK
        log.seek(0)
        errors = [
            line
            for line in log.read().decode("utf-8", "replace").splitlines()
            if line.startswith("Error") or " ERROR " in line
        ]
    if proc.returncode != 0 or errors:
        print(f"The Rerun viewer failed to start on {rrd} (exit code {proc.returncode}).", file=out)
        for line in errors[-5:]:
            print(f"  {line}", file=out)
        print(elsewhere_message(run_dir), file=out)
        return EXIT_VIEWER_FAILED
    # Exited cleanly at once: the file went to a viewer that was already running.
    print(f"{rrd} sent to the running Rerun viewer.", file=out)
    return EXIT_OK
