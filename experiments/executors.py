"""Where a campaign's runs execute: one seam, two implementations.

``Executor.imap(fn, batches, lost=...)`` calls ``fn(batch)`` for each batch (a list of tasks)
somewhere else and yields each result list as it completes, in completion order. Batches are
pulled from the iterator only as workers free up (a window of two per worker), so a stop rule
in the iterator takes effect at once and the driver holds only the batches in flight.

- :class:`LocalExecutor`: a process pool on this machine (all cores by default; ``fork`` where
  the platform has it, so workers start in milliseconds with the driver's imports). A worker
  that dies (a kill, a crash in native code) breaks the pool: the pool is rebuilt and every
  batch that was in flight runs again, each alone, so that a death is charged only to the
  batch that ran when it happened (the others are not); a batch charged ``MAX_ATTEMPTS``
  deaths is split into single runs, and a single run that keeps killing its worker becomes a
  failed record (``lost``) instead of stalling the campaign. Workers die with the driver
  (Linux ``PR_SET_PDEATHSIG``): a killed driver leaves none behind. Workers ignore SIGINT and
  die silently on SIGTERM: Ctrl-C reaches the whole process group, and the driver alone
  handles it. ``close`` cancels what has not started, waits ``CLOSE_GRACE_S`` for the batches
  running, then kills their workers: an interrupted command ends within seconds, what
  finished already written.
- :class:`RayExecutor`: Ray tasks (the ``cluster`` extra). Without an address it starts a
  private local Ray that listens on loopback only; with one it joins that cluster, Ray's token
  authentication on (the token from ``RAY_AUTH_TOKEN``, ``RAY_AUTH_TOKEN_PATH`` or
  ``~/.ray/auth_token``, as Ray reads it). Ray retries a task whose worker died
  (``max_retries``); an exception inside a run is already a failed record, so exceptions are
  never retried.

Each worker steps ``batch`` cars together (:mod:`parksuite.sim.batch`): the unit of work a
command sizes for an executor holds at least that many runs.
"""

from __future__ import annotations

import importlib
import multiprocessing
import os
import signal
import socket
import time
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from typing import Protocol

from parksuite.models.process.child import die_with_parent
from parksuite.models.process.interrupts import held
from parksuite.sim.batch import BATCH_CARS

CLOSE_GRACE_S = 1.0  # how long close waits for running batches before it kills their workers, s
MANAGER_JOIN_S = 5.0  # how long close waits for a closed pool's manager thread to end, s
MAX_ATTEMPTS = 3  # tries of a batch whose worker died, before it is split / given up
WINDOW_PER_WORKER = 2  # batches in flight per worker
# what every worker's closed-loop run imports (the plan's optimiser, the MPC's solver), loaded
# in the driver before a pool forks so that the workers inherit it: the command line defers
# these to their first use (parksuite.models.deferred), which in a campaign is in the workers,
# each of which would import its own
FORK_PRELOAD = ("scipy.optimize", "scipy.sparse", "osqp")

Lost = Callable[[list, str], list]


class Executor(Protocol):
    workers: int
    batch: int  # cars each worker steps together (parksuite.sim.batch)

    def imap(self, fn: Callable[[list], list], batches: Iterable[list], *, lost: Lost
             ) -> Iterator[list]: ...

    def close(self) -> None: ...


def _worker_start() -> None:
    """A pool worker's first act: die with the driver, leave Ctrl-C to it, and end on SIGTERM
    without a word (the driver's own SIGTERM handler, inherited by a fork, would raise
    KeyboardInterrupt in the worker and print its traceback)."""
    die_with_parent()
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)


def _context(start_method: str | None = None):
    methods = multiprocessing.get_all_start_methods()
    if start_method is None:
        start_method = "fork" if "fork" in methods else "spawn"
    return multiprocessing.get_context(start_method)


