"""A campaign folder's files and its record format: one JSON line per finished run in
``runs.jsonl`` (appended whole, so a kill leaves at most a torn last line), a status enum, and
reading, truncating and appending the file."""

from __future__ import annotations

import enum
import json
import os
from pathlib import Path
from typing import Any, TypedDict

from sim import Status

RUNS_FILE, SPEC_FILE, SUMMARY_FILE, JUNIT_FILE = ("runs.jsonl", "spec.json", "summary.json",
                                                  "junit.xml")


class FolderError(ValueError):
    """A campaign folder that cannot be used as asked (the message says why and what to do)."""


class CampaignArgError(ValueError):
    """A bad argument to a campaign function: ``argument`` names it (the CLI maps it to its
    flag)."""

    def __init__(self, argument: str, message: str) -> None:
        self.argument = argument
        super().__init__(message)


class RecordStatus(enum.StrEnum):
    """How a campaign run ended: a closed-loop :class:`sim.Status`, or one of the runner's own
    (no plan, an exception, a worker lost on every retry). Records hold the value."""

    OK = Status.OK.value
    COLLISION = Status.COLLISION.value
    TIMEOUT = Status.TIMEOUT.value
    SOLVER_FAILED = Status.SOLVER_FAILED.value
    DIVERGED = Status.DIVERGED.value
    PLUGIN_ERROR = Status.PLUGIN_ERROR.value
    NO_PLAN = "no_plan"  # the planner raised PlannerError: no curve at all
    ERROR = "error"  # the run raised; the reason names the exception
    LOST = "lost"  # its worker died on every retry


class Task(TypedDict):
    """One run to do: sample ``index`` with ``controller``; ``seed`` derives from (S, index)."""

    index: int
    seed: int
    controller: str
    params: dict[str, float]


class RunRecord(Task, total=False):
    """One finished run (a line of ``runs.jsonl``): the task, how it ended and its metrics."""

    status: str  # a RecordStatus value
    reason: str | None
    verdict: str  # a sim.VerdictLabel value
    margin: float | None
    criteria: list[dict[str, Any]]
    metrics: dict[str, float]
    wall_s: float
    provenance: dict[str, str]
    traceback: str


def read_records(path: Path) -> list[RunRecord]:
    """The whole lines of ``runs.jsonl`` (a torn last line from a kill is left out)."""
    if not path.exists():
        return []
    out = []
    with path.open("rb") as fh:
        for line in fh:
            if not line.endswith(b"\n"):
                break
            try:
                out.append(json.loads(line))
            except json.JSONDecodeError:
                break
    return out


def truncate_torn(path: Path) -> None:
    """Cut a torn last line off ``runs.jsonl`` so that appends start on a fresh line."""
    if not path.exists():
        return
    data = path.read_bytes()
    keep = data.rfind(b"\n") + 1
    if keep != len(data):
        with path.open("r+b") as fh:
            fh.truncate(keep)


class Appender:
    """Append whole lines to ``runs.jsonl``: one ``os.write`` per line on an O_APPEND file."""

    def __init__(self, path: Path) -> None:
        self.fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)

    def write(self, record: dict) -> None:
        os.write(self.fd, (json.dumps(record, allow_nan=False) + "\n").encode())

    def close(self) -> None:
        os.fsync(self.fd)
        os.close(self.fd)
