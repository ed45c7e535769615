"""recover(): a run folder left by a killed run becomes a valid one (complete: false).

The end-to-end test kills a real run (the run loop with both recorders, in a child
process) with SIGKILL once it has simulated 3 s, then runs `scotch-yoke recover` as a
command. The child reports its progress on stdout through the run loop's on_step hook:
one line per recorder chunk (0.5 s of simulated time), printed just before that chunk is
written, so the last line bounds what its files can hold.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import textwrap
import threading
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader

from scotch_yoke_sim.cli import main as cli
from scotch_yoke_sim.recording import McapRecorder, RerunRecorder, RunFolder
from scotch_yoke_sim.recording.recover import NothingToRecover, read_columns, recover
from scotch_yoke_sim.model.trace import COLUMNS
from support import GEOMETRY, MJCF, SCENARIO, Rrd, closed_loop_toml, constant_speed_trace, read_mcap, segment_rows

ROOT = Path(__file__).resolve().parents[2]
RATE = 200.0  # recording rate of the synthetic runs [Hz]

SCENARIO_TOML = closed_loop_toml("killed", "closed loop, 8 s, killed midway by the test")

CHILD = textwrap.dedent(
    """
    import sys
    from pathlib import Path
    from scotch_yoke_sim.config.scenario import load
    from scotch_yoke_sim.runner.folders import run_into_folders

    scenario = load(Path(sys.argv[1]))
    dt = scenario.numerics.timestep
    per_chunk = round(0.5 / dt)  # physics steps per recorder chunk (0.5 s)

    def on_step(i):
        if (i + 1) % per_chunk == 0:  # the run loop writes this chunk right after on_step
            print(f"t={(i + 1) * dt:.6f}", flush=True)

    run_into_folders(scenario, Path(sys.argv[2]), record=True, log=lambda *a: None, on_step=on_step)
    print("finished", flush=True)
    """
)


def _kill_when(proc: subprocess.Popen, t_kill: float, timeout_s: float = 300.0) -> float:
    """Read the child's progress lines until it reports t >= t_kill, then SIGKILL it.
    Returns the last simulated time it reported [s]. A watchdog kills a stuck child."""
    watchdog = threading.Timer(timeout_s, proc.kill)
    watchdog.start()
    last = 0.0
    try:
        assert proc.stdout is not None
        for line in proc.stdout:
            if line.startswith("t="):
                last = float(line[2:])
                if last >= t_kill:
                    proc.send_signal(signal.SIGKILL)
                    break
            elif line.startswith("finished"):
                pytest.fail("the child finished before it was killed")
        proc.wait(timeout=60)
    finally:
        watchdog.cancel()
    assert proc.returncode == -signal.SIGKILL, proc.stderr.read() if proc.stderr else ""
    return last


def _mcap_check(path: Path) -> str:
    """`rerun mcap check` output (stdout and stderr: `python -m rerun_cli` exits 0 on errors)."""
    res = subprocess.run([sys.executable, "-m", "rerun_cli", "mcap", "check", str(path)],
                         capture_output=True, text=True, timeout=120)
    return res.stdout + res.stderr


@pytest.mark.slow
def test_a_sigkilled_run_is_recovered(tmp_path: Path) -> None:
    scenario = tmp_path / "killed.toml"
    scenario.write_text(SCENARIO_TOML)
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-c", CHILD, str(scenario), str(out)], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    t_reached = _kill_when(proc, 3.0)
    run_dir = out / "killed" / "killed"
    left = sorted(p.name for p in run_dir.iterdir())
    assert "run.mcap.part" in left and "summary.json" not in left and "run.mcap" not in left, left
    assert "run.rrd" not in left and (run_dir / "run.rrd.part").is_dir(), left
    # the RRD's segments (one per 2 s batch, and the one open() wrote) are each a finished Rerun file
    assert segment_rows(run_dir / "run.rrd.part", "/plots/speed/dphi") >= 400, sorted(os.listdir(run_dir / "run.rrd.part"))
    with open(run_dir / "run.mcap.part", "rb") as f, pytest.raises(Exception):
        make_reader(f).get_summary()  # as the kill left it, no reader opens it
    assert "Error" in _mcap_check(run_dir / "run.mcap.part")

    res = subprocess.run([sys.executable, "-m", "scotch_yoke_sim", "recover", str(run_dir)], cwd=ROOT,
                         capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr[-3000:]
    assert "recovered" in res.stdout and "Traceback" not in res.stderr

    files = sorted(p.name for p in run_dir.iterdir())
    # foxglove_layout.json was written when the recording opened, before the kill
    assert files == ["foxglove_layout.json", "run.mcap", "run.rrd", "scenario.json", "summary.json"], files
    m = read_mcap(run_dir / "run.mcap")  # mcap's seeking reader: summary, index, footer
    t_js = np.array([t for t, _, _ in m["messages"]["/joint_states"]]) / 1e9
    # every chunk written before the kill is there: up to the last reported chunk, or the one before
    assert t_reached - 0.5 - 1 / RATE - 1e-9 <= t_js[-1] <= t_reached, (t_js[-1], t_reached)
    np.testing.assert_allclose(np.diff(t_js), 1 / RATE, atol=1e-9)
    assert m["summary"].statistics.channel_message_counts
    assert m["metadata"]["run_status"]["complete"] == "false"
    assert set(m["attachments"]) == {"model.xml", "scenario.json"}

    check = _mcap_check(run_dir / "run.mcap")  # Rerun's MCAP checker: every topic ok
    topic_lines = [line for line in check.splitlines() if " /" in line]
    assert "Error" not in check and len(topic_lines) == 8, check
    assert all(line.split()[0] == "ok" for line in topic_lines), check

    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["complete"] is False and summary["reason"].startswith("recovered: the run was killed at about t = ")
    assert summary["recorded"]["t_end_s"] == pytest.approx(t_js[-1], abs=1e-9)
    assert summary["recorded"]["rows"] == len(t_js) == summary["recorded"]["messages"]["/joint_states"]
    assert summary["scenario"] == "killed" and summary["run"] == "killed"
    assert summary["verdict"] == "incomplete" and summary["expected"] == "settled" and summary["as_expected"] is False
    # the figures of what was recorded: the speed held near 10 pi over the recording's last second
    assert abs(summary["figures"]["speed_mean_last_s"] - 10 * np.pi) < 0.05 * 10 * np.pi

    cols = read_columns(run_dir / "run.mcap")
    np.testing.assert_allclose(cols["t"], t_js)
    assert np.all(np.abs(cols["dphi"] - 10 * np.pi) < 0.05 * 10 * np.pi)  # the closed loop held the speed
    assert np.isfinite(cols["D_hat"]).all()

    rrd = Rrd(run_dir / "run.rrd")
    assert rrd.finished  # a recovered run's RRD is a finished Rerun file too (and the segments are gone: files above)
    res = subprocess.run([sys.executable, "-m", "rerun_cli", "rrd", "verify", str(run_dir / "run.rrd")],
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 0 and "verified without error" in res.stderr, res.stderr[-2000:]
    np.testing.assert_array_equal(rrd.scalars("/plots/speed/dphi"), cols["dphi"])
    assert "Control torque τ and disturbance estimate D̂ [N m] (Fig. 9)" in rrd.view_names
    [(_, event)] = rrd.rows["/events"]
    assert "recovered: the run was killed" in event["TextLog:text"][0]


# --- truncation anywhere, synthetic data ------------------------------------------------------------


def _killed_mcap(folder: RunFolder, rows_per_write: int = 50, writes: int = 8):
    """A McapRecorder's .part as a kill would leave it (never closed), and its size after each write."""
    tr = constant_speed_trace(writes * rows_per_write / RATE, RATE, controller=True)
    rec = McapRecorder(folder.mcap_path)
    rec.open(mjcf_xml=MJCF, scenario=SCENARIO, geometry=GEOMETRY, has_controller=True)
    sizes = []
    for k in range(writes):
        rec.write(tr.columns(k * rows_per_write, (k + 1) * rows_per_write))
        sizes.append(folder.mcap_path.with_name("run.mcap.part").stat().st_size)
    return tr, sizes, rec


