"""`report` on a damaged or a recovered folder, and `recover` run twice (issue 18, defect 7), as
processes: a truncated run.mcap is a clear error (exit 2, naming the file); the folders of a run
killed with SIGKILL and repaired with `recover` are reported like any other; a second `recover`
says the run was recovered already."""

from __future__ import annotations

import json
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

from support import closed_loop_toml

ROOT = Path(__file__).resolve().parents[2]


def scotch_yoke(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "scotch_yoke_sim", *args], cwd=cwd, capture_output=True, text=True,
                          timeout=300)


def errors(res: subprocess.CompletedProcess) -> list[str]:
    assert "Traceback" not in res.stderr + res.stdout, res.stderr[-3000:]
    return [line for line in res.stderr.splitlines() if line.startswith("scotch-yoke: error:")]


def test_report_on_a_truncated_run_mcap_is_an_error_naming_it(tiny_study, tmp_path):
    out, _ = tiny_study
    copy = tmp_path / "copy"
    shutil.copytree(out, copy)
    mcap = copy / "loop" / "loop" / "run.mcap"
    data = mcap.read_bytes()
    for cut in (len(data) // 2, 40, len(data) - 30):  # mid-file, inside the first record, inside the footer
        mcap.write_bytes(data[:cut])
        res = scotch_yoke("report", str(copy), cwd=tmp_path)
        assert res.returncode == 2, (cut, res.returncode, res.stderr[-3000:])
        [line] = errors(res)
        assert str(mcap) in line and "truncated or corrupt" in line and "--no-figures" in line, line
    res = scotch_yoke("report", str(copy), "--no-figures", cwd=tmp_path)  # the reports alone need no run.mcap
    assert res.returncode == 0, res.stderr[-3000:]


def _killed_run(tmp_path: Path) -> Path:
    """The folder of a real run killed with SIGKILL once its run.mcap.part holds some chunks."""
    scenario = tmp_path / "killed.toml"
    scenario.write_text(closed_loop_toml("killed", "closed loop, 8 s, killed by the test"))
    proc = subprocess.Popen([sys.executable, "-m", "scotch_yoke_sim", "run", str(scenario), "--out", str(tmp_path / "out")],
                            cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    run_dir = tmp_path / "out"  # one scenario of one run: its files in --out itself
    part = run_dir / "run.mcap.part"
    try:
        while proc.poll() is None and not (part.is_file() and part.stat().st_size > 100_000):
            time.sleep(0.02)  # polling the condition: recorded chunks in the file
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=60)
    assert part.is_file() and not (run_dir / "summary.json").exists()
    return run_dir


def test_a_recovered_run_is_reported_and_a_second_recover_says_it_was_recovered(tmp_path):
    run_dir = _killed_run(tmp_path)
    res = scotch_yoke("recover", str(tmp_path), cwd=tmp_path)  # a folder above it
    assert res.returncode == 0 and not errors(res), res.stderr[-3000:]
    assert f"the killed run in {run_dir}" in res.stdout
    again = scotch_yoke("recover", str(run_dir), cwd=tmp_path)  # the folder the command printed
    assert again.returncode == 1, again.stderr
    [line] = errors(again)
    assert "already recovered" in line and "ended normally" not in line, line
    summary = json.loads((run_dir / "summary.json").read_text())  # the run's, and its scenario's index
    assert summary["run"] == "killed" and summary["complete"] is False and summary["runs"]["killed"]["dir"] == "."

    for folder in (run_dir, tmp_path):  # the folder the command printed, and one above it
        res = scotch_yoke("report", str(folder), cwd=tmp_path)
        assert res.returncode == 0 and not errors(res), res.stderr[-3000:]
    report = (run_dir / "report.md").read_text()
    assert "recovered: the run was killed" in report, report
    assert (run_dir / "fig8_speed.png").is_file()  # drawn from the recovered run.mcap
