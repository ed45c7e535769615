"""Redraw the docs' pictures from a fresh run: the study report's first screen, the Rerun web
viewer with the shipped blueprint, Fig. 8 as a run draws it, and size-motor's torque and bearing
plots for the shipped duty.

    .venv/bin/pip install playwright        # the browser driver (a maintainer's tool, not a dependency)
    .venv/bin/python docs/screenshots.py    # needs Chromium: /usr/bin/chromium (Debian's package)

It runs the paper's study (no recordings) and `paper_closed_loop` into a temporary folder,
serves that run's run.rrd with `rerun --web-viewer`, and takes the pictures with headless
Chromium into docs/images/. Each screenshot waits for its page to be drawn (the report: loaded;
the viewer: two identical frames in a row after the recording arrived), never a fixed sleep.
"""

from __future__ import annotations

import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
IMAGES = ROOT / "docs" / "images"
CHROMIUM = "/usr/bin/chromium"
ARGS = ["--no-sandbox", "--enable-unsafe-swiftshader", "--use-angle=swiftshader", "--disable-quic", "--no-first-run",
        "--disable-background-networking", "--disable-component-update", "--disable-sync"]
VIEWPORT = {"width": 1600, "height": 1000}
VIEWER_TIMEOUT_S = 180.0
DRIVE_PLOTS = ("size_motor-torque.png", "size_motor-bearings.png")


def scotch_yoke(*args: str) -> None:
    subprocess.run([sys.executable, "-m", "scotch_yoke_sim", *args], check=True, stdout=subprocess.DEVNULL)


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def settled_screenshot(page, path: Path, timeout_s: float) -> None:
    """Screenshots until two in a row are the same (the page has drawn and stopped changing)."""
    deadline = time.monotonic() + timeout_s
    last = b""
    while time.monotonic() < deadline:
        page.wait_for_timeout(2000)  # the viewer renders in software: let a frame finish
        shot = page.screenshot()
        if shot == last:
            path.write_bytes(shot)
            return
        last = shot
    raise TimeoutError(f"the page did not settle within {timeout_s:.0f} s")


def main() -> int:
    from playwright.sync_api import sync_playwright

    IMAGES.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="scotch-yoke-shots-") as tmp:
        study, run = Path(tmp) / "study", Path(tmp) / "run"
        scotch_yoke("--out", str(study), "--no-record", "-q")
        scotch_yoke("run", "paper_closed_loop", "--out", str(run), "-q")
        sizing = Path(tmp) / "size_motor"
        scotch_yoke("size-motor", "--duty", "band_duty", "--out", str(sizing), "-q")
        for name in DRIVE_PLOTS:
            shutil.copyfile(sizing / name, IMAGES / name)
        [rrd] = run.rglob("run.rrd")
        shutil.copyfile(rrd.parent / "fig8_speed.png", IMAGES / "fig8_speed.png")
        web, grpc = free_port(), free_port()
        viewer = subprocess.Popen([str(Path(sys.executable).parent / "rerun"), "--web-viewer", "--web-viewer-port", str(web),
                                   "--port", str(grpc), str(rrd)], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                  start_new_session=True)  # `rerun` is a wrapper around the viewer's binary: stop both
        try:
            with sync_playwright() as p:
                browser = p.chromium.launch(executable_path=CHROMIUM, args=ARGS, headless=True)
                page = browser.new_page(viewport=VIEWPORT)
                page.goto((study / "report.html").as_uri(), wait_until="load")
                page.screenshot(path=str(IMAGES / "report.png"))
                url = f"http://127.0.0.1:{web}/?url=rerun%2Bhttp%3A%2F%2F127.0.0.1%3A{grpc}%2Fproxy"
                page.goto(url, wait_until="load")
                page.wait_for_selector("canvas", timeout=VIEWER_TIMEOUT_S * 1000)
                settled_screenshot(page, IMAGES / "rerun.png", VIEWER_TIMEOUT_S)
                browser.close()
        finally:
            os.killpg(viewer.pid, signal.SIGTERM)
            viewer.wait(timeout=30)
    for name in ("report.png", "rerun.png", "fig8_speed.png", *DRIVE_PLOTS):
        print(IMAGES / name)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
