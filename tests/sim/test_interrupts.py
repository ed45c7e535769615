"""SIGINT, SIGTERM and SIGHUP stop the command like Ctrl-C, at any moment, without a traceback,
and never cut the writing of a run's files short.

The command tests send real signals to real `python -m scotch_yoke_sim` processes, at moments
they wait for (a file growing, a line on the child's stdout), never after a fixed sleep. The
in-process tests send real signals to this process with os.kill.
"""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from support import Rrd, read_mcap

from scotch_yoke_sim.sim import interrupts as signals
from scotch_yoke_sim.runner import folders as study
from scotch_yoke_sim.config.scenario import from_dict
from scotch_yoke_sim.sim.interrupts import Interrupted, deferred_interrupts, handle_signals

ROOT = Path(__file__).resolve().parents[2]

# Run the rest of the command line with SIGINT, SIGTERM and SIGHUP at their defaults, as from a
# terminal: a shell that starts jobs in the background ignores SIGINT in them, nohup ignores
# SIGHUP, and an ignored signal stays ignored across exec (and in the command, by design).
WITH_DEFAULT_SIGNALS = ("import os, signal, sys\n"
                        "for s in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP): signal.signal(s, signal.SIG_DFL)\n"
                        "os.execv(sys.executable, [sys.executable, *sys.argv[1:]])\n")

# `python -m scotch_yoke_sim ARGS...` whose import of module TARGET stalls until a signal arrives
# (printing "importing TARGET" first), so the signal lands inside that import for certain.
STALLED_IMPORT = '''
import runpy, sys, time
TARGET = sys.argv[1]
class Stall:
    def find_spec(self, name, path=None, target=None):
        if name == TARGET:
            sys.meta_path.remove(self)
            print("importing", name, flush=True)
            while True:  # a signal's exception ends this; polling leaves no window for a lost wake-up
                time.sleep(0.01)
        return None
sys.meta_path.insert(0, Stall())
sys.argv = ["scotch_yoke_sim", *sys.argv[2:]]
runpy.run_module("scotch_yoke_sim", run_name="__main__", alter_sys=True)
'''


def closed_loop(tmp_path: Path, name: str, duration: float) -> Path:
    p = tmp_path / f"{name}.toml"
    p.write_text(f'[scenario]\nname = "{name}"\nkind = "closed-loop"\n[run]\nduration = {duration}\n'
                 'friction_start = 0.5\n')
    return p


def start(*args: str) -> subprocess.Popen:
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    return subprocess.Popen([sys.executable, "-c", WITH_DEFAULT_SIGNALS, *args], cwd=ROOT, env=env, text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)


def size(path: Path) -> int:
    try:
        return path.stat().st_size
    except FileNotFoundError:
        return -1


def wait_until(condition, proc: subprocess.Popen, what: str, timeout: float = 180.0) -> None:
    """Poll `condition` until it holds; fail if the command ends first or takes too long."""
    deadline = time.monotonic() + timeout
    while not condition():
        if proc.poll() is not None:
            out, err = proc.communicate()
            pytest.fail(f"the command ended (exit {proc.returncode}) before {what}\n{out}\n{err}")
        if time.monotonic() > deadline:
            proc.kill()
            proc.communicate()
            pytest.fail(f"no {what} after {timeout} s")
        time.sleep(0.02)


def finish(proc: subprocess.Popen) -> tuple[int, str, str]:
    out, err = proc.communicate(timeout=180)
    return proc.returncode, out, err