CUTS = [("fraction", f) for f in (0.35, 0.5, 0.77, 0.999, 1.0)] + [
    ("after write", (k, d)) for k in (0, 3, 7) for d in (-1, 0, 1)]


@pytest.mark.parametrize("how, where", CUTS, ids=[f"{h} {w}" for h, w in CUTS])
def test_every_complete_chunk_survives_a_cut_anywhere(tmp_path: Path, how: str, where) -> None:
    """The .part cut at a fraction of its length, or a byte before, at, or after the end of a
    write (chunk plus message indexes): every write wholly before the cut is recovered, the
    one the cut falls in at most, and the values are exactly the ones written."""
    src = RunFolder.create(tmp_path, "src")
    tr, sizes, rec = _killed_mcap(src)
    data = (src.dir / "run.mcap.part").read_bytes()
    rec.close(complete=True)
    folder = RunFolder.create(tmp_path, "killed")
    n_bytes = int(len(data) * where) if how == "fraction" else sizes[where[0]] + where[1]
    (folder.dir / "run.mcap.part").write_bytes(data[:n_bytes])
    whole = sum(s <= n_bytes for s in sizes)  # writes whose chunk and indexes are all before the cut

    seen = {}
    recover(folder.dir, figures_from_columns=lambda c: seen.setdefault("n", {"rows": float(len(c["t"]))}))
    cols = read_columns(folder.dir / "run.mcap")
    n = len(cols["t"])
    assert 50 * whole <= n <= 50 * min(whole + 1, 8) and n % 50 == 0
    for c in COLUMNS:  # exactly the values written (t to the ns stamp)
        np.testing.assert_array_equal(cols[c.name], tr[c.name][:n] if c.name != "t" else np.rint(tr["t"][:n] * 1e9) / 1e9,
                                      err_msg=c.name)
    summary = json.loads((folder.dir / "summary.json").read_text())
    assert summary["figures"] == {"rows": n} and summary["complete"] is False
    assert summary["recorded"]["messages"]["/scene"] == 1
    assert sorted(p.name for p in folder.dir.iterdir()) == ["run.mcap", "run.rrd", "summary.json"]
    assert len(Rrd(folder.dir / "run.rrd").scalars("/plots/torque/tau")) == n