class LocalExecutor:
    """A process pool of ``workers`` processes (default: every core), forked where the
    platform allows (``start_method`` ``"spawn"`` for work that renders: a process forked
    from one that has rendered inherits the GL driver's threads' locks and can hang)."""

    def __init__(self, workers: int | None = None, start_method: str | None = None, *,
                 batch: int = BATCH_CARS) -> None:
        if workers is not None and workers < 1:
            raise ValueError(f"workers: must be >= 1, got {workers}")
        self.workers = workers or os.cpu_count() or 1
        self.batch = _cars(batch)
        self.start_method = start_method
        self._pool: ProcessPoolExecutor | None = None

    def _fresh_pool(self) -> ProcessPoolExecutor:
        if self._pool is not None:  # broken: its workers are gone; its manager thread ends
            manager = getattr(self._pool, "_executor_manager_thread", None)
            self._pool.shutdown(wait=False, cancel_futures=True)
            if manager is not None:  # (see close)
                manager.join(MANAGER_JOIN_S)
        context = _context(self.start_method)
        if context.get_start_method() == "fork":
            with held():  # an import cut short by Ctrl-C leaves the import system unwell
                for name in FORK_PRELOAD:
                    importlib.import_module(name)
        self._pool = ProcessPoolExecutor(self.workers, mp_context=context,
                                         initializer=_worker_start)
        return self._pool

    def __enter__(self) -> LocalExecutor:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def start(self) -> LocalExecutor:
        """Start the workers now (they start with the first batch otherwise)."""
        pool = self._pool or self._fresh_pool()
        pool.submit(os.getpid).result()
        return self

    def worker_pids(self) -> list[int]:
        """The pool's live worker processes (for tests that kill one)."""
        procs = getattr(self._pool, "_processes", None) or {}
        return [p.pid for p in procs.values() if p.is_alive()]

    def imap(self, fn, batches, *, lost: Lost):
        pool = self._pool or self._fresh_pool()
        it = iter(batches)
        pending: dict[Future, tuple[list, int]] = {}
        retry: list[tuple[list, int]] = []  # to run again, each alone (suspects of a death)
        window = WINDOW_PER_WORKER * self.workers
        exhausted = False
        try:
            while True:
                if retry:  # a suspect runs alone: a death then is its own
                    if not pending:
                        batch, attempts = retry.pop(0)
                        pending[pool.submit(fn, batch)] = (batch, attempts)
                else:
                    while not exhausted and len(pending) < window:
                        batch = next(it, None)
                        if batch is None:
                            exhausted = True
                        else:
                            pending[pool.submit(fn, batch)] = (batch, 1)
                if not pending:
                    if exhausted and not retry:
                        return
                    continue
                alone = len(pending) == 1
                done, _ = wait(pending, return_when=FIRST_COMPLETED)
                broken = []
                for fut in done:
                    batch, attempts = pending.pop(fut)
                    try:
                        result = fut.result()
                    except BrokenProcessPool:
                        broken.append((batch, attempts))
                        continue
                    yield result
                if broken:
                    # every batch in flight died with the pool; only one that ran alone is
                    # charged the death, the others run again (alone) as they were
                    suspects = broken + list(pending.values())
                    pending.clear()
                    pool = self._fresh_pool()
                    if alone:
                        (batch, attempts), = suspects
                        if attempts < MAX_ATTEMPTS:
                            retry.insert(0, (batch, attempts + 1))
                        elif len(batch) > 1:
                            retry[:0] = [([t], 1) for t in batch]
                        else:
                            yield lost(batch, f"its worker died {MAX_ATTEMPTS} times")
                    else:
                        retry[:0] = suspects
        finally:
            for fut in pending:
                fut.cancel()

    def close(self, grace_s: float = CLOSE_GRACE_S) -> None:
        """Stop the pool: cancel the batches not started, give the running ones ``grace_s``
        to finish, then kill their workers (SIGTERM, then SIGKILL), and join them all."""
        pool, self._pool = self._pool, None
        if pool is None:
            return
        procs = list((getattr(pool, "_processes", None) or {}).values())
        # the pool's manager thread, joined last: shutdown(wait=False) drops the pool's
        # reference to it, so the shutdown(wait=True) below would not wait for it, and a
        # manager still closing its wake-up pipe at interpreter exit races Python 3.11's
        # exit hook (concurrent.futures.process._python_exit writes to that pipe without the
        # pool's lock: "OSError: [Errno 9] Bad file descriptor" printed at exit)
        manager = getattr(pool, "_executor_manager_thread", None)
        pool.shutdown(wait=False, cancel_futures=True)
        deadline = time.monotonic() + grace_s
        for proc in procs:
            proc.join(max(deadline - time.monotonic(), 0.0))
        for stop in ("terminate", "kill"):
            alive = [proc for proc in procs if proc.is_alive()]
            for proc in alive:
                getattr(proc, stop)()
            for proc in alive:
                proc.join(grace_s)
        pool.shutdown(wait=True)
        if manager is not None:
            manager.join(MANAGER_JOIN_S)