@pytest.mark.parametrize("sig, code", [(signal.SIGTERM, 143), (signal.SIGHUP, 129)], ids=["SIGTERM", "SIGHUP"])
def test_sigterm_and_sighup_end_the_run_like_ctrl_c(tmp_path, sig, code):
    out = tmp_path / "o"
    second = closed_loop(tmp_path, "second", 1.0)
    proc = start("-m", "scotch_yoke_sim", "run", str(closed_loop(tmp_path, "long", 60.0)), str(second), "--out", str(out))
    run_dir = out / "long" / "long"
    part = run_dir / "run.mcap.part"
    wait_until(lambda: size(part) > 0, proc, "a run.mcap.part")
    opened = size(part)
    wait_until(lambda: size(part) > opened, proc, "recorded samples in run.mcap.part")  # the loop is under way
    proc.send_signal(sig)
    rc, stdout, err = finish(proc)
    name = signal.Signals(sig).name
    why = f"exit {rc}\nstdout:\n{stdout[-3000:]}\nstderr:\n{err[-3000:]}\nfiles: {sorted(p.name for p in run_dir.iterdir())}"
    assert rc == code, why
    assert "Traceback" not in err and f"terminated ({name})" in err, why
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["complete"] is False and summary["reason"].startswith(f"terminated ({name}) at t = "), (summary, why)
    assert not list(run_dir.glob("*.part")), why
    mcap = read_mcap(run_dir / "run.mcap")
    status = mcap["metadata"]["run_status"]
    assert status["complete"] == "false" and name in status["reason"], (status, why)
    assert 0 < len(mcap["messages"]["/joint_states"]) < 60 * 200, why
    rrd = Rrd(run_dir / "run.rrd")  # a finished Rerun file (store() works), with every row the MCAP has
    assert rrd.recordings and rrd.finished, why
    assert len(rrd.scalars("/plots/torque/tau")) == len(mcap["messages"]["/joint_states"]), why
    [(_, event)] = rrd.rows["/events"]
    assert "run interrupted" in event["TextLog:text"][0] and name in event["TextLog:text"][0], (event, why)
    verify = subprocess.run([sys.executable, "-m", "rerun_cli", "rrd", "verify", str(run_dir / "run.rrd")],
                            capture_output=True, text=True, timeout=120)
    assert verify.returncode == 0 and "verified without error" in verify.stderr, verify.stderr[-2000:]
    assert (run_dir / "model.xml").is_file() and (run_dir / "fig8_speed.png").is_file(), why
    assert not (out / "second").exists(), why  # the command stopped


@pytest.mark.parametrize("target", ["scotch_yoke_sim.cli.main", "mujoco"],
                         ids=["loading the command", "lazy import in main"])
def test_ctrl_c_during_imports_exits_130_without_a_traceback(tmp_path, target):
    out = tmp_path / "o"
    proc = start("-c", STALLED_IMPORT, target, "run", str(closed_loop(tmp_path, "s", 1.0)), "--out", str(out))
    assert proc.stdout.readline().strip() == f"importing {target}"
    proc.send_signal(signal.SIGINT)
    rc, _, err = finish(proc)
    assert rc == 130, err
    assert "Traceback" not in err and "interrupted (Ctrl-C)" in err
    assert not out.exists()  # nothing ran


def test_ctrl_c_after_the_loop_still_leaves_every_file_of_the_run(tmp_path):
    """The signal arrives once run.mcap is closed, i.e. after the loop, while run.rrd, the figures,
    model.xml and summary.json are (most likely) still being written: they all are, then the
    command stops. (Wherever it lands the files must be whole; the in-process tests below
    place a signal inside the writing for certain.)"""
    out = tmp_path / "o"
    proc = start("-m", "scotch_yoke_sim", "run", str(closed_loop(tmp_path, "short", 1.0)),
                 str(closed_loop(tmp_path, "long", 60.0)), "--out", str(out))
    run_dir = out / "short" / "short"
    wait_until(lambda: (run_dir / "run.mcap").exists(), proc, "a closed run.mcap")
    proc.send_signal(signal.SIGINT)
    rc, _, err = finish(proc)
    assert rc == 130, err
    assert "Traceback" not in err
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["complete"] is True and summary["figures"]
    for name in ("model.xml", "run.mcap", "run.rrd", "fig8_speed.png", "fig9_control.png"):
        assert (run_dir / name).stat().st_size > 0, name
    assert not list(run_dir.glob("*.part"))
    assert Rrd(run_dir / "run.rrd").recordings
    assert (out / "short" / "summary.json").is_file() and (out / "short" / "report.md").is_file()
    later = out / "long" / "long"
    if later.exists():  # only if the signal came late: then it ended the next run
        assert json.loads((later / "summary.json").read_text())["reason"].startswith("interrupted (Ctrl-C)")


# --- in-process: real signals to this process ----------------------------------------------


