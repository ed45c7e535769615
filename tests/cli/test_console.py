"""Output without a terminal, on a terminal, and into a pipe that closes."""

import os
import pty
import subprocess
import sys
from pathlib import Path

from tiny_study import ROOT, write_tiny_study

LONG = ('[scenario]\nname = "long"\nkind = "closed-loop"\n[run]\nduration = 30.0\nfriction_start = 1.0\n'
        '[controller]\nT_P = 0.1\nT_R = 0.1\n')


def test_without_a_terminal_there_are_no_control_characters(tiny_study):
    _, proc = tiny_study
    for text in (proc.stdout, proc.stderr):
        assert "\r" not in text and "\x1b" not in text
    assert "subset/unbalanced: finished; held, as expected" in proc.stdout


def test_on_a_terminal_a_study_shows_a_progress_bar(tmp_path):
    study = write_tiny_study(tmp_path)
    master, slave = pty.openpty()
    proc = subprocess.Popen([sys.executable, "-m", "scotch_yoke_sim", "study", str(study), "--out", str(tmp_path / "o"),
                             "--no-record"], cwd=ROOT, stdout=subprocess.PIPE, stderr=slave, text=True)
    os.close(slave)
    seen = b""
    while True:
        try:
            chunk = os.read(master, 4096)
        except OSError:  # the child closed its end
            break
        if not chunk:
            break
        seen += chunk
    os.close(master)
    assert proc.wait(timeout=600) == 0
    assert b"\r" in seen and b"s simulated" in seen and b"s/s" in seen
    assert "\r" not in proc.stdout.read()


def test_a_closed_pipe_ends_the_command_quietly_with_the_runs_files_closed(tmp_path):
    (tmp_path / "long.toml").write_text(LONG)
    out = tmp_path / "o"
    proc = subprocess.Popen([sys.executable, "-m", "scotch_yoke_sim", "run", str(tmp_path / "long.toml"), "--out", str(out)],
                            cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    first = proc.stdout.readline()  # like `| head -1`
    assert b"writing to" in first
    proc.stdout.close()
    _, err = proc.communicate(timeout=600)
    assert proc.returncode in (0, 141), err
    assert b"Traceback" not in err and b"Error" not in err
    run = out  # one scenario of one run: its files in --out itself
    assert (run / "summary.json").is_file() and (run / "run.mcap").is_file() and (run / "run.rrd").is_file()
    assert not list(Path(out).rglob("*.part"))