def test_a_run_killed_before_its_first_row(tmp_path: Path) -> None:
    """Killed after both recorders opened: run.mcap.part and the RRD's first segment are left
    (and a run.rrd.finished.part, had the kill come during the join); recover rebuilds run.rrd and
    removes the segments folder and that file."""
    src, folder = RunFolder.create(tmp_path, "src"), RunFolder.create(tmp_path, "killed")
    rec, rrd_rec = McapRecorder(src.mcap_path), RerunRecorder(src.rrd_path)
    for r in (rec, rrd_rec):
        r.open(mjcf_xml=MJCF, scenario=SCENARIO, geometry=GEOMETRY, has_controller=True)
    (folder.dir / "run.mcap.part").write_bytes((src.dir / "run.mcap.part").read_bytes())  # killed here
    shutil.copytree(src.dir / "run.rrd.part", folder.dir / "run.rrd.part")
    (folder.dir / "run.rrd.finished.part").write_bytes(b"")  # as if killed while the segments were joined
    rec.close(complete=False)
    rrd_rec.close(complete=False)
    recover(folder.dir)
    assert sorted(p.name for p in folder.dir.iterdir()) == ["run.mcap", "run.rrd", "summary.json"]
    summary = json.loads((folder.dir / "summary.json").read_text())
    assert summary["reason"] == "recovered: the run was killed before any sample was recorded"
    assert summary["recorded"]["rows"] == 0 and summary["recorded"]["t_end_s"] is None
    assert read_mcap(folder.mcap_path)["metadata"]["run_status"]["complete"] == "false"
    assert Rrd(folder.rrd_path).static["/mechanism/frame/rails"]