@pytest.fixture
def own_handlers():
    """Python's own handlers (whatever pytest was started under), checked to be back after the
    test, then the original ones restored."""
    original = {s: signal.getsignal(s) for s in signals.SIGNALS}
    for s in signals.SIGNALS:
        signal.signal(s, signal.default_int_handler if s == signal.SIGINT else signal.SIG_DFL)
    before = {s: signal.getsignal(s) for s in signals.SIGNALS}
    try:
        yield before
        assert {s: signal.getsignal(s) for s in signals.SIGNALS} == before
    finally:
        for s, handler in original.items():
            signal.signal(s, handler)


def test_handled_signals_raise_interrupted_with_exit_code_128_plus_n(own_handlers):
    for sig, code in ((signal.SIGINT, 130), (signal.SIGTERM, 143), (signal.SIGHUP, 129)):
        with handle_signals(), pytest.raises(Interrupted) as caught:
            os.kill(os.getpid(), sig)
            pytest.fail("not interrupted")
        assert caught.value.signum == sig and signals.exit_code(caught.value) == code
        assert isinstance(caught.value, KeyboardInterrupt)
    assert signals.exit_code(KeyboardInterrupt()) == 130
    assert signals.describe(KeyboardInterrupt()) == "interrupted (Ctrl-C)"
    assert signals.describe(Interrupted(signal.SIGTERM)) == "terminated (SIGTERM)"


def test_main_puts_the_handlers_back(own_handlers, capsys):
    from scotch_yoke_sim.cli.main import main

    assert main(["gains"]) == 0  # the fixture checks the handlers


def test_an_ignored_signal_stays_ignored(own_handlers):
    signal.signal(signal.SIGHUP, signal.SIG_IGN)  # as under nohup
    try:
        with handle_signals():
            assert signal.getsignal(signal.SIGHUP) is signal.SIG_IGN
            os.kill(os.getpid(), signal.SIGHUP)
    finally:
        signal.signal(signal.SIGHUP, own_handlers[signal.SIGHUP])  # for the fixture's check


def test_a_deferred_signal_is_raised_after_the_block_completes(own_handlers):
    done = []
    with handle_signals():
        with pytest.raises(Interrupted) as caught:
            with deferred_interrupts():
                os.kill(os.getpid(), signal.SIGTERM)  # Python runs the handler before os.kill returns
                done.append("after the signal")
                os.kill(os.getpid(), signal.SIGINT)  # a second one is dropped: the first stops anyway
                os.kill(os.getpid(), signal.SIGTERM)
                done.append("end of block")
        assert done == ["after the signal", "end of block"] and caught.value.signum == signal.SIGTERM


def test_deferral_without_handle_signals_keeps_pythons_ctrl_c(own_handlers):
    done = []
    with pytest.raises(KeyboardInterrupt):
        with deferred_interrupts():
            os.kill(os.getpid(), signal.SIGINT)
            done.append("end of block")
    assert done == ["end of block"]


def test_check_delivers_a_held_signal_at_once_and_nested_blocks_pass_it_out(own_handlers):
    with handle_signals():
        with deferred_interrupts():
            os.kill(os.getpid(), signal.SIGHUP)
            with pytest.raises(Interrupted) as caught:
                signals.check()
            assert caught.value.signum == signal.SIGHUP
            signals.check()  # delivered once only
    with handle_signals():  # a new command's: in one, the signals after the first are dropped
        with pytest.raises(Interrupted) as caught:
            with deferred_interrupts():
                with deferred_interrupts():
                    os.kill(os.getpid(), signal.SIGTERM)
                # the inner block handed it to the outer one, which holds it till its end
                done = True
        assert done and caught.value.signum == signal.SIGTERM


def test_a_block_that_ends_with_keyboardinterrupt_drops_the_held_signal(own_handlers):
    with handle_signals():
        with pytest.raises(KeyboardInterrupt) as caught:
            with deferred_interrupts():
                os.kill(os.getpid(), signal.SIGTERM)
                raise KeyboardInterrupt  # e.g. the interrupted run's own, re-raised after its files
        assert type(caught.value) is KeyboardInterrupt


