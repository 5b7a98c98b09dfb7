"""The local pool's close: batches not started are cancelled, running ones get the grace
period, then their workers are killed; workers ignore SIGINT (the driver alone handles Ctrl-C)
and end on SIGTERM without a word."""

from __future__ import annotations

import os
import signal
import threading
import time
from pathlib import Path

import pytest

from parksuite.experiments.executors import CLOSE_GRACE_S, LocalExecutor


def _sleep(batch: list) -> list:
    time.sleep(batch[0])
    return batch


def _lost(batch, why):
    return []


def _alive(pid: int) -> bool:
    try:
        return "zombie" not in Path(f"/proc/{pid}/status").read_text().lower()
    except FileNotFoundError:
        return False


@pytest.mark.subprocess
def test_close_kills_a_batch_that_outlives_the_grace_period():
    ex = LocalExecutor(2)
    it = ex.imap(_sleep, [[60.0], [60.0], [60.0]], lost=_lost)
    with pytest.raises(TimeoutError):  # start the batches: the first result takes a minute
        _wait_for_workers(ex, it)
    pids = ex.worker_pids()
    assert len(pids) == 2
    t0 = time.monotonic()
    ex.close()
    took = time.monotonic() - t0
    assert took < CLOSE_GRACE_S + 2.0, took
    assert not [p for p in pids if _alive(p)]


@pytest.mark.subprocess
@pytest.mark.parametrize("busy", [False, True])
def test_close_leaves_no_pool_thread_for_the_interpreters_exit(busy):
    # a pool's manager thread still closing its wake-up pipe when the interpreter exits
    # races Python 3.11's exit hook (it writes to that pipe unlocked): close ends it first,
    # whether the workers were idle or killed in the middle of a batch
    ex = LocalExecutor(2)
    if busy:
        it = ex.imap(_sleep, [[60.0], [60.0]], lost=_lost)
        with pytest.raises(TimeoutError):
            _wait_for_workers(ex, it)
    else:
        ex.start()
    manager = ex._pool._executor_manager_thread
    assert manager is not None and manager.is_alive()
    ex.close(grace_s=0.1)
    assert not manager.is_alive()


@pytest.mark.subprocess
def test_close_waits_for_a_batch_that_ends_within_the_grace_period():
    ex = LocalExecutor(1)
    ex.start()
    fut = ex._pool.submit(_sleep, [0.3])
    time.sleep(0.05)
    ex.close()
    assert fut.result(timeout=0) == [0.3]  # it finished: close waited for it


@pytest.mark.subprocess
def test_workers_ignore_sigint_and_end_quietly_on_sigterm(capfd):
    with LocalExecutor(1) as ex:
        ex.start()
        pid = ex.worker_pids()[0]
        os.kill(pid, signal.SIGINT)
        time.sleep(0.3)
        assert _alive(pid)
        os.kill(pid, signal.SIGTERM)
        time.sleep(0.3)
        assert not _alive(pid)
    assert "Traceback" not in capfd.readouterr().err


def _wait_for_workers(ex: LocalExecutor, it, timeout_s: float = 1.0) -> None:
    """Pull from ``it`` in a thread (the batches run 60 s): TimeoutError once both workers
    have started and no result came within ``timeout_s``."""
    done = threading.Event()

    def pull():
        next(it, None)
        done.set()
    threading.Thread(target=pull, daemon=True).start()
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline and len(ex.worker_pids()) < 2:
        time.sleep(0.02)
    if not done.wait(max(deadline - time.monotonic(), 0.0)):
        raise TimeoutError
