"""The parent side of a campaign: the folder checked against the spec, the runs still to do,
batches sized for the executor, the stop rules, records appended as they come back, and the
summary and outputs at the end.

Run ``(i, controller)``'s parameters and seed derive from (the spec's seed, i) alone, so a record
is the same whatever the executor, the worker count, the order of completion or the retries."""

from __future__ import annotations

import contextlib
import fcntl
import functools
import hashlib
import itertools
import math
import os
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

from parksuite.experiments.campaign.outputs import write_outputs
from parksuite.experiments.campaign.records import (
    INPUTS_FILE,
    JUNIT_FILE,
    LOCK_FILE,
    RUNS_FILE,
    SPEC_FILE,
    SUMMARY_FILE,
    Appender,
    BadLine,
    FolderError,
    RunRecord,
    Task,
    read_json,
    read_records,
    refuse_links,
    rewrite_records,
    run_key,
    scan_records,
    truncate_torn,
)
from parksuite.experiments.campaign.runner import lost_batch, run_batch
from parksuite.experiments.campaign.spec import CampaignSpec
from parksuite.experiments.campaign.summary import summarise
from parksuite.experiments.executors import Executor, LocalExecutor
from parksuite.experiments.io import write_json
from parksuite.planner.plugin_loader import split_options, split_spec
from parksuite.sim import VerdictLabel

MUJOCO_BATCH_CAP = 2  # runs per batch at most: a MuJoCo run is ~0.1-1 s
KINEMATIC_BATCH_CAP = 16  # a kinematic run is ~0.05 s


def _spec_diff(a: dict, b: dict) -> str:
    for k in sorted(set(a) | set(b)):
        if a.get(k) != b.get(k):
            return k
    return ""


@dataclass(frozen=True)
class CampaignResult:
    """What :func:`run_campaign` did."""

    out: Path
    summary: dict
    stopped: str | None  # why it stopped before every run was done, or None
    ran: int  # runs this call made (the rest were on disk already)
    dropped: tuple[str, ...] = ()  # lines of runs.jsonl that were not records (done again)


def iter_tasks(spec: CampaignSpec) -> Iterator[Task]:
    """Every run of the campaign in order, made as asked for: sample i with each version
    (each planner, and with it each controller), one after another."""
    for i, p in enumerate(spec.iter_samples()):
        for _, c, planner in spec.versions:
            yield Task(index=i, seed=spec.run_seed(i), controller=c, planner=planner, params=p)


def tasks_of(spec: CampaignSpec) -> list[Task]:
    """Every run of the campaign in order (a list: for small campaigns and tests)."""
    return list(iter_tasks(spec))


def batch_size(n_tasks: int, workers: int, sim: str, per_sample: int = 1,
               cars: int = 1) -> int:
    """Runs per executor task: enough to amortise the task overhead, small enough that every
    worker gets several batches (load balance, and little lost when a worker dies), and at
    least the ``cars`` a worker steps together; a whole number of samples (``per_sample`` runs
    each, one per controller) where it can, so that a sample's runs share one worker and its
    plan from the car's first fix (:func:`parksuite.sim.runner.replan_from` caches it)."""
    cap = MUJOCO_BATCH_CAP if sim == "mujoco" else KINEMATIC_BATCH_CAP
    size = max(1, cars, min(cap, math.ceil(n_tasks / (4 * max(workers, 1)))))
    return per_sample * math.ceil(size / per_sample) if per_sample > 1 else size


def input_files(spec: CampaignSpec) -> list[str]:
    """The files the campaign reads besides its spec: a scenario or profile file, plugin
    files (``FILE.py:ATTR``)."""
    files = [v for v in (spec.scenario, spec.errors) if isinstance(v, str) and
             v.endswith(".toml")]
    for c in (*spec.controllers, *spec.planners):
        where = split_spec(split_options(c)[0])
        if where and where[0].endswith(".py"):
            files.append(where[0])
    return files


def fingerprints(spec: CampaignSpec) -> dict[str, str]:
    """SHA-256 of each of :func:`input_files` (``missing`` for a file that is gone)."""
    out = {}
    for f in input_files(spec):
        try:
            out[f] = hashlib.sha256(Path(f).read_bytes()).hexdigest()
        except OSError:
            out[f] = "missing"
    return out


