"""The parent side of a campaign: the folder checked against the spec, the runs still to do,
batches sized for the executor, the stop rules, records appended as they come back, and the
summary and outputs at the end.

Run ``(i, controller)``'s parameters and seed derive from (the spec's seed, i) alone, so a record
is the same whatever the executor, the worker count, the order of completion or the retries."""

from __future__ import annotations

import functools
import json
import math
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

from experiments.campaign.outputs import write_outputs
from experiments.campaign.records import (
    JUNIT_FILE,
    RUNS_FILE,
    SPEC_FILE,
    SUMMARY_FILE,
    Appender,
    FolderError,
    RunRecord,
    Task,
    read_records,
    truncate_torn,
)
from experiments.campaign.runner import lost_batch, run_batch
from experiments.campaign.spec import CampaignSpec
from experiments.campaign.summary import summarise
from experiments.executors import Executor, LocalExecutor
from experiments.io import write_json
from sim import VerdictLabel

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


def tasks_of(spec: CampaignSpec) -> list[Task]:
    """Every run of the campaign in order: parameter sample i with each controller."""
    return [Task(index=i, seed=spec.run_seed(i), controller=c, params=p)
            for i, p in enumerate(spec.samples()) for c in spec.controllers]


def batch_size(n_tasks: int, workers: int, sim: str) -> int:
    """Runs per executor task: enough to amortise the task overhead, small enough that every
    worker gets several batches (load balance, and little lost when a worker dies)."""
    cap = MUJOCO_BATCH_CAP if sim == "mujoco" else KINEMATIC_BATCH_CAP
    return max(1, min(cap, math.ceil(n_tasks / (4 * max(workers, 1)))))


def prepare_folder(spec: CampaignSpec, out: Path, *, force: bool = False) -> list[RunRecord]:
    """``out`` made ready for ``spec``: created, its stored spec checked (another campaign's
    folder is refused unless ``force``, which starts over), a torn last line cut; the records
    already there."""
    if out.exists() and not out.is_dir():
        raise FolderError(f"{out} is a file; give a folder")
    out.mkdir(parents=True, exist_ok=True)
    stored = spec.to_dict()
    spec_path, runs_path = out / SPEC_FILE, out / RUNS_FILE
    if spec_path.exists():
        try:
            old = json.loads(spec_path.read_text(encoding="utf-8"))
        except (OSError, json.JSONDecodeError):
            old = None
        if old != stored:
            if not force:
                key = _spec_diff(old or {}, stored) or "spec"
                raise FolderError(f"{out} holds a different campaign (its {key} differs); "
                                  "give another folder, or force to start it over")
            for f in (runs_path, out / SUMMARY_FILE, out / JUNIT_FILE):
                f.unlink(missing_ok=True)
    write_json(spec_path, stored)
    truncate_torn(runs_path)
    return read_records(runs_path)


def run_campaign(spec: CampaignSpec, out: str | Path, *, executor: Executor | None = None,
                 force: bool = False, on_record: Callable[[RunRecord], None] | None = None,
                 videos: int = 0) -> CampaignResult:
    """Run (or resume) ``spec`` into the folder ``out``; :class:`FolderError` when ``out`` is
    a file or holds another campaign (unless ``force``)."""
    out = Path(out)
    existing = prepare_folder(spec, out, force=force)
    done = {(r["index"], r["controller"]) for r in existing}
    failures = sum(1 for r in existing if r["verdict"] != VerdictLabel.PASS)
    todo = [t for t in tasks_of(spec) if (t["index"], t["controller"]) not in done]
    own = executor is None
    executor = executor or LocalExecutor()
    size = batch_size(len(todo), executor.workers, spec.sim)
    stopped: str | None = None
    t_start = time.monotonic()

    def batches() -> Iterator[list[Task]]:
        nonlocal stopped
        for k in range(0, len(todo), size):
            if spec.wall_s and time.monotonic() - t_start > spec.wall_s:
                stopped = f"wall time {spec.wall_s:g} s reached"
                return
            if spec.max_failures and failures >= spec.max_failures:
                stopped = f"{spec.max_failures} failures reached"
                return
            yield todo[k:k + size]

    appender = Appender(out / RUNS_FILE)
    ran = 0
    try:
        for recs in executor.imap(functools.partial(run_batch, spec.to_dict()), batches(),
                                  lost=lost_batch):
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
    return CampaignResult(out, summary, stopped, ran)