def test_a_signal_during_a_run_ends_it_and_the_summary_names_it(tmp_path, own_handlers):
    def term(i):
        if i == 2000:
            os.kill(os.getpid(), signal.SIGTERM)

    sc = from_dict({"scenario": {"name": "cl", "kind": "closed-loop"}, "run": {"duration": 1.0, "friction_start": 0.2}})
    with handle_signals(), pytest.raises(Interrupted) as caught:
        study.run_into_folders(sc, tmp_path, log=lambda *a: None, on_step=term)
    assert caught.value.signum == signal.SIGTERM
    run_dir = tmp_path / "cl" / "cl"
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["complete"] is False and summary["reason"] == "terminated (SIGTERM) at t = 0.2001 s"
    assert summary["samples_full_rate"] == 2001 and (run_dir / "run.rrd").is_file()


def test_signals_while_a_runs_files_are_written_wait_for_them(tmp_path, monkeypatch, own_handlers):
    """Ctrl-C twice and a SIGTERM while the figures are drawn: the figures, model.xml and
    summary.json are all written, then the first signal stops the scenario before its next run."""
    draw = study.plots.closed_loop_figures

    def interrupted_drawing(*args, **kwargs):
        for sig in (signal.SIGINT, signal.SIGINT, signal.SIGTERM):
            os.kill(os.getpid(), sig)
        return draw(*args, **kwargs)

    monkeypatch.setattr(study.plots, "closed_loop_figures", interrupted_drawing)
    sc = from_dict({"scenario": {"name": "cl", "kind": "closed-loop"}, "run": {"duration": 0.5, "friction_start": 0.2},
                    "sweep": {"field": "run.duration", "values": [0.5, 0.6]}})
    with handle_signals(), pytest.raises(Interrupted) as caught:
        study.run_into_folders(sc, tmp_path, log=lambda *a: None)
    assert caught.value.signum == signal.SIGINT
    run_dir = tmp_path / "cl" / "duration=0.5"
    assert json.loads((run_dir / "summary.json").read_text())["complete"] is True
    for name in ("model.xml", "run.mcap", "run.rrd", "fig8_speed.png", "fig9_control.png"):
        assert (run_dir / name).is_file(), name
    assert not (tmp_path / "cl" / "duration=0.6").exists()  # stopped before the next run


# --- a burst of signals (issue 18, defect 9) --------------------------------------------------


def test_a_burst_of_signals_ends_the_command_once_without_a_traceback(tmp_path):
    """SIGINT and SIGTERM, alternately and without pause, from the middle of a run until the
    process has exited: the first one handled ends the run (exit 130 or 143, the message and the
    summary saying the same one: with hundreds of thousands of signals a second, which of the two
    Python handles first is not fixed); the rest, also those after the command's own handling,
    neither kill the process nor print a traceback."""
    out = tmp_path / "o"
    proc = start("-m", "scotch_yoke_sim", "run", str(closed_loop(tmp_path, "long", 60.0)), "--out", str(out))
    run_dir = out  # one scenario of one run: its files in --out itself
    part = run_dir / "run.mcap.part"
    wait_until(lambda: size(part) > 0, proc, "a run.mcap.part")
    sent = 0
    while proc.poll() is None:
        try:
            os.kill(proc.pid, (signal.SIGINT, signal.SIGTERM)[sent % 2])
        except ProcessLookupError:
            break
        sent += 1
    rc, _, err = finish(proc)
    assert sent > 1, sent
    how = {130: "interrupted (Ctrl-C)", 143: "terminated (SIGTERM)"}
    assert rc in how, (rc, sent, err[-3000:])
    assert "Traceback" not in err and how[rc] in err, err[-3000:]
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["complete"] is False and summary["reason"].startswith(f"{how[rc]} at t = ")
    assert not list(run_dir.glob("*.part"))


def test_signals_after_the_first_are_dropped_and_then_ignore_leaves_them_ignored(own_handlers):
    with pytest.raises(Interrupted) as caught, handle_signals(then_ignore=True):
        try:
            os.kill(os.getpid(), signal.SIGTERM)
            pytest.fail("not interrupted")
        finally:
            os.kill(os.getpid(), signal.SIGINT)  # dropped: the SIGTERM stops the command
            os.kill(os.getpid(), signal.SIGHUP)
    assert caught.value.signum == signal.SIGTERM
    assert all(signal.getsignal(s) is signal.SIG_IGN for s in signals.SIGNALS)
    os.kill(os.getpid(), signal.SIGINT)  # ignored now: the process is about to exit
    for s, handler in own_handlers.items():  # the fixture checks that they are back
        signal.signal(s, handler)