def test_read_columns_of_a_run_without_controller(tmp_path: Path) -> None:
    tr = constant_speed_trace(1.0, RATE, controller=False)
    folder = RunFolder.create(tmp_path, "run")
    rec = McapRecorder(folder.mcap_path)
    rec.open(mjcf_xml=MJCF, scenario=SCENARIO, geometry=GEOMETRY, has_controller=False)
    rec.write(tr.columns())
    rec.close(complete=True)
    cols = read_columns(folder.mcap_path)
    for c in COLUMNS:
        if c.name in ("phi_ref", "dphi_ref", "phi_hat", "dphi_hat", "d_hat", "D_hat", "u"):
            assert np.isnan(cols[c.name]).all() and cols[c.name].shape == (tr.n,)
        elif c.name != "t":
            np.testing.assert_array_equal(cols[c.name], tr[c.name], err_msg=c.name)


def test_figures_that_fail_are_reported_and_the_rest_recovered(tmp_path: Path) -> None:
    folder = RunFolder.create(tmp_path, "killed")
    _killed_mcap(folder, writes=2)

    def broken(columns):
        raise ZeroDivisionError("no full cycle")

    recover(folder.dir, figures_from_columns=broken)
    summary = json.loads((folder.dir / "summary.json").read_text())
    assert summary["figures"] == {} and summary["figures_error"] == "ZeroDivisionError: no full cycle"
    assert summary["recorded"]["rows"] == 100


# --- nothing to recover, and the command's exit codes ----------------------------------------------


def test_nothing_to_recover(tmp_path: Path) -> None:
    done = RunFolder.create(tmp_path, "done")
    rec = McapRecorder(done.mcap_path)
    rec.open(mjcf_xml=MJCF, scenario=SCENARIO, geometry=GEOMETRY, has_controller=False)
    rec.close(complete=True)
    with pytest.raises(NothingToRecover, match="run.mcap exists"):
        recover(done.dir)
    done.write_json("summary.json", {"complete": True})
    with pytest.raises(NothingToRecover, match="summary.json"):
        recover(done.dir)
    garbage = RunFolder.create(tmp_path, "garbage")
    (garbage.dir / "run.mcap.part").write_bytes(b"not an mcap file at all")
    with pytest.raises(NothingToRecover, match="not an MCAP"):
        recover(garbage.dir)
    assert sorted(p.name for p in garbage.dir.iterdir()) == ["run.mcap.part"]  # left as it was
    with pytest.raises(NothingToRecover, match="no such directory"):
        recover(tmp_path / "missing")


def test_command_exit_codes(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    assert cli.main(["recover", str(tmp_path / "missing")]) == 2
    assert "no such directory" in capsys.readouterr().err
    empty = RunFolder.create(tmp_path, "empty")
    assert cli.main(["recover", str(empty.dir)]) == 1
    assert "no run.mcap.part" in capsys.readouterr().err
    killed = RunFolder.create(tmp_path, "killed")
    _killed_mcap(killed, writes=3)
    assert cli.main(["recover", str(killed.dir)]) == 0
    out = capsys.readouterr().out
    assert "recovered 150 rows" in out and "complete: false" in out
    assert cli.main(["recover", str(killed.dir)]) == 1  # a second time: it has its summary now
    with pytest.raises(SystemExit) as exc:
        cli.main(["recover"])
    assert exc.value.code == 2