class RayExecutor:
    """Ray tasks. ``address=None`` starts a private local Ray with ``workers`` CPUs bound to
    127.0.0.1; an address (``HOST:PORT``) joins that cluster and uses its CPUs."""

    def __init__(self, workers: int | None = None, address: str | None = None, *,
                 batch: int = BATCH_CARS) -> None:
        self.batch = _cars(batch)
        loopback = address is None or address.split(":")[0] in ("127.0.0.1", "localhost")
        if loopback:
            # Ray reads this when it is imported: without it a node advertises the machine's
            # network address; a local cluster has no business on the network
            os.environ.setdefault("RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER", "0")
        try:
            import ray
        except ImportError:
            raise ImportError("the ray executor needs Ray: pip install 'parksuite[cluster]'"
                              ) from None
        self._ray, self._started = ray, False
        if not ray.is_initialized():
            ip = {"_node_ip_address": "127.0.0.1"} if loopback else {}
            if address is None:
                ray.init(num_cpus=workers or os.cpu_count() or 1, include_dashboard=False,
                         log_to_driver=False, configure_logging=False, **ip)
            else:
                reachable(address)
                ray.init(address=address, log_to_driver=False, configure_logging=False, **ip)
            self._started = True
        self.workers = workers or int(ray.cluster_resources().get("CPU", 1))
        self._remote = ray.remote(num_cpus=1, max_retries=MAX_ATTEMPTS,
                                  retry_exceptions=False)(_call)

    def imap(self, fn, batches, *, lost: Lost):
        ray = self._ray
        it = iter(batches)
        fn_ref = ray.put(fn)
        pending: dict = {}
        window = WINDOW_PER_WORKER * self.workers
        try:
            while True:
                while len(pending) < window:
                    batch = next(it, None)
                    if batch is None:
                        break
                    pending[self._remote.remote(fn_ref, batch)] = batch
                if not pending:
                    return
                done, _ = ray.wait(list(pending), num_returns=1)
                for ref in done:
                    batch = pending.pop(ref)
                    try:
                        yield ray.get(ref)
                    except (ray.exceptions.WorkerCrashedError, ray.exceptions.NodeDiedError,
                            ray.exceptions.OutOfMemoryError) as exc:
                        yield lost(batch, f"its Ray worker died ({type(exc).__name__})")
        finally:
            for ref in pending:
                ray.cancel(ref, force=True)

    def __enter__(self) -> RayExecutor:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        if self._started:
            self._ray.shutdown()
            self._started = False


CONNECT_TIMEOUT_S = 10.0  # how long a cluster's address may take to answer, s


def reachable(address: str, timeout_s: float = CONNECT_TIMEOUT_S) -> None:
    """``HOST:PORT`` parsed and answering a TCP connection within ``timeout_s``; else
    ValueError (not an address) or ConnectionError (nothing there), each one line. Ray's own
    connect retries for minutes and ignores SIGTERM meanwhile."""
    host, sep, port = address.rpartition(":")
    if not sep or not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise ValueError(f"address: expected HOST:PORT (for example 127.0.0.1:6379), got "
                         f"{address!r}")
    try:
        with socket.create_connection((host, int(port)), timeout=timeout_s):
            pass
    except OSError as exc:
        raise ConnectionError(f"nothing answers at {address} "
                              f"({exc.strerror or type(exc).__name__})") from None


def _call(fn, batch):
    return fn(batch)


def _cars(batch: int) -> int:
    if batch < 1:
        raise ValueError(f"batch: must be >= 1 car, got {batch}")
    return batch


def make_executor(kind: str, workers: int | None = None, address: str | None = None,
                  batch: int = BATCH_CARS) -> Executor:
    if kind == "local":
        if address is not None:
            raise ValueError("address: joins a Ray cluster; only with the ray executor")
        return LocalExecutor(workers, batch=batch)
    if kind == "ray":
        return RayExecutor(workers, address, batch=batch)
    raise ValueError(f"kind: unknown executor {kind!r}; use local or ray")
