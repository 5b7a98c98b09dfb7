"""The command's signal handling: SIGINT and SIGTERM raise KeyboardInterrupt, except inside a
fork (raised again a moment later) and inside a held block (raised at its end)."""

from __future__ import annotations

import os
import signal
import time

import pytest

from parksuite.models import interrupts
from parksuite.models.interrupts import held, interrupts_raise


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_raises_keyboard_interrupt_and_the_old_handler_returns(signum):
    before = signal.getsignal(signal.SIGTERM)
    with pytest.raises(KeyboardInterrupt), interrupts_raise():
        os.kill(os.getpid(), signum)
        time.sleep(1)  # the handler runs at the next bytecode
    assert signal.getsignal(signal.SIGTERM) is before


def test_a_held_block_raises_at_its_end_not_inside():
    reached = []
    with pytest.raises(KeyboardInterrupt), interrupts_raise():
        with held():
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(0.05)
            reached.append("inside, after the signal")
        reached.append("after the block")  # never: raised as the block ends
    assert reached == ["inside, after the signal"]


def test_an_interrupt_during_a_fork_is_raised_again_after_it(monkeypatch):
    """Inside a fork's hooks an exception would be dropped; the handler raises nothing there
    and the timer raises it once the fork is over."""
    state = interrupts._STATE
    reached = []
    with pytest.raises(KeyboardInterrupt), interrupts_raise():
        state.before_fork()
        try:
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.001)  # the handler ran: nothing raised while forking
            reached.append("forking")
        finally:
            state.after_fork()
        time.sleep(1)  # the timer's interrupt_main arrives here
        reached.append("never")
    assert reached == ["forking"] and state.forking == 0


def test_a_real_fork_in_between_does_not_lose_it():
    """A child forked while the handler is installed: the parent's counter is back to zero."""
    with interrupts_raise():
        pid = os.fork()
        if pid == 0:
            os._exit(0)
        os.waitpid(pid, 0)
        assert interrupts._STATE.forking == 0


def test_an_interrupt_inside_a_finaliser_is_raised_again_after_it():
    """A signal that lands in a __del__ (where Python would print and drop the exception)
    raises nothing there and comes back a moment later."""
    reached = []

    class Finalised:
        def __del__(self):
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(0.001)  # the handler runs here, inside __del__
            reached.append("finaliser done")

    with pytest.raises(KeyboardInterrupt), interrupts_raise():
        obj = Finalised()
        del obj
        reached.append("after")
        time.sleep(1)
        reached.append("never")
    assert reached == ["finaliser done", "after"]
