"""The pipe channel between a run and its plugin's process: messages of any size arrive whole
and in order, and a closed end is an EOFError, not a hang."""

from __future__ import annotations

import os

import pytest

from parksuite.sim.plugin_process import _Channel


def _pair() -> tuple[_Channel, _Channel]:
    a_r, b_w = os.pipe()
    b_r, a_w = os.pipe()
    return _Channel(a_r, a_w), _Channel(b_r, b_w)


@pytest.mark.parametrize("size", [0, 10, 65_536, 300_000])
def test_messages_of_any_size_arrive_whole(size):
    a, b = _pair()
    pid = os.fork()
    if pid == 0:  # the echo: every message back, until the other end closes
        a.close()
        try:
            while True:
                b.send(b.recv())
        except EOFError:
            os._exit(0)
    b.close()
    try:
        msgs = [("step", (1.0, -2.5, 0.25)), "x" * size, {"k": list(range(size // 8))}]
        for m in msgs:
            a.send(m)
            assert a.wait(10.0)
            assert a.recv() == m
    finally:
        a.close()
        os.waitpid(pid, 0)


def test_a_closed_end_is_eof():
    a, b = _pair()
    b.close()
    assert a.wait(1.0)  # the hang-up is readable at once
    with pytest.raises(EOFError):
        a.recv()
    a.close()


def test_wait_times_out_without_a_message():
    a, b = _pair()
    assert not a.wait(0.05)
    a.close()
    b.close()
