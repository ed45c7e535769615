"""SIGINT, SIGTERM and SIGHUP as exceptions, and holding them while files are written: real
signals sent to this process with os.kill."""

import os
import signal

import pytest

from scotch_yoke_sim import signals
from scotch_yoke_sim.signals import Interrupted, deferred_interrupts, handle_signals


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