@contextlib.contextmanager
def folder_lock(out: Path) -> Iterator[None]:
    """Hold ``out/.lock`` while a sweep writes the folder; a second sweep on it is refused.
    A POSIX record lock: owned by this process, so the pool's forked workers do not hold it."""
    fd = os.open(out / LOCK_FILE, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW, 0o644)
    try:
        try:
            fcntl.lockf(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            raise FolderError(f"{out} is being written by another sweep (its lock is held); "
                              "wait for it or give another folder") from None
        yield
    finally:
        os.close(fd)


def prepare_folder(spec: CampaignSpec, out: Path, *, force: bool = False
                   ) -> tuple[list[RunRecord], list[BadLine]]:
    """``out`` made ready for ``spec`` (call it holding :func:`folder_lock`): its stored spec
    and input fingerprints checked (another campaign's folder, records without a spec, or an
    input file changed since the records were made are refused unless ``force``, which starts
    over), a torn last line cut, bad and duplicate lines dropped (their runs are done again);
    the records already there and the lines dropped."""
    stored, prints = spec.to_dict(), fingerprints(spec)
    spec_path, runs_path, inputs_path = out / SPEC_FILE, out / RUNS_FILE, out / INPUTS_FILE
    why = None
    if spec_path.exists():
        old = read_json(spec_path)
        if old != stored:
            why = f"holds a different campaign (its {_spec_diff(old or {}, stored) or 'spec'} " \
                  "differs)"
        elif inputs_path.exists():
            before = read_json(inputs_path, {})
            changed = [f for f in prints if before.get(f) != prints[f]]
            if changed:
                why = f"holds runs made with another version of {changed[0]} (it changed since)"
    elif runs_path.exists() and runs_path.stat().st_size:
        why = f"holds runs but no {SPEC_FILE} (whose runs they are is not known)"
    if why is not None:
        if not force:
            raise FolderError(f"{out} {why}", forceable=True)
        for f in (runs_path, out / SUMMARY_FILE, out / JUNIT_FILE):
            f.unlink(missing_ok=True)
    write_json(spec_path, stored)
    write_json(inputs_path, prints)
    torn = truncate_torn(runs_path)
    records, bad = scan_records(runs_path, controllers=spec.controllers, runs=spec.runs,
                                planners=spec.planners)
    if bad:
        rewrite_records(runs_path, records)
    return records, bad + ([torn] if torn else [])


def run_campaign(spec: CampaignSpec, out: str | Path, *, executor: Executor | None = None,
                 force: bool = False, on_record: Callable[[RunRecord], None] | None = None,
                 videos: int = 0) -> CampaignResult:
    """Run (or resume) ``spec`` into the folder ``out``; :class:`FolderError` when ``out`` is
    a file or holds another campaign (unless ``force``)."""
    out = Path(out)
    refuse_links(out, (SPEC_FILE, RUNS_FILE, SUMMARY_FILE, JUNIT_FILE, INPUTS_FILE, LOCK_FILE))
    if out.exists() and not out.is_dir():
        raise FolderError(f"{out} is a file; give a folder")
    out.mkdir(parents=True, exist_ok=True)
    with folder_lock(out):
        return _run(spec, out, executor, force, on_record, videos)


def _run(spec: CampaignSpec, out: Path, executor: Executor | None, force: bool,
         on_record: Callable[[RunRecord], None] | None, videos: int) -> CampaignResult:
    existing, bad = prepare_folder(spec, out, force=force)
    done = {run_key(r) for r in existing}
    failures = sum(1 for r in existing if r["verdict"] != VerdictLabel.PASS)
    todo = (t for t in iter_tasks(spec) if run_key(t) not in done)
    n_todo = spec.runs * len(spec.versions) - len(done)
    own = executor is None
    executor = executor or LocalExecutor()
    size = batch_size(n_todo, executor.workers, spec.sim, len(spec.versions), executor.batch)
    stopped: str | None = None
    t_start = time.monotonic()

    def batches() -> Iterator[list[Task]]:
        nonlocal stopped
        while batch := list(itertools.islice(todo, size)):
            if spec.wall_s and time.monotonic() - t_start > spec.wall_s:
                stopped = f"wall time {spec.wall_s:g} s reached"
                return
            if spec.max_failures and failures >= spec.max_failures:
                stopped = f"{spec.max_failures} failures reached"
                return
            yield batch

    appender = Appender(out / RUNS_FILE)
    ran = 0
    try:
        run = functools.partial(run_batch, spec.to_dict(), batch=executor.batch)
        for recs in executor.imap(run, batches(), lost=lost_batch):
            for r in recs:
                appender.write(r)
                ran += 1
                failures += r["verdict"] != VerdictLabel.PASS
                if on_record is not None:
                    on_record(r)
    finally:
        appender.close()
        if own:
            executor.close()
    records = read_records(out / RUNS_FILE)
    summary = summarise(spec, records, stopped=stopped)
    write_outputs(spec, records, summary, out, videos=videos)
    return CampaignResult(out, summary, stopped, ran, tuple(str(b) for b in bad))
