"""SIGINT, SIGTERM and SIGHUP as exceptions, and holding them while files are written: real
signals sent to this process with os.kill."""

import json
import os
import signal

import pytest

from scotch_yoke_sim import signals, study
from scotch_yoke_sim.scenario import from_dict
from scotch_yoke_sim.signals import Interrupted, deferred_interrupts, handle_signals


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
        study.run_scenario(sc, tmp_path, log=lambda *a: None, on_step=term)
    assert caught.value.signum == signal.SIGTERM
    run_dir = tmp_path / "cl" / "cl"
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["complete"] is False and summary["reason"] == "terminated (SIGTERM) at t = 0.2001 s"
    assert summary["samples_full_rate"] == 2001 and (run_dir / "run.rrd").is_file()


def test_signals_while_a_runs_files_are_written_wait_for_them(tmp_path, monkeypatch, own_handlers):
    """Ctrl-C twice and a SIGTERM while the figures are drawn: the figures, model.xml and
    summary.json are all written, then the first signal stops the scenario before its next run."""
    draw = study.report.closed_loop_figures

    def interrupted_drawing(*args, **kwargs):
        for sig in (signal.SIGINT, signal.SIGINT, signal.SIGTERM):
            os.kill(os.getpid(), sig)
        return draw(*args, **kwargs)

    monkeypatch.setattr(study.report, "closed_loop_figures", interrupted_drawing)
    sc = from_dict({"scenario": {"name": "cl", "kind": "closed-loop"}, "run": {"duration": 0.5, "friction_start": 0.2},
                    "sweep": {"field": "run.duration", "values": [0.5, 0.6]}})
    with handle_signals(), pytest.raises(Interrupted) as caught:
        study.run_scenario(sc, tmp_path, log=lambda *a: None)
    assert caught.value.signum == signal.SIGINT
    run_dir = tmp_path / "cl" / "duration=0.5"
    assert json.loads((run_dir / "summary.json").read_text())["complete"] is True
    for name in ("model.xml", "run.mcap", "run.rrd", "fig8_speed.png", "fig9_control.png"):
        assert (run_dir / name).is_file(), name
    assert not (tmp_path / "cl" / "duration=0.6").exists()  # stopped before the next run
